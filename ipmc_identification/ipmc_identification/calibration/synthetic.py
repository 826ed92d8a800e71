"""Recordings of a strip whose parameters are known: the model's own output with the rig's
noise (section 2.3's sensors), to check that calibration gets back what made them.

Noise (per sample, independent): laser 1 um rms, then quantised to its 3 um resolution
(Banner LG10A65PU); current 0.2 mA rms; force 2 mgf rms (a milligram-force load cell).
"""
from dataclasses import dataclass, fields, replace
from typing import Dict

from ipmc_recordings.recording import Recording, RecordingInfo
import numpy as np

from ipmc_common.geometry import Geometry
from ipmc_sim.model.errors import ModelError
from ipmc_sim.model.parameters import LinearInVoltage, MaterialParameters
from ipmc_sim.model.plant import Plant
from ipmc_sim.model.sensor import LaserSensor

GRAM_FORCE_N = 9.80665e-3


@dataclass(frozen=True)
class RigNoise:
    laser_std_m: float = 1e-6
    laser_resolution_m: float = 3e-6
    current_std_a: float = 0.2e-3
    force_std_n: float = 2e-3 * GRAM_FORCE_N


def scaled_parameters(params: MaterialParameters, rng: np.random.Generator, low=0.8,
                      high=1.25, max_v: float = 3.0) -> MaterialParameters:
    """`params` with every entry (each slope and intercept apart) times a factor drawn
    uniformly in [low, high]; drawn again until every line stays positive over [0, max_v]
    (with the model's 2% margin) and the coupling keeps two real poles."""
    scalars = ('sheet_resistance_ohm_per_square', 'steady_current_coefficient_a_per_v3',
               'youngs_modulus_pa')
    for _ in range(1000):
        changes = {}
        for f in fields(params):
            value = getattr(params, f.name)
            if isinstance(value, LinearInVoltage):
                changes[f.name] = LinearInVoltage(value.slope * rng.uniform(low, high),
                                                  value.intercept * rng.uniform(low, high))
            elif f.name in scalars:
                changes[f.name] = value * rng.uniform(low, high)
        candidate = replace(params, **changes)
        if candidate.extrapolation_limit_v() < max_v or any(
                line(0.0) <= 0 for line in candidate.voltage_dependent().values()):
            continue
        try:
            Plant(params.identification_geometry, candidate).simulate(
                np.array([1.0, 2.0, max_v]), 1.0)
        except ModelError:
            continue
        return candidate
    raise RuntimeError('no valid scaled parameter set in 1000 draws')


def synthetic_recording(params: MaterialParameters, geometry: Geometry, laser_position_m,
                        voltage_v, rate_hz: float, condition: str, rng: np.random.Generator,
                        noise: RigNoise = RigNoise(), description: str = '') -> Recording:
    """What the rig would record of the model driven by `voltage_v` (held, from rest): free
    (laser on the moving strip) or blocked (force on a stop at the tip, laser on a strip
    that does not move)."""
    voltage_v = np.asarray(voltage_v, dtype=float)
    n = voltage_v.size
    plant = Plant(geometry, params, sensor=LaserSensor(laser_position_m),
                  allow_extrapolation=True)
    result = plant.simulate(voltage_v, 1.0 / rate_hz, blocked_force=condition == 'blocked')
    seen = result.sensor_m if condition == 'free' else np.zeros(n)
    laser = seen + rng.normal(0.0, noise.laser_std_m, n)
    if noise.laser_resolution_m > 0:
        laser = np.round(laser / noise.laser_resolution_m) * noise.laser_resolution_m
    signals = dict(voltage_v=voltage_v, current_a=result.current_a
                   + rng.normal(0.0, noise.current_std_a, n), displacement_m=laser)
    if condition == 'blocked':
        signals['force_n'] = result.blocked_force_n + rng.normal(0.0, noise.force_std_n, n)
    info = RecordingInfo(condition=condition, sample_rate_hz=rate_hz, geometry=geometry,
                         laser_position_m=laser_position_m, description=description,
                         source='synthetic')
    return Recording.of(np.arange(n) / rate_hz, info, **signals)


def step_recordings(params: MaterialParameters, geometry: Geometry, laser_position_m: float,
                    rng: np.random.Generator, levels_v=(1.0, 2.0, 3.0), duration_s=60.0,
                    rate_hz=100.0, conditions=('free', 'blocked')) -> Dict[str, Recording]:
    """The chapter's identification set: a step from rest at each level, free and blocked."""
    n = int(round(duration_s * rate_hz))
    return {f'{c}_{v:g}V': synthetic_recording(params, geometry, laser_position_m,
                                               np.full(n, v), rate_hz, c, rng,
                                               description=f'{v:g} V step, {c}')
            for c in conditions for v in levels_v}
