"""What a loop may control, in which unit, and how far its reference may go (pure).

The controller's `measured_signal` picks one: the laser's `displacement` [m] or a rotary
joint's `joint_angle` [rad]. The reference, the error, J and the gains are then in that
unit (gains per metre or per radian), though the fields keep their `_m` names (messages,
files and the bag's columns are one contract for both signals).

Each signal has a largest reference: beyond it a value is a unit error (millimetres given
as metres, degrees as radians), refused with the field and the range. The pure types
(reference.Reference, tuning.TuningSettings) take the bound of their own signal; a
Reference, which does not know its signal, takes the widest and is checked against its
signal where the signal is known (check_reference: the loaders of a parameter file, the
supervisor's goal).
"""
from dataclasses import dataclass
import math

from .errors import ConfigError


@dataclass(frozen=True)
class Signal:
    what: str          # in words, for reports and plots
    unit: str          # SI: reports and plots show a thousandth of it (mm, mrad)
    limit: float       # largest |reference| [unit]
    why: str           # of the limit, for the error message


SIGNALS = {
    'displacement': Signal('displacement', 'm', 0.05, 'no IPMC cantilever moves 5 cm'),
    # The joint's own end stops (plant_sim joint_limit_rad, 40 degrees) are checked against
    # the plant's settings where both are known (run_check); this is the widest a joint of
    # the device's table may have.
    'joint_angle': Signal('joint angle', 'rad', math.pi / 2, 'no joint turns past 90 degrees'),
}
MEASURED_SIGNALS = tuple(SIGNALS)
WIDEST_REFERENCE = max(s.limit for s in SIGNALS.values())


def signal_named(name: str) -> Signal:
    if name not in SIGNALS:
        raise ConfigError(f"'measured_signal' must be one of {', '.join(MEASURED_SIGNALS)}, "
                          f'got {name!r}')
    return SIGNALS[name]


def gain_units(unit: str = 'm') -> dict:
    """Kp, Ki, Kd's units for a loop on a signal in `unit` (m, or rad: per radian)."""
    return {'kp': f'V/{unit}', 'ki': f'V/({unit} s)', 'kd': f'V s/{unit}'}


def check_within(name: str, value: float, signal: str) -> float:
    """`value` [the signal's unit] if within +-the signal's limit, else ConfigError naming
    `name`, the range and why."""
    s = signal_named(signal)
    if not (math.isfinite(value) and abs(value) <= s.limit):
        raise ConfigError(f"'{name}' must be in [-{s.limit:g}, {s.limit:g}] {s.unit} for a loop "
                          f'on the {s.what} ({s.why}), got {value!r}')
    return value


def check_reference(reference, signal: str, prefix: str = 'reference'):
    """The reference (reference.Reference) if every value it takes is within the signal's
    limit, else ConfigError naming the field."""
    check_within(f'{prefix}.amplitude_m', reference.amplitude_m, signal)
    for i, level in enumerate(reference.levels_m):
        check_within(f'{prefix}.levels_m[{i}]', level, signal)
    return reference


def milli(value: float, unit: str) -> str:
    """`value` [unit] as a thousandth of it: '1.5 mm', '20 mrad'."""
    return f'{value * 1e3:.3g} m{unit}'


def micro_label(value: float, unit: str) -> str:
    """`value` [unit] for a file or bag name: '1500um', '20000urad'."""
    return f'{value * 1e6:.0f}u{unit}'
