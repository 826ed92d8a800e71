"""What every simulated device is to the plant node: a typed interface and its samples.

A device is one or more IPMC strips (its actuators, numbered from 0) and the mechanism they
drive, sampled every `sample_period_s`: at t_k it is read with the previous voltages still
held, then `advance` holds one new voltage per actuator until t_k+1 (the order of a real
rig, ipmc_sim/rig.py). The plant node, the studies and the closed loops talk to a device
through this interface only; which device runs is one setting (`device`, devices/__init__).
"""
from dataclasses import dataclass
import math
from typing import Protocol, Sequence, Tuple, runtime_checkable

from ipmc_common.errors import ConfigError


@dataclass(frozen=True)
class ActuatorReading:
    """One strip of a device at t_k."""

    # The driver's output held at t_k: the last command within its limits (a dead band lies
    # after it, between it and the strip) [V].
    applied_voltage_v: float
    current_a: float               # [A], positive into the positive electrode
    displacement_m: float          # its laser reading [m] (NaN: no laser or no reading)
    tip_angle_rad: float           # [rad] relative to the undeformed strip
    force_n: float = math.nan      # its tip's push on the mechanism [N] (NaN: none)


@dataclass(frozen=True)
class DeviceSample:
    """A device at t_k: every strip, in actuator order, and the mechanism's angle."""

    sequence: int
    time_s: float                  # t_k = sequence * sample_period_s [s]
    actuators: Tuple[ActuatorReading, ...]
    angle_rad: float = math.nan    # shaft or joint angle [rad] (NaN: no mechanism)

    # A one-strip device's reading by name (the cantilever's, the joint's): closed loops
    # and the single-actuator message read these.
    @property
    def only(self) -> ActuatorReading:
        if len(self.actuators) != 1:
            raise ConfigError(f'this device has {len(self.actuators)} actuators: read '
                              'actuators[k], not the one strip')
        return self.actuators[0]

    @property
    def applied_voltage_v(self) -> float:
        return self.only.applied_voltage_v

    @property
    def current_a(self) -> float:
        return self.only.current_a

    @property
    def displacement_m(self) -> float:
        return self.only.displacement_m

    @property
    def tip_angle_rad(self) -> float:
        return self.only.tip_angle_rad


@runtime_checkable
class Device(Protocol):
    """A sampled device: its actuators, its period and the sample it is at."""

    actuator_count: int            # strips, one voltage each
    sample_period_s: float         # [s]
    driver_limit_v: float          # the driver's output limit, every channel's [V]
    sequence: int                  # k of the present sample; +1 per advance, kept on reset

    @property
    def sample(self) -> DeviceSample:
        """The reading at t_k."""

    def reset(self) -> None:
        """Back to rest at 0 V on every actuator (the sequence keeps counting)."""

    def advance(self, voltages_v: Sequence[float]) -> DeviceSample:
        """Hold voltages_v[j] [V] on actuator j over [t_k, t_k+1), then read at t_k+1."""


class Mechanism(Protocol):
    """What one strip's tip drives (a linkage in a slot, devices/rotary_joint.py), advanced
    sample by sample from the strip's free moment."""

    def reset(self) -> None:
        """Back to rest at angle 0."""

    def advance(self, moment_nm: float, beam, duration_s: float) -> Tuple[float, float]:
        """Over duration_s [s] (0: only read) with the strip's moment [N m] (its free
        shape; `beam` gives its force at an imposed tip displacement): (the tip's push on
        the mechanism at the end [N], +y; the mechanism's angle [rad])."""


def checked_voltages(voltages_v: Sequence[float], actuator_count: int) -> Tuple[float, ...]:
    """voltages_v as floats, one per actuator and each finite, or a ConfigError naming the
    field."""
    try:
        values = tuple(float(v) for v in voltages_v)
    except TypeError:
        raise ConfigError(f"'voltages' must be a sequence of {actuator_count} voltage(s) [V], "
                          f'one per actuator, got {voltages_v!r}') from None
    if len(values) != actuator_count:
        raise ConfigError(f"'voltages' must hold {actuator_count} voltage(s) [V], one per "
                          f'actuator, got {len(values)}')
    for j, v in enumerate(values):
        if not math.isfinite(v):
            raise ConfigError(f"'voltages[{j}]' must be finite [V], got {v!r}")
    return values
