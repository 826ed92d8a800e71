"""What every ipmc package shares.

Pure (no ROS, no clock): `errors` (the one ConfigError), `checks` (range checks whose
messages name field, range and unit), `settings` (tables of named settings with unit and
range, checked the same way offline and as node parameters), `parameter_files` (ROS 2
parameter YAML files, an experiment file laid over its base files).
ROS-facing, under `ros/`: the node runner, parameter declaration, QoS, message builders.
"""
