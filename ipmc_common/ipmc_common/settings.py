"""Tables of named settings, each with its default, unit, range and choices (pure).

One table describes a set of settings once: a node declares one ROS parameter per entry
(`ipmc_common.ros.params.declare_settings`), and offline tools check a plain mapping against
the same table (`check_settings`), so the two cannot disagree on a name, a range or a
default. The type of a setting is the type of its default (1.0: float, 1: int, 'a': str,
True: bool, ['a']: a list of strings), as for ROS 2 parameters.
"""
from dataclasses import dataclass
from typing import Dict, Mapping, Optional, Tuple

from .checks import check_range, is_number
from .errors import ConfigError


@dataclass(frozen=True)
class Setting:
    default: object
    description: str                       # what it is, with its unit in brackets
    low: Optional[float] = None            # closed range [low, high] for numbers
    high: Optional[float] = None
    choices: Optional[Tuple[str, ...]] = None

    def check(self, name: str, value):
        """The value, of the setting's type, or ConfigError naming `name` and the range."""
        kind = type(self.default)
        if kind is list:
            if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
                raise ConfigError(f"'{name}' must be a list of strings ({self.description}), "
                                  f'got {value!r}')
            return list(value)
        if kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f"'{name}' must be true or false ({self.description}), "
                                  f'got {value!r}')
            return value
        if kind is str:
            if not isinstance(value, str):
                raise ConfigError(f"'{name}' must be a string ({self.description}), "
                                  f'got {value!r}')
            if self.choices is not None and value not in self.choices:
                raise ConfigError(f"'{name}' must be one of {', '.join(self.choices)}, "
                                  f'got {value!r}')
            return value
        if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise ConfigError(f"'{name}' must be an integer ({self.description}), "
                              f'got {value!r}')
        if not is_number(value):
            raise ConfigError(f"'{name}' must be a number ({self.description}), got {value!r}")
        if self.low is not None:
            check_range(name, value, self.low, self.high, self.unit)
        return kind(value)

    @property
    def unit(self) -> str:
        """The unit named in brackets at the end of the description, or ''."""
        text = self.description.rstrip()
        if text.endswith(']') and '[' in text:
            return text[text.rindex('[') + 1:-1]
        return ''


SettingsTable = Mapping[str, Setting]


def defaults(table: SettingsTable) -> Dict[str, object]:
    return {name: s.default for name, s in table.items()}


def check_settings(table: SettingsTable, values: Mapping, where: str) -> Dict[str, object]:
    """Every setting of `table`, from `values` or its default; unknown keys are refused."""
    unknown = sorted(set(values) - set(table))
    if unknown:
        raise ConfigError(f"unknown {where} setting(s): {', '.join(unknown)} "
                          f"(accepted: {', '.join(sorted(table))})")
    return {name: s.check(name, values[name]) if name in values else s.default
            for name, s in table.items()}
