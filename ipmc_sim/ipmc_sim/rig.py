"""The simulated rig, one sample at a time: what the plant node and the device emulator run.

A real rig is sampled, not simulated in batches: at t_k the sensor is read while the
previous command is still held, then the new command is applied until t_{k+1}. `SimulatedRig`
keeps the plant state between samples and reproduces exactly that order (with the scalar
one-sample step of model/stepper.py), so a closed loop around it behaves as one around the
hardware (no ROS here; nodes wrap it).
"""
from dataclasses import dataclass
import math

import numpy as np

from .model.driver import VoltageDriver
from .model.dynamics import BeamMode, ReadingPath
from .model.errors import ConfigError
from .model.geometry import Geometry
from .model.parameters import load_parameters
from .model.plant import Plant, PlantState
from .model.stepper import step
from .model.sensor import LaserSensor

# The rig settings and their defaults: the chapter's IFT sample (35 x 10 x 0.2 mm, 5 mm
# clamped), the LG10A65PU laser, 10 Hz. The plant node declares one parameter per key.
RIG_DEFAULTS = {
    'parameters_file': 'config/materials/nafion_pt_table_2_2.yaml',
    'length_total_m': 0.035, 'length_clamped_m': 0.005, 'width_m': 0.010,
    'thickness_m': 0.0002, 'segment_length_m': 1e-3,
    'laser_position_m': 0.028, 'laser_resolution_m': 3e-6, 'laser_noise_m': 0.0, 'seed': 0,
    'medium': 'water', 'driver_limit_v': 3.0, 'allow_extrapolation': False,
    'sample_rate_hz': 10.0,
    # Rig features beyond the chapter's quasi-static model (model/dynamics.py); the
    # defaults leave them off.
    'mode_frequency_hz': 0.0, 'mode_damping_ratio': 0.3, 'sensor_delay_s': 0.0,
    'sensor_filter_s': 0.0,
}


@dataclass(frozen=True)
class RigSample:
    """What the rig reports at t_k."""

    sequence: int
    time_s: float            # t_k = sequence * sample_period_s [s]
    applied_voltage_v: float  # voltage held at t_k (the last command, after the driver) [V]
    current_a: float         # [A]
    displacement_m: float    # laser reading [m] (NaN: no valid reading)
    tip_angle_rad: float     # [rad]


class SimulatedRig:
    """A plant with a laser, stepped sample by sample with a zero-order-held voltage."""

    def __init__(self, plant: Plant, sample_period_s: float, path: ReadingPath = None):
        if plant.sensor is None:
            raise ValueError('the simulated rig needs a plant with a laser sensor')
        self.plant = plant
        self.sample_period_s = float(sample_period_s)
        # Beam mode, delay and laser filter (none: the chapter's quasi-static reading).
        self.path = path or ReadingPath(BeamMode(), 0.0, 0.0, self.sample_period_s)
        self.sequence = 0
        self.resets = -1
        self.reset()

    def reset(self):
        """Back to rest at 0 V; the sequence keeps counting so that samples stay unique.
        The n-th reset draws the laser noise from stream n of the seed: experiments after
        each other get independent noise (IFT's two experiments must), and the same seed
        replays the same series of experiments exactly."""
        self._state = PlantState()
        self.resets += 1
        self._rng = np.random.default_rng([self.plant.sensor.seed, self.resets])
        self._sample = self._reading(step(self.plant, self._state, 0.0, 0.0), at_rest=True)

    @property
    def sample(self) -> RigSample:
        """The reading at the current sample t_k."""
        return self._sample

    def advance(self, voltage_v: float) -> RigSample:
        """Hold `voltage_v` over [t_k, t_k+1), then read the rig at t_k+1."""
        if not math.isfinite(voltage_v):
            raise ValueError(f"'voltage' must be finite, got {voltage_v!r}")
        held = step(self.plant, self._state, voltage_v, self.sample_period_s)
        self._state = held.state
        self.sequence += 1
        self._sample = self._reading(held)
        return self._sample

    def _reading(self, held, at_rest=False) -> RigSample:
        curve = self.plant.beam.shape(np.array([held.moment_nm]))
        quasi_static = float(curve.displacement_at_x(self.plant.sensor.position_m)[0])
        if at_rest:
            self.path.reset(quasi_static)
            seen = quasi_static
        else:
            seen = self.path.advance(quasi_static)
        reading = self.plant.sensor.observe(np.array([seen]), self._rng)
        return RigSample(self.sequence, self.sequence * self.sample_period_s, held.voltage_v,
                         held.current_a, float(reading[0]), float(curve.tip_angle[0]))


def rig_from_settings(settings: dict) -> SimulatedRig:
    """Build the rig from RIG_DEFAULTS' keys (missing ones take the defaults)."""
    unknown = sorted(set(settings) - set(RIG_DEFAULTS))
    if unknown:
        raise ConfigError(f"unknown rig setting(s): {', '.join(unknown)}")
    s = {**RIG_DEFAULTS, **settings}
    if s['medium'] not in ('water', 'air'):
        raise ConfigError(f"'medium' must be one of water, air, got {s['medium']!r}")
    rate = s['sample_rate_hz']
    if not (isinstance(rate, (int, float)) and 1.0 <= rate <= 1000.0):
        raise ConfigError(f"'sample_rate_hz' must be in [1, 1000] Hz, got {rate!r}")
    plant = Plant(Geometry(s['length_total_m'], s['length_clamped_m'], s['width_m'],
                           s['thickness_m']),
                  load_parameters(s['parameters_file']), s['segment_length_m'],
                  VoltageDriver(s['driver_limit_v']),
                  LaserSensor(s['laser_position_m'], s['laser_resolution_m'],
                              s['laser_noise_m'], s['seed']),
                  s['allow_extrapolation'])
    period = 1.0 / s['sample_rate_hz']
    path = ReadingPath(BeamMode(s['mode_frequency_hz'], s['mode_damping_ratio']),
                       s['sensor_delay_s'], s['sensor_filter_s'], period)
    return SimulatedRig(plant, period, path)
