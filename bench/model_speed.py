"""Benchmark: the project's exact held-input simulation against scipy's solve_ivp.

60 s of a 3 V step and of a +/-3 V 0.1 Hz sinusoid at a 1 kHz output rate, 1 mm segments,
on the chapter's identification sample. The reference integrates the same circuit and
coupling equations, written out again here from the chapter (not imported from the model),
with solve_ivp (LSODA, rtol 1e-8) under the same held input, and maps stress to tip
displacement with the same beam. C_EM is continuous across voltage changes
(docs/model-note.md, section 6): the stress is the sum of C_EM's two partial fractions,
sigma = sigma_s + sigma_f with dsigma_i/dt = m_i sigma_i + A_i u, m_i the roots of
s^2 + P1 s + P2 and A_i its residues at them, u = I_B / L_B; each part keeps its value when
the voltage, and with it m_i and A_i, changes. (The controllable form K (Z q + q') with
q'' + P1 q' + P2 q = u, which this reference used before, is the same C_EM while V is
held but jumps the stress when K or Z does: on the sine it differs by 4%.) Both sides are
timed as medians of repeated runs (the reference is repeated only while that costs under
~3 s). Prints per case: wall times, their ratio, the real-time factor, the NRMSE of the tip
displacement and current against the reference, and the load average (a busy machine is
refused: bench/machine.py).

Last line: speedup_vs_solve_ivp=<x> realtime_factor=<y> nrmse=<z> (worst case of the two).

    ros2_ws/.venv/bin/python bench/model_speed.py     (after ros2_ws/setup.sh; sources nothing)
"""
import math
import pathlib
import statistics
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_sim'):
    sys.path.insert(0, str(REPO / pkg))

from machine import Phase, require_idle  # noqa: E402

from ipmc_sim.model.parameters import load_parameters  # noqa: E402
from ipmc_sim.model.plant import Plant  # noqa: E402

RATE_HZ, DURATION_S = 1000.0, 60.0
METHOD = 'LSODA'   # Radau needs minutes here: it restarts its Newton iteration at every input step


def partial_fractions(K, Z, P1, P2):
    """C_EM(s) = K (s + Z) / (s^2 + P1 s + P2) = A_s / (s - m_s) + A_f / (s - m_f): the
    roots m_s > m_f of the denominator and the residues A_i = K (m_i + Z) / (m_i - m_j)
    (the numerator over the other factor, at the root)."""
    half, disc = -0.5 * P1, 0.25 * P1 * P1 - P2
    root = math.sqrt(disc)
    m_s, m_f = half + root, half - root
    return (m_s, m_f), (K * (m_s + Z) / (m_s - m_f), K * (m_f + Z) / (m_f - m_s))


def reference_rhs(params, geo):
    """The chapter's circuit (Fig. 2.6) and C_EM, as one ODE with states
    [v1, v2, v3, v4, sigma_s, sigma_f]; returns rhs(t, x, V) and outputs(x, V)."""
    w, t = geo.width_m, geo.thickness_m
    gC, gB = geo.length_clamped_m * w / t, geo.length_beam_m * w / t
    R_e = params.sheet_resistance_ohm_per_square * geo.length_beam_m / w
    ident = params.identification_geometry
    igC = ident.length_clamped_m * ident.width_m / ident.thickness_m
    igB = ident.length_beam_m * ident.width_m / ident.thickness_m
    iRe = params.sheet_resistance_ohm_per_square * ident.length_beam_m / ident.width_m
    a = params.steady_current_coefficient_a_per_v3
    cache = {}

    def sigma_ss(v):
        # Steady state of the identification sample: a V^3 = V/R_ssC + V/(R_ssB + R_e).
        if v == 0:
            return 0.0
        if v not in cache:
            cache[v] = brentq(lambda y: igC * y + 1 / (1 / (igB * y) + iRe) - a * v * v,
                              1e-300, 1e3, xtol=1e-300, rtol=1e-15)
        return cache[v]

    def elements(V):
        v = abs(V)
        return (sigma_ss(v), params.rho_f_ohm_m(v), params.rho_s_ohm_m(v),
                params.eps_f_f_per_m(v), params.eps_s_f_per_m(v), params.coupling_gain_k(v),
                params.coupling_zero_z_per_s(v), params.coupling_p1_per_s(v),
                params.coupling_p2_per_s2(v))

    def currents(x, V, e):
        s, rf, rs = e[0], e[1], e[2]
        iC1, iC2 = gC / rf * (V - x[0]), gC / rs * (V - x[1])
        Vb = (V / R_e + gB / rf * x[2] + gB / rs * x[3]) / (1 / R_e + gB * s + gB / rf + gB / rs)
        iC = gC * s * V + iC1 + iC2
        iB = (V - Vb) / R_e
        return iC1, iC2, Vb, iC, iB

    def rhs(_, x, V):
        e = elements(V)
        s, rf, rs, ef, es, K, Z, P1, P2 = e
        iC1, iC2, Vb, _, iB = currents(x, V, e)
        (m_s, m_f), (A_s, A_f) = partial_fractions(K, Z, P1, P2)
        u = iB / geo.length_beam_m
        return [iC1 / (gC * ef), iC2 / (gC * es), (Vb - x[2]) / (rf * ef), (Vb - x[3]) / (rs * es),
                m_s * x[4] + A_s * u, m_f * x[5] + A_f * u]

    def outputs(x, V):
        e = elements(V)
        _, _, _, iC, iB = currents(x, V, e)
        return iC + iB, x[4] + x[5]
    return rhs, outputs


