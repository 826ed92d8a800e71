"""Declaring node parameters with unit, range and choices, and refusing unknown ones.

rclpy checks a declared range itself; this adds the two checks it lacks: string choices,
and parameter-file keys that no parameter was declared for (rclpy ignores those silently, so
a misspelt key would run with the default). Every failure is a ConfigError naming the
parameter, so run_node stops the node with exit 2.
"""
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException, ParameterException

from ..errors import ConfigError
from ..settings import SettingsTable

# Declared by rclpy itself on every node.
_BUILT_IN = {'use_sim_time', 'start_type_description_service'}


def declare(node, name: str, default, description: str, low=None, high=None, choices=None):
    """Declare `name` with its description (say the unit there) and range; return its value."""
    descriptor = ParameterDescriptor(description=description)
    if low is not None:
        if isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                                  to_value=float(high))]
        else:
            descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high),
                                                     step=1)]
    try:
        value = node.declare_parameter(name, default, descriptor).value
    except (InvalidParameterValueException, ParameterException) as err:
        accepted = f'in [{low:g}, {high:g}]' if low is not None else f'a {type(default).__name__}'
        raise ConfigError(f"parameter '{name}' must be {accepted} ({description}): "
                          f"{err}") from err
    if choices is not None and value not in choices:
        raise ConfigError(f"parameter '{name}' must be one of {', '.join(choices)}, "
                          f"got {value!r}")
    return value


def declare_settings(node, table: SettingsTable) -> dict:
    """One parameter per entry of a settings table; returns {name: value}."""
    return {name: declare(node, name, s.default, s.description, s.low, s.high, s.choices)
            for name, s in table.items()}


def reject_unknown_overrides(node):
    """Raise if the parameter file set a key this node did not declare."""
    # rclpy keeps the overrides from --params-file / -p in this attribute (no public getter).
    overrides = set(getattr(node, '_parameter_overrides', {}))
    unknown = sorted(k for k in overrides - _BUILT_IN
                     if not node.has_parameter(k) and not k.startswith('qos_overrides.'))
    if unknown:
        raise ConfigError(f"unknown parameter(s) for node '{node.get_name()}': "
                          f"{', '.join(unknown)}")
