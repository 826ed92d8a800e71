"""Input voltage signals for simulations: steps, sinusoids, pulse trains, stairs, recordings.

Each signal is a frozen description with `sample(duration_s, rate_hz)`, returning the voltage
[V] held over each sample [t_k, t_k + 1/rate), t_k = k / rate.
"""
import csv
from dataclasses import dataclass
import math
import pathlib
from typing import Tuple

import numpy as np

from .model.errors import ConfigError


def sample_times(duration_s: float, rate_hz: float) -> np.ndarray:
    count = int(round(duration_s * rate_hz))
    if count < 1:
        raise ConfigError(f"'duration_s' x 'output_rate_hz' must give at least one sample, got "
                          f"{duration_s:g} s x {rate_hz:g} Hz")
    return np.arange(count) / rate_hz


@dataclass(frozen=True)
class Step:
    """amplitude_v from start_s on, 0 V before [V, s]."""
    amplitude_v: float
    start_s: float = 0.0

    def sample(self, duration_s, rate_hz):
        t = sample_times(duration_s, rate_hz)
        return np.where(t >= self.start_s - 1e-12, self.amplitude_v, 0.0)


@dataclass(frozen=True)
class Sine:
    """offset_v + amplitude_v sin(2 pi frequency_hz t + phase_rad) [V, Hz, rad]."""
    amplitude_v: float
    frequency_hz: float
    phase_rad: float = 0.0
    offset_v: float = 0.0

    def sample(self, duration_s, rate_hz):
        t = sample_times(duration_s, rate_hz)
        return self.offset_v + self.amplitude_v * np.sin(
            2 * math.pi * self.frequency_hz * t + self.phase_rad)


@dataclass(frozen=True)
class PulseTrain:
    """Pulses of amplitude_v lasting width_s every period_s, from start_s [V, s]. With
    bipolar, successive pulses alternate in sign (the stepper motor's +/-3 V drive)."""
    amplitude_v: float
    period_s: float
    width_s: float
    start_s: float = 0.0
    bipolar: bool = False

    def sample(self, duration_s, rate_hz):
        t = sample_times(duration_s, rate_hz) - self.start_s
        index = np.floor(t / self.period_s + 1e-9)
        on = (t >= -1e-12) & (t - index * self.period_s < self.width_s - 1e-12)
        sign = np.where(self.bipolar & (index % 2 == 1), -1.0, 1.0)
        return np.where(on, sign * self.amplitude_v, 0.0)


@dataclass(frozen=True)
class Stairs:
    """levels_v in turn, each held for step_duration_s [V, s]; the last level then holds."""
    levels_v: Tuple[float, ...]
    step_duration_s: float

    def sample(self, duration_s, rate_hz):
        t = sample_times(duration_s, rate_hz)
        index = np.minimum((t / self.step_duration_s + 1e-9).astype(int), len(self.levels_v) - 1)
        return np.asarray(self.levels_v, dtype=float)[index]


@dataclass(frozen=True)
class Recorded:
    """A recorded voltage from a CSV file with columns time_s, voltage_v; each sample takes
    the last recorded value at or before its time (zero-order hold)."""
    time_s: Tuple[float, ...]
    voltage_v: Tuple[float, ...]

    @classmethod
    def from_csv(cls, path) -> 'Recorded':
        path = pathlib.Path(path)
        try:
            with path.open(newline='') as f:
                lines = list(csv.reader(f))
        except OSError as err:
            raise ConfigError(f"cannot read recorded input '{path}': {err.strerror}") from err
        except (UnicodeDecodeError, csv.Error) as err:
            raise ConfigError(f"recorded input '{path}' is not a CSV text file ({err})") from err
        header = lines[0] if lines else []
        if not {'time_s', 'voltage_v'} <= set(header):
            raise ConfigError(f"recorded input '{path}' must have columns time_s, "
                              f"voltage_v; got {header}")
        columns = (header.index('time_s'), header.index('voltage_v'))
        rows = []
        for number, cells in enumerate(lines[1:], start=2):
            if len(cells) != len(header):
                raise ConfigError(f"recorded input '{path}', line {number}: {len(cells)} "
                                  f'cells, the header has {len(header)}')
            try:
                rows.append(tuple(float(cells[c]) for c in columns))
            except ValueError:
                raise ConfigError(f"recorded input '{path}', line {number}: non-numeric "
                                  f'time_s or voltage_v {[cells[c] for c in columns]}') from None
        if not rows:
            raise ConfigError(f"recorded input '{path}' has no samples")
        t, v = zip(*rows)
        if not all(math.isfinite(x) for x in t + v):
            raise ConfigError(f"recorded input '{path}': time_s and voltage_v must be finite")
        if any(b <= a for a, b in zip(t, t[1:])):
            raise ConfigError(f"recorded input '{path}': time_s must be strictly increasing")
        return cls(t, v)

    def sample(self, duration_s, rate_hz):
        t = sample_times(duration_s, rate_hz)
        index = np.searchsorted(np.asarray(self.time_s), t + 1e-12, side='right') - 1
        return np.where(index >= 0, np.asarray(self.voltage_v)[np.maximum(index, 0)], 0.0)