def reference(plant, voltage, h):
    rhs, outputs = reference_rhs(plant.params, plant.geometry)
    n = voltage.size
    t_eval = np.arange(n) * h

    def held(t, x):
        return rhs(t, x, voltage[min(int(t / h + 1e-9), n - 1)])
    sol = solve_ivp(held, (0.0, n * h), np.zeros(6), method=METHOD, rtol=1e-8, atol=1e-12,
                    t_eval=t_eval)
    out = np.array([outputs(sol.y[:, k], voltage[k]) for k in range(n)])
    tip = plant.beam.shape(plant.beam.moment_from_stress(out[:, 1])).tip_displacement
    return out[:, 0], tip


def nrmse(value, ref):
    return float(np.sqrt(np.mean((value - ref) ** 2)) / np.ptp(ref))


def main():
    require_idle()
    params = load_parameters(REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml')
    plant = Plant(params.identification_geometry, params, segment_length_m=1e-3)
    h = 1.0 / RATE_HZ
    t = np.arange(int(DURATION_S * RATE_HZ)) * h
    cases = {'step_3V': np.full(t.size, 3.0),
             'sine_3V_0.1Hz': 3.0 * np.sin(2 * np.pi * 0.1 * t)}
    worst = {'speedup': np.inf, 'rtf': np.inf, 'nrmse': 0.0}
    for name, v in cases.items():
        with Phase() as phase:
            times = []
            for _ in range(7):
                start = time.perf_counter()
                r = plant.simulate(v, h)
                times.append(time.perf_counter() - start)
            ours = statistics.median(times)
            # The reference is timed like the project (median of repeats) while a repeat is cheap.
            ref_times = []
            while not ref_times or (len(ref_times) < 5 and sum(ref_times) < 3.0):
                start = time.perf_counter()
                ref_current, ref_tip = reference(plant, v, h)
                ref_times.append(time.perf_counter() - start)
            ref_time = statistics.median(ref_times)
        err = max(nrmse(r.tip_displacement_m, ref_tip), nrmse(r.current_a, ref_current))
        speedup, rtf = ref_time / ours, DURATION_S / ours
        print(f'{name}: project {1e3 * ours:.1f} ms (median of 7), solve_ivp {ref_time:.2f} s '
              f'(median of {len(ref_times)}), '
              f'speedup {speedup:.0f}x, real-time factor {rtf:.0f}, nrmse {err:.2e}; '
              f'{phase.report()}')
        worst = {'speedup': min(worst['speedup'], speedup), 'rtf': min(worst['rtf'], rtf),
                 'nrmse': max(worst['nrmse'], err)}
    print(f"speedup_vs_solve_ivp={worst['speedup']:.0f} realtime_factor={worst['rtf']:.0f} "
          f"nrmse={worst['nrmse']:.2e}")


if __name__ == '__main__':
    main()
