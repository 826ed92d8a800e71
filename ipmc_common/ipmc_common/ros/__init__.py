"""The ROS side that every ipmc node shares: node runner, parameters, QoS, message builders."""
