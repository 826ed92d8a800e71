"""One held sample at a time, in scalar arithmetic: what a sampled rig needs.

`Plant.simulate` discretises whole series with array operations; for a single sample its
fixed cost (~0.7 ms of small-array overhead) dominates a closed loop at 10-1000 Hz.
`hold_sample` advances the same blocks over one held sample with Python floats (~0.1 ms).
(Named so, not "stepper": the stepper is the IPMC stepper motor of chapter section 2.3.)
The physics is not repeated: element values come from the components themselves
(`ElectrodeSection.elements`, `steady_conductivity`, `Coupling.coefficients`, `Beam`);
only the two-state exact step of kernels.py/runs.py is written out here for scalars (tested
equal to `Plant.simulate`).
"""
from dataclasses import dataclass
import math

import numpy as np

from .circuit import ElectrodeSection, node_equation, steady_conductivity
from .coupling import Coupling, coupling_input
from .errors import ConfigError, ModelError
from .plant import Plant, PlantState
from .segments import ExponentialSegments


@dataclass(frozen=True)
class HeldSample:
    """The plant at the end of a held sample, the voltage still applied."""

    state: PlantState
    voltage_v: float     # applied (after the driver) [V]
    current_a: float     # total current [A]
    stress_pa: float     # induced stress [Pa]
    moment_nm: float     # EIM [N m]
    beam_current_a: float = 0.0   # the free (beam) section's share of current_a [A]


def _modes(a00, a01, a10, a11, what):
    """Eigenvalues (larger first) of a real 2x2 matrix and the projector on the first,
    P0 = (A - l1 I) / (l0 - l1), as (p00, p01, p10, p11); P1 = I - P0."""
    half, det = 0.5 * (a00 + a11), a00 * a11 - a01 * a10
    disc = half * half - det
    if disc <= 1e-12 * max(half * half, abs(det)):
        raise ModelError(f'{what}: eigenvalues not real and distinct '
                         f'(trace/2 = {half:g}, det = {det:g})')
    root = math.sqrt(disc)
    l0, l1 = half + root, half - root
    k = 1.0 / (l0 - l1)
    return l0, l1, ((a00 - l1) * k, a01 * k, a10 * k, (a11 - l1) * k)


def _project(P, x0, x1):
    """(P0 x, P1 x) for a vector x = (x0, x1)."""
    y0, y1 = P[0] * x0 + P[1] * x1, P[2] * x0 + P[3] * x1
    return (y0, y1), (x0 - y0, x1 - y1)


def _conv(a, b, h):
    """Integral over [0, h] of exp(a (h - s)) exp(b s) (kernels._exp_convolution, in plain
    Python)."""
    gap = abs(a - b)
    ratio = h if gap == 0.0 else -math.expm1(-gap * h) / gap
    return ratio * math.exp(max(a, b) * h)


# A section's elements, node equation and modes depend on |V| alone, and a held series
# (a stepper's pulses, a step response) visits a few levels again and again: each section
# keeps its last levels' (a sample's element values cost two thirds of its time).
_LEVELS_KEPT = 256


def _section_level(section: ElectrodeSection, va: float):
    """(G_ss, R, d, e0, e1, l0, l1, P) of the section at |V| = va."""
    levels = section.__dict__.setdefault('_held_levels', {})
    level = levels.get(va)
    if level is None:
        if len(levels) >= _LEVELS_KEPT:
            levels.clear()
        G_ss, G_f, G_s, C_f, C_s = (float(q) for q in section.elements(
            va, steady_conductivity(section.params, va)))
        R = section.series_resistance_ohm
        _, w0, w1, d, e0, e1 = node_equation(G_ss, G_f, G_s, R)
        r0, r1 = G_f / C_f, G_s / C_s
        l0, l1, P = _modes(r0 * (w0 - 1.0), r0 * w1, r1 * w0, r1 * (w1 - 1.0),
                           'electrode section')
        level = levels[va] = (G_ss, R, d, e0, e1, l0, l1, P)
    return level


