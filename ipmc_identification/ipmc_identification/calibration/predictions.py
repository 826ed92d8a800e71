"""What the model says a recording should have shown, channel by channel.

A recording is simulated on its own strip (geometry, laser position) with the voltage it
recorded at the strip (the command where that is all it has) held from each sample to the
next, from rest. Channels compared with the model:

* `current_a`, every recording that measured it, read the recording's way (before or after
  the voltage change at each sample, RecordingInfo.current_sampled);
* `force_n`, blocked recordings: the force on the stop holding the tip at y = 0;
* `displacement_m`, free recordings: the laser reading at laser_position_m (delayed by
  `reading_delay_s` when the model file holds a laser delay).
"""
from dataclasses import dataclass
import functools
import math
from typing import Dict, Tuple

from ipmc_recordings.recording import Recording
import numpy as np
from scipy.interpolate import CubicSpline

from ipmc_common.errors import ConfigError
from ipmc_sim.model.beam import Beam
from ipmc_sim.model.dynamics import BeamMode, ReadingPath
from ipmc_sim.model.parameters import MaterialParameters
from ipmc_sim.model.plant import Plant
from ipmc_sim.model.sensor import LaserSensor

CHANNELS = ('current_a', 'force_n', 'displacement_m')
CHANNEL_OF_CONDITION = {'free': ('current_a', 'displacement_m'),
                        'blocked': ('current_a', 'force_n')}
GRID_TOLERANCE = 0.1        # a sample may be off its nominal instant by 10% of a period


class BlockedForceTable:
    """Blocked force F(M) of one beam, tabulated once.

    The stop's force depends on the moment only through kappa = M L / (E I): F L^2 / (E I)
    = f(kappa), one function per segmentation whatever E (the shape equations scale). A
    fit changes E and M at every evaluation; tabulating f once on a fine grid (cubic
    spline, error below 1e-10 of F, see the calibration tests) replaces a secant solve per
    sample by an interpolation. Beyond the table the exact solve is used.
    """

    KAPPA_MAX = 2.0          # a tip turned by 2 rad: beyond any blocked strip
    POINTS = 401

    def __init__(self, geometry, segment_length_m: float = 1e-3):
        unit = Beam(geometry, 1.0 / geometry.second_moment_m4, segment_length_m)   # E I = 1
        self.length_m = unit.length_m
        kappa = np.linspace(-self.KAPPA_MAX, self.KAPPA_MAX, self.POINTS)
        moments = kappa / self.length_m                      # E I = 1 on the unit beam
        # f(kappa) / kappa is smooth and even, 3/2 at 0 (small deflection: F = 3 M / 2 L).
        ratio = np.full(kappa.shape, 1.5)
        nonzero = kappa != 0
        ratio[nonzero] = (unit.blocked_force(moments[nonzero]) * self.length_m ** 2
                          / kappa[nonzero])
        self._ratio = CubicSpline(kappa, ratio)

    @staticmethod
    @functools.lru_cache(maxsize=32)
    def of(geometry, segment_length_m: float = 1e-3) -> 'BlockedForceTable':
        """The table of a geometry, made once per process: a fit builds a model of each
        recording per evaluation, and the table costs some hundred beam solves."""
        return BlockedForceTable(geometry, segment_length_m)

    def force_n(self, moment_nm: np.ndarray, beam: Beam) -> np.ndarray:
        EI = beam.flexural_rigidity
        kappa = moment_nm * self.length_m / EI
        inside = np.abs(kappa) <= self.KAPPA_MAX
        force = self._ratio(np.clip(kappa, -self.KAPPA_MAX, self.KAPPA_MAX)) * kappa * EI \
            / self.length_m ** 2
        if not inside.all():
            force[~inside] = beam.blocked_force(moment_nm[~inside])
        return force


def current_as_sampled(result, info) -> np.ndarray:
    """A simulation's current [A] on the grid as the recording read it: before or after the
    voltage change at each sample (RecordingInfo.current_sampled)."""
    return (result.current_before_switch_a if info.current_sampled == 'before_switch'
            else result.current_a)


