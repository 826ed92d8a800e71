"""The chapter's model studies (section 2.2.4, Figs. 2.8-2.12) as plain computations.

Each function returns numbers only; `cli/model_figures.py` plots them and writes the table.
"""
from dataclasses import dataclass, replace

import numpy as np

from ipmc_common.geometry import Geometry

from .model.parameters import MaterialParameters
from .model.plant import Plant


@dataclass(frozen=True)
class StepMagnitudes:
    voltage_v: float
    peak_current_a: float
    final_current_a: float
    steady_current_a: float          # after the transients have died out (1 h)
    peak_displacement_m: float
    peak_time_s: float
    final_displacement_m: float
    peak_blocked_force_n: float
    final_blocked_force_n: float


def step_response(plant: Plant, voltage_v: float, duration_s: float = 60.0,
                  rate_hz: float = 100.0, blocked_force: bool = True):
    n = int(round(duration_s * rate_hz))
    return plant.simulate(np.full(n, float(voltage_v)), 1.0 / rate_hz,
                          blocked_force=blocked_force)


def step_magnitudes(plant: Plant, voltage_v: float, duration_s: float = 60.0) -> StepMagnitudes:
    r = step_response(plant, voltage_v, duration_s)
    # The model is exact for held inputs, so one 1 h sample gives the settled state.
    settled = plant.simulate(np.array([voltage_v, voltage_v]), 3600.0)
    y = r.tip_displacement_m
    k = int(np.argmax(np.abs(y)))
    return StepMagnitudes(
        voltage_v, float(r.current_a[np.argmax(np.abs(r.current_a))]), float(r.current_a[-1]),
        float(settled.current_a[-1]), float(y[k]), float(r.time_s[k]), float(y[-1]),
        float(r.blocked_force_n[np.argmax(np.abs(r.blocked_force_n))]),
        float(r.blocked_force_n[-1]))


def hysteresis(plant: Plant, frequency_hz: float, amplitude_v: float = 3.0,
               duration_s: float = 60.0, rate_hz: float = 200.0):
    """(voltage, current, tip displacement) over a sinusoid (Fig. 2.10)."""
    t = np.arange(int(round(duration_s * rate_hz))) / rate_hz
    v = amplitude_v * np.sin(2 * np.pi * frequency_hz * t)
    r = plant.simulate(v, 1.0 / rate_hz)
    return v, r.current_a, r.tip_displacement_m


def loop_area(x: np.ndarray, y: np.ndarray) -> float:
    """Area enclosed by a closed path (shoelace), e.g. one period of y against x."""
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def peak_force_at_displacements(plant: Plant, voltage_v: float, displacements_m,
                                duration_s: float = 60.0, rate_hz: float = 10.0):
    """Peak force on a stop holding the tip at each displacement during a step (Fig. 2.11).
    The peak is the extreme in the direction the voltage pushes; at 0 V the passive force."""
    n = int(round(duration_s * rate_hz))
    moment = plant.simulate(np.full(n, float(voltage_v)), 1.0 / rate_hz).moment_nm
    peaks = []
    for d in displacements_m:
        force = plant.beam.force_at_displacement(moment, d)
        peaks.append(force.max() if voltage_v > 0 else force.min() if voltage_v < 0
                     else force[-1])
    return np.asarray(peaks)


def sample_with_length(geometry: Geometry, length_total_m: float,
                       length_clamped_m: float = 0.005) -> Geometry:
    return replace(geometry, length_total_m=length_total_m, length_clamped_m=length_clamped_m)


def scaled_plant(params: MaterialParameters, length_total_m: float,
                 length_clamped_m: float = 0.005) -> Plant:
    return Plant(sample_with_length(params.identification_geometry, length_total_m,
                                    length_clamped_m), params)
