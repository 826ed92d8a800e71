"""The simulated rig, one sample at a time: what the plant node and the device emulator run.

A real rig is sampled, not simulated in batches: at t_k the sensor is read while the
previous command is still held, then the new command is applied until t_{k+1}. `SimulatedRig`
keeps the plant state between samples and reproduces exactly that order, so a closed loop
around it behaves as one around the hardware (no ROS here; nodes wrap it).
"""
from dataclasses import dataclass
import math

import numpy as np

from .model.driver import VoltageDriver
from .model.errors import ConfigError
from .model.geometry import Geometry
from .model.parameters import load_parameters
from .model.plant import Plant, PlantState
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

    def __init__(self, plant: Plant, sample_period_s: float):
        if plant.sensor is None:
            raise ValueError('the simulated rig needs a plant with a laser sensor')
        self.plant = plant
        # The rig reads the laser itself (one sample, its own noise stream); the plant it
        # steps carries no sensor so the elastic curve is not built twice.
        self.sensor = plant.sensor
        self._stepped = Plant(plant.geometry, plant.params, plant.beam.segment_length_m,
                              plant.driver, None, plant.allow_extrapolation)
        self.sample_period_s = float(sample_period_s)
        self.sequence = 0
        self.reset()

    def reset(self):
        """Back to rest at 0 V, the noise generator restarted from the seed; the sequence
        keeps counting so that samples stay unique."""
        self._state = PlantState()
        self._held_v = 0.0
        self._rng = np.random.default_rng(self.sensor.seed)
        self._sample = self._observe(self._state, 0.0)

    @property
    def sample(self) -> RigSample:
        """The reading at the current sample t_k."""
        return self._sample

    def advance(self, voltage_v: float) -> RigSample:
        """Hold `voltage_v` over [t_k, t_k+1), then read the rig at t_k+1."""
        if not math.isfinite(voltage_v):
            raise ValueError(f"'voltage' must be finite, got {voltage_v!r}")
        h = self.sample_period_s
        # Two samples of the held voltage: index 1 is t_k+1 with the command still held.
        result = self._stepped.simulate(np.array([voltage_v, voltage_v]), h, self._state)
        self._state = result.state_at(1)
        self._held_v = float(result.voltage_v[1])
        self.sequence += 1
        self._sample = self._reading(result, 1)
        return self._sample

    def _observe(self, state: PlantState, voltage_v: float) -> RigSample:
        return self._reading(self._stepped.simulate(np.array([voltage_v]), self.sample_period_s,
                                                    state), 0)

    def _reading(self, result, k: int) -> RigSample:
        curve = self._stepped.beam.shape(result.moment_nm[k:k + 1])
        reading = self.sensor.measure(curve, self._rng)
        return RigSample(self.sequence, self.sequence * self.sample_period_s,
                         float(result.voltage_v[k]), float(result.current_a[k]),
                         float(reading[0]), float(result.tip_angle_rad[k]))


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
    return SimulatedRig(plant, 1.0 / s['sample_rate_hz'])