@dataclass(frozen=True)
class RecordingModel:
    """One recording prepared for simulation: its input on a uniform grid and the samples
    of every channel compared."""

    name: str
    recording: Recording
    sample_period_s: float
    grid_index: np.ndarray          # sample i of the recording is grid sample grid_index[i]
    input_v: np.ndarray             # held input on the grid [V]
    measured: Dict[str, np.ndarray]  # channel -> recorded values (NaN: not measured)
    reading_delay_s: float = 0.0    # the laser's reading lags the strip by this [s]

    @classmethod
    def of(cls, name: str, recording: Recording) -> 'RecordingModel':
        info = recording.info
        if info.condition not in CHANNEL_OF_CONDITION:
            raise ConfigError(f"recording '{name}': condition '{info.condition}' cannot be "
                              f"calibrated on (accepted: {', '.join(CHANNEL_OF_CONDITION)})")
        if info.geometry is None:
            raise ConfigError(f"recording '{name}': no geometry (export it with --geometry, "
                              f'or give it in the CSV recording\'s YAML)')
        if info.condition == 'free' and info.laser_position_m is None:
            raise ConfigError(f"recording '{name}': a free recording needs laser_position_m")
        if len(recording) < 3:
            raise ConfigError(f"recording '{name}': {len(recording)} samples, at least 3 needed")
        t = recording.time_s - recording.time_s[0]
        h = float(np.median(np.diff(t)))
        k = np.round(t / h).astype(int)
        off = np.abs(t - k * h)
        if np.any(off > GRID_TOLERANCE * h) or np.any(np.diff(k) <= 0):
            bad = int(np.argmax(off > GRID_TOLERANCE * h)) if np.any(off > GRID_TOLERANCE * h) \
                else int(np.argmax(np.diff(k) <= 0)) + 1
            raise ConfigError(f"recording '{name}': sample {bad} at {t[bad]:.6g} s is off the "
                              f'{h:.6g} s grid by more than {GRID_TOLERANCE:.0%} of a period')
        voltage = recording.input_voltage_v
        if not np.all(np.isfinite(voltage[:-1])):
            bad = int(np.flatnonzero(~np.isfinite(voltage[:-1]))[0])
            raise ConfigError(f"recording '{name}': no voltage at sample {bad}")
        if not math.isfinite(voltage[-1]):      # a live bag's last: held as the one before
            voltage = np.append(voltage[:-1], voltage[-2])
        held = np.repeat(voltage, np.append(np.diff(k), 1))
        measured = {c: getattr(recording, c) for c in CHANNEL_OF_CONDITION[info.condition]
                    if recording.measured(c)}
        return cls(name, recording, h, k, held, measured)

    @property
    def channels(self) -> Tuple[str, ...]:
        return tuple(self.measured)

    @property
    def max_voltage_v(self) -> float:
        return float(np.max(np.abs(self.input_v)))

    def predict(self, params: MaterialParameters, channels=None,
                force_table: BlockedForceTable = None) -> Dict[str, np.ndarray]:
        """The model's value of each channel at each recorded sample."""
        channels = self.channels if channels is None else channels
        info = self.recording.info
        sensor = LaserSensor(info.laser_position_m) if 'displacement_m' in channels else None
        plant = Plant(info.geometry, params, sensor=sensor, allow_extrapolation=True)
        # The circuit stage compares currents alone: no mechanics to work out.
        result = plant.simulate(self.input_v, self.sample_period_s,
                                electrical_only=set(channels) <= {'current_a'})
        out = {}
        if 'current_a' in channels:
            out['current_a'] = current_as_sampled(result, info)[self.grid_index]
        if 'force_n' in channels:
            moment = result.moment_nm[self.grid_index]
            out['force_n'] = (force_table.force_n(moment, plant.beam) if force_table
                              else plant.beam.blocked_force(moment))
        if 'displacement_m' in channels:
            reading = result.sensor_m
            if self.reading_delay_s > 0:
                # The laser above has neither noise nor steps: delaying its reading is
                # delaying the displacement, as the rig's reading path does.
                path = ReadingPath(BeamMode(), self.reading_delay_s, 0.0, self.sample_period_s)
                reading = path.through(reading)
            out['displacement_m'] = reading[self.grid_index]
        return out


def nrmse(measured: np.ndarray, predicted: np.ndarray) -> float:
    """||y - y_hat|| / ||y - mean(y)|| over the measured samples (0: a perfect fit, 1: no
    better than the mean; MATLAB's goodnessOfFit 'NRMSE')."""
    ok = np.isfinite(measured) & np.isfinite(predicted)
    y, p = measured[ok], predicted[ok]
    spread = float(np.linalg.norm(y - y.mean())) if y.size else 0.0
    return float(np.linalg.norm(y - p)) / spread if spread > 0 else math.nan