def _section(section: ElectrodeSection, v, x, h):
    """Capacitor voltages and current at h, and the current over [0, h] as
    (constant, amplitude_0, amplitude_1, rate_0, rate_1)."""
    G_ss, R, d, e0, e1, l0, l1, P = _section_level(section, abs(v))
    x_ss = v / (1.0 + R * G_ss)
    p0, p1 = _project(P, x[0] - x_ss, x[1] - x_ss)
    E0, E1 = math.exp(l0 * h), math.exp(l1 * h)
    x_h = (x_ss + E0 * p0[0] + E1 * p1[0], x_ss + E0 * p0[1] + E1 * p1[1])
    segments = (d * v + (e0 + e1) * x_ss, e0 * p0[0] + e1 * p0[1], e0 * p1[0] + e1 * p1[1],
                l0, l1)
    return x_h, d * v + e0 * x_h[0] + e1 * x_h[1], segments


def _coupling(coupling: Coupling, v, u, q, h):
    """The two parts of the stress at h (Coupling's modal form), driven by
    u = (c, a0, a1, r0, r1) [A/m]; and the stress, their sum."""
    levels = coupling.__dict__.setdefault('_held_levels', {})     # as _section_level's
    modes = levels.get(abs(v))
    if modes is None:
        if len(levels) >= _LEVELS_KEPT:
            levels.clear()
        modes = levels[abs(v)] = tuple(tuple(float(x) for x in pair)
                                       for pair in coupling.modes(abs(v)))
    (m0, m1), (b0, b1) = modes
    c, a0, a1, r0, r1 = u
    q_h = tuple(math.exp(m * h) * qi + b * (c * _conv(m, 0.0, h) + a0 * _conv(m, r0, h)
                                            + a1 * _conv(m, r1, h))
                for m, b, qi in ((m0, b0, q[0]), (m1, b1, q[1])))
    return q_h, q_h[0] + q_h[1]


def _applied(plant: Plant, command_v) -> float:
    """The driver's output for the command, checked as the plant checks a series. A finite
    command within the identified range takes the plain float path: the array checks cost
    a quarter of a sample and would pass it unchanged; anything else goes through them
    (and their errors)."""
    limit = plant.driver.limit_v
    if isinstance(command_v, float) and math.isfinite(command_v):
        v = min(max(command_v, -limit), limit)
        if abs(v) <= plant.params.identified_voltage_max_v:
            return v
    applied, _ = plant.driver.apply(np.array([command_v]))
    plant.params.check_voltage(applied, plant.allow_extrapolation)
    return float(applied[0])


def hold_sample(plant: Plant, state: PlantState, command_v: float, h: float,
                input_gain: float = 1.0) -> HeldSample:
    """Hold `command_v` [V] for h [s] >= 0 from `state`; the plant at the end of it.
    `input_gain` scales the coupling input over the sample (an electrode that gives more
    one way than the other, model/augmented.py)."""
    if not (math.isfinite(h) and h >= 0):
        raise ConfigError(f"'sample_period_s' must be in [0, inf) s, got {h!r}")
    v = _applied(plant, command_v)
    xc, ic, _ = _section(plant.circuit.clamped, v, state.clamped_v, h)
    xb, ib, beam_current = _section(plant.circuit.beam, v, state.beam_v, h)
    c, a0, a1, r0, r1 = beam_current
    u = coupling_input(ExponentialSegments(c, np.array([a0, a1]), np.array([r0, r1])),
                       plant.geometry)
    u = (input_gain * float(u.constant), input_gain * float(u.amplitude[0]),
         input_gain * float(u.amplitude[1]), r0, r1)
    q, stress = _coupling(plant.coupling, v, u, state.coupling, h)
    moment = float(plant.beam.moment_from_stress(stress))
    return HeldSample(PlantState(np.array(xc), np.array(xb), np.array(q)), v,
                      float(ic + ib), float(stress), moment, float(ib))
