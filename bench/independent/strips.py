"""Drawing a strip for a case: geometry over a wide range, Table 2.2 scaled 0.5-2x, the
laser somewhere along the free length, and a quick nominal probe (a step at the top
voltage) so the session stays where a laser still sees the strip."""
from dataclasses import dataclass
import math

import numpy as np

from .effects import CoreHooks
from .material import Strip, load_table, scaled
from .physics import STATE_SIZE, StripPhysics

GEOMETRY_RANGE_M = {'length_total_m': (0.015, 0.050), 'length_clamped_m': (0.003, 0.006),
                    'width_m': (0.003, 0.010), 'thickness_m': (0.15e-3, 0.8e-3)}
SCALE_RANGE = {'sheet_resistance': (0.5, 2.0), 'steady_current': (0.5, 2.0),
               'conductance': (0.5, 2.0), 'capacitance': (0.5, 2.0),
               'coupling_gain': (0.5, 2.0), 'coupling_rate': (0.7, 1.4), 'modulus': (0.5, 2.0)}
MAX_BEND_RAD = 0.6          # kappa L_B at the top voltage: the laser keeps its spot
MIN_READING_M = 1.5e-4      # the laser's peak reading at the top voltage
MAX_SLOWEST_S = 60.0        # slowest relaxation at 0 V: the lab waits 9 of them between


@dataclass(frozen=True)
class Probe:
    """The nominal strip on a step at v [V] held `seconds` (at 50 Hz)."""

    voltage_v: float
    peak_curvature_per_m: float
    peak_current_a: float        # just after the switch
    end_current_a: float         # at the end (near the steady current)
    peak_reading_m: float        # at the laser, small deflection
    peak_rate_m_per_s: float     # fastest change of the reading (just after a switch)
    peak_force_n: float          # blocked on a stop at the tip, small deflection
    seconds: float = 30.0        # how long the step was held [s]


def probe(strip: Strip, v: float, hooks: CoreHooks = None, seconds: float = 30.0) -> Probe:
    ph = StripPhysics(strip, hooks or CoreHooks())
    h = 0.02
    run = ph.run(np.full(int(seconds / h), v), h, [0.0] * STATE_SIZE, 0.0, ph.substeps_for(h))
    modulus = strip.material.youngs_pa
    if ph.hooks.hydration is not None:
        modulus *= ph.hooks.hydration.factors(0.0)[3]
    kappa = np.abs(run['fine_moment_nm']) / (modulus * strip.second_moment_m4)
    k = float(np.max(kappa))
    reading = 0.5 * kappa * strip.laser_position_m ** 2
    dt = h / ph.substeps_for(h)
    moment = float(np.max(np.abs(run['fine_moment_nm'])))
    return Probe(v, k, float(np.max(np.abs(run['current_after_a']))),
                 float(abs(run['current_after_a'][-1])), float(np.max(reading)),
                 float(np.max(np.abs(np.diff(reading)))) / dt,
                 1.5 * moment / strip.length_beam_m, seconds)


def slowest_time_constant_s(strip: Strip) -> float:
    """The slowest relaxation at 0 V [s]: of the RC branches (the free section's through
    R_e) and of C_EM's slow pole."""
    ph = StripPhysics(strip, CoreHooks())
    rho_f, rho_s, eps_f, eps_s, _ = ph.laws(0.0)
    slowest = 0.0
    for g, r in ((ph.g_c, 0.0), (ph.g_b, ph.r_e0)):
        gf, gs, cf, cs = g / rho_f, g / rho_s, g * eps_f, g * eps_s
        # node voltage at 0 V: vb = (gf vf + gs vs) / (1/r + gf + gs)  (vb = 0 when r = 0)
        den = (1.0 / r + gf + gs) if r > 0 else math.inf
        wf, ws = gf / den, gs / den
        a = np.array([[gf * (wf - 1.0) / cf, gf * ws / cf], [gs * wf / cs, gs * (ws - 1.0) / cs]])
        slowest = max(slowest, float(np.max(-1.0 / np.linalg.eigvals(a).real)))
    return max(slowest, -1.0 / ph.modes(0.0)[0])


def _log_uniform(rng, low, high):
    return float(math.exp(rng.uniform(math.log(low), math.log(high))))


def draw_strip(rng: np.random.Generator, medium: str = 'water', v_max_range=(2.0, 3.0),
               mode_band_hz=None, accept=None, thin: bool = False, tries: int = 6000):
    """(strip, top voltage [V], probe at it, slowest time constant [s]): geometry and scales
    drawn until the strip bends visibly but stays within MAX_BEND_RAD at a top voltage in
    v_max_range, relaxes within MAX_SLOWEST_S, and, with mode_band_hz, until its first
    bending mode lies in that band; `accept(strip, probe)` may ask more; `thin` draws the
    thickness from the thinner half only (faster strips)."""
    table = load_table()
    for _ in range(tries):
        g = {k: (_log_uniform(rng, *r) if k == 'thickness_m' else float(rng.uniform(*r)))
             for k, r in GEOMETRY_RANGE_M.items()}
        if thin:
            g['thickness_m'] = _log_uniform(rng, 0.15e-3, 0.4e-3)
        if mode_band_hz is not None:    # a mode of a few Hz: long and thin strips
            g['length_total_m'] = float(rng.uniform(0.032, 0.050))
            g['thickness_m'] = _log_uniform(rng, 0.15e-3, 0.45e-3)
        g = {k: round(v, 6) for k, v in g.items()}
        scales = {k: round(_log_uniform(rng, *r), 4) for k, r in SCALE_RANGE.items()}
        lb = g['length_total_m'] - g['length_clamped_m']
        laser = round(float(rng.uniform(0.45, 0.9)) * lb, 5)
        strip = Strip(**g, material=scaled(table, scales), medium=medium,
                      laser_position_m=laser,
                      density_kg_per_m3=round(float(rng.uniform(1900, 2300)), 1),
                      added_mass_coefficient=round(float(rng.uniform(0.9, 1.3)), 3),
                      scales=tuple(sorted(scales.items())))
        if mode_band_hz is not None:
            f1 = strip.first_mode_rad_per_s() / (2 * math.pi)
            if not mode_band_hz[0] <= f1 <= mode_band_hz[1]:
                continue
        slowest = slowest_time_constant_s(strip)
        if slowest > MAX_SLOWEST_S:
            continue
        for v_max in (3.0, 2.7, 2.4, 2.1, 1.8, 1.5):
            if not v_max_range[0] <= v_max <= v_max_range[1]:
                continue
            p = probe(strip, v_max)
            if p.peak_curvature_per_m * lb <= MAX_BEND_RAD:
                break
        else:
            continue
        if p.peak_curvature_per_m * lb > MAX_BEND_RAD or p.peak_reading_m < MIN_READING_M:
            continue
        if p.peak_current_a > 3.0 or (accept is not None and not accept(strip, p)):
            continue
        return strip, v_max, p, slowest
    raise RuntimeError('no strip found within the ranges (widen them)')
