"""One recorded experiment, whatever recorded it (pure): a bag from plant_sim or the driver, or
a lab logger's CSV file imported. Everything downstream (index, analyze, calibrate,
diagnose) takes a Recording.

Signals are arrays of one length, one entry per sample, SI units; NaN means "not measured"
at that sample (a logger without a force cell has force_n all NaN).
"""
from dataclasses import dataclass, field, replace
from typing import Dict, Optional

import numpy as np

from ipmc_common.errors import ConfigError
from ipmc_common.geometry import Geometry

CONDITIONS = ('free', 'blocked', 'joint', 'stepper')
MEDIA = ('water', 'air')
# When a sample's current was taken relative to the voltage change at that sample: a rig that
# reads its sensors, then writes the new command (plant_sim, the driver) samples just before
# it; a logger sampling all channels on the voltage's own clock, just after.
CURRENT_SAMPLING = ('after_switch', 'before_switch')
SIGNALS = ('voltage_command_v', 'voltage_v', 'current_a', 'displacement_m', 'force_n',
           'joint_angle_rad', 'reference_m')


@dataclass(frozen=True)
class RecordingInfo:
    """What a recording is of, and where it came from."""

    condition: str = 'free'                 # free | blocked | joint | stepper
    medium: str = 'water'                   # water | air
    sample_rate_hz: float = 0.0             # nominal [Hz]; the time column is the truth
    geometry: Optional[Geometry] = None     # the strip
    laser_position_m: Optional[float] = None   # from the clamp edge [m]
    started_at: str = ''                    # ISO 8601 of the first sample, '' unknown
    description: str = ''
    source: str = ''                        # 'csv', 'plant_sim', 'driver'
    source_file: str = ''                   # what was read
    source_sha256: str = ''                 # of the imported CSV (its bag keeps it)
    closed_loop: Dict = field(default_factory=dict)   # mode, gains, reference: closed loop
    current_sampled: str = 'after_switch'   # see CURRENT_SAMPLING

    def __post_init__(self):
        if self.condition not in CONDITIONS:
            raise ConfigError(f"'condition' must be one of {', '.join(CONDITIONS)}, got "
                              f'{self.condition!r}')
        if self.medium not in MEDIA:
            raise ConfigError(f"'medium' must be one of {', '.join(MEDIA)}, got "
                              f'{self.medium!r}')
        if self.current_sampled not in CURRENT_SAMPLING:
            raise ConfigError(f"'current_sampled' must be one of {', '.join(CURRENT_SAMPLING)}"
                              f', got {self.current_sampled!r}')


@dataclass(frozen=True)
class Recording:
    time_s: np.ndarray                      # [s], strictly increasing
    voltage_command_v: np.ndarray           # what the driver was told [V]
    voltage_v: np.ndarray                   # measured at the strip [V]
    current_a: np.ndarray                   # [A]
    displacement_m: np.ndarray              # laser reading [m]
    force_n: np.ndarray                     # on a stop at the tip, +y [N]
    joint_angle_rad: np.ndarray             # [rad]
    reference_m: np.ndarray                 # a closed loop's reference [m]
    info: RecordingInfo = RecordingInfo()
    extra: Dict[str, np.ndarray] = field(default_factory=dict)   # other columns, kept

    def __post_init__(self):
        n = np.asarray(self.time_s).size
        for name in ('time_s',) + SIGNALS:
            array = np.asarray(getattr(self, name), dtype=float)
            if array.shape != (n,):
                raise ValueError(f"'{name}' has {array.shape} samples, time_s {n}")
            object.__setattr__(self, name, array)
        object.__setattr__(self, 'extra', {k: np.asarray(v, dtype=float)
                                           for k, v in self.extra.items()})

    def __len__(self) -> int:
        return self.time_s.size

    @classmethod
    def of(cls, time_s, info: RecordingInfo = RecordingInfo(), extra=None, **signals):
        """A recording from the signals given; those not given are NaN (not measured)."""
        unknown = set(signals) - set(SIGNALS)
        if unknown:
            raise ValueError(f'unknown signal(s) {sorted(unknown)}')
        n = np.asarray(time_s).size
        values = {name: signals.get(name, np.full(n, np.nan)) for name in SIGNALS}
        return cls(time_s, info=info, extra=extra or {}, **values)

    def measured(self, name: str) -> bool:
        """True when the signal has at least one measured (finite) sample."""
        return bool(np.any(np.isfinite(getattr(self, name))))

    @property
    def input_voltage_v(self) -> np.ndarray:
        """The voltage the strip saw: measured where it was, the command elsewhere (the
        model's input; many loggers record only the command)."""
        return np.where(np.isfinite(self.voltage_v), self.voltage_v, self.voltage_command_v)

    def with_info(self, **changes) -> 'Recording':
        return replace(self, info=replace(self.info, **changes))


@dataclass(frozen=True)
class DeviceRecording:
    """A recorded run of a device of several strips (the stepper motor): per-strip signals
    as samples x strips (column j is strip j, in actuator order), the mechanism's angle, and
    the program that drove it (the run's metadata: actuator_count, voltage_v, step_time_s,
    pause_s, steps, strips_by_step). Same conventions as Recording: the voltage on a row is
    the one held from that row's time to the next; NaN: not measured."""

    time_s: np.ndarray                      # [s], strictly increasing
    voltage_command_v: np.ndarray           # samples x strips [V]
    voltage_v: np.ndarray                   # samples x strips [V]
    current_a: np.ndarray                   # samples x strips [A]
    displacement_m: np.ndarray              # samples x strips, each strip's laser [m]
    force_n: np.ndarray                     # samples x strips, each tip's push [N]
    angle_rad: np.ndarray                   # the shaft's angle from the run's start [rad]
    info: RecordingInfo = RecordingInfo(condition='stepper')
    program: Dict = field(default_factory=dict)

    STRIP_SIGNALS = ('voltage_command_v', 'voltage_v', 'current_a', 'displacement_m',
                     'force_n')

    def __post_init__(self):
        n = np.asarray(self.time_s).size
        object.__setattr__(self, 'time_s', np.asarray(self.time_s, dtype=float))
        object.__setattr__(self, 'angle_rad', np.asarray(self.angle_rad, dtype=float))
        if self.angle_rad.shape != (n,):
            raise ValueError(f"'angle_rad' has {self.angle_rad.shape} samples, time_s {n}")
        count = None
        for name in self.STRIP_SIGNALS:
            array = np.asarray(getattr(self, name), dtype=float)
            if array.ndim != 2 or array.shape[0] != n or (count is not None
                                                          and array.shape[1] != count):
                raise ValueError(f"'{name}' has shape {array.shape}: samples x strips, "
                                 f'{n} samples')
            count = array.shape[1]
            object.__setattr__(self, name, array)

    def __len__(self) -> int:
        return self.time_s.size

    @property
    def actuator_count(self) -> int:
        return self.voltage_v.shape[1]

    @property
    def input_voltage_v(self) -> np.ndarray:
        """What each strip saw: measured where it was, the command elsewhere."""
        return np.where(np.isfinite(self.voltage_v), self.voltage_v, self.voltage_command_v)
