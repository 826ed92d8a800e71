"""Circuit checks against closed forms and an independent ODE solve."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ipmc_sim.model.circuit import Circuit, ElectrodeSection, steady_conductivity
from ipmc_sim.model.runs import Runs


def test_clamped_rc_branches_follow_closed_form(params):
    # A section without series resistance: each branch charges as V (1 - exp(-t / (R C)))
    # and the section current is V (G_ss + G_f exp(-t/tau_f) + G_s exp(-t/tau_s)).
    geo = params.identification_geometry
    section = ElectrodeSection(geo.length_clamped_m, geo, params, 0.0)
    v = 2.0
    h, n = 0.01, 3000
    sigma_ss = steady_conductivity(params, np.full(n, v))
    r = section.respond(Runs.of(np.full(n, v), h), np.zeros(2))
    t = np.arange(n + 1) * h
    g = geo.length_clamped_m * geo.width_m / geo.thickness_m
    tau_f = params.rho_f_ohm_m(v) * params.eps_f_f_per_m(v)
    tau_s = params.rho_s_ohm_m(v) * params.eps_s_f_per_m(v)
    np.testing.assert_allclose(r.states[0], v * (1 - np.exp(-t / tau_f)), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(r.states[1], v * (1 - np.exp(-t / tau_s)), rtol=1e-12, atol=1e-13)
    current = v * (g * sigma_ss[0] + g / params.rho_f_ohm_m(v) * np.exp(-t[:-1] / tau_f)
                   + g / params.rho_s_ohm_m(v) * np.exp(-t[:-1] / tau_s))
    np.testing.assert_allclose(r.current, current, rtol=1e-12)


def _beam_section_rhs(params, geo, v):
    # Node equations written out independently: V_B from Kirchhoff's current law at the polymer.
    g = geo.length_beam_m * geo.width_m / geo.thickness_m
    R_e = params.sheet_resistance_ohm_per_square * geo.length_beam_m / geo.width_m
    G_ss = g * steady_conductivity(params, abs(v))
    R_f, R_s = params.rho_f_ohm_m(abs(v)) / g, params.rho_s_ohm_m(abs(v)) / g
    C_f, C_s = params.eps_f_f_per_m(abs(v)) * g, params.eps_s_f_per_m(abs(v)) * g

    def node_voltage(x):
        return (v / R_e + x[0] / R_f + x[1] / R_s) / (1 / R_e + G_ss + 1 / R_f + 1 / R_s)

    def rhs(_, x):
        vb = node_voltage(x)
        return [(vb - x[0]) / (R_f * C_f), (vb - x[1]) / (R_s * C_s)]

    def current(x):
        return (v - node_voltage(x)) / R_e
    return rhs, current


def test_beam_section_matches_independent_ode_solution(params):
    geo = params.identification_geometry
    circuit = Circuit(geo, params)
    v, h, n = -2.5, 0.05, 600
    r = circuit.respond(Runs.of(np.full(n, v), h), np.zeros(2), np.zeros(2))
    rhs, current = _beam_section_rhs(params, geo, v)
    t = np.arange(n) * h
    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, method='Radau', rtol=1e-11,
                    atol=1e-13)
    expected = np.array([current(x) for x in sol.y.T])
    # Radau at rtol 1e-11 is the reference; 1e-8 relative leaves room for its error only.
    np.testing.assert_allclose(r.beam.current, expected, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize('voltage', [1.0, 2.0, 3.0, -3.0])
def test_steady_current_is_a_v_cubed_on_identification_sample(params, plant, voltage):
    # The exact held-input discretisation lets one 2 h sample reach steady state.
    r = plant.simulate(np.array([voltage, voltage]), 7200.0)
    expected = params.steady_current_coefficient_a_per_v3 * voltage ** 3
    assert r.current_a[-1] == pytest.approx(expected, rel=1e-9)


def test_steady_current_scales_as_cube(plant):
    steady = [plant.simulate(np.array([v, v]), 7200.0).current_a[-1] for v in (1.0, 2.0, 3.0)]
    assert steady[1] / steady[0] == pytest.approx(8.0, rel=1e-9)
    assert steady[2] / steady[0] == pytest.approx(27.0, rel=1e-9)


def test_current_peaks_at_step_then_decays(plant):
    r = plant.simulate(np.full(600, 3.0), 0.1)
    assert np.argmax(r.current_a) == 0
    assert np.all(np.diff(r.current_a) < 0)
    # Total current is the sum of the two sections, and power is V I.
    np.testing.assert_allclose(r.current_a, r.current_clamped_a + r.current_beam_a)
    np.testing.assert_allclose(r.power_w, 3.0 * r.current_a)


def test_electrode_resistance_drops_beam_voltage(params, plant):
    r = plant.simulate(np.full(10, 3.0), 0.1)
    R_e = params.sheet_resistance_ohm_per_square * 0.019 / 0.010
    np.testing.assert_allclose(r.beam_voltage_v, 3.0 - R_e * r.current_beam_a, rtol=1e-12)
