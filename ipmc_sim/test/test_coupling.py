"""C_EM against its closed-form step response and an independent ODE solve."""
import numpy as np
from scipy.integrate import solve_ivp

from ipmc_sim.model.coupling import Coupling
from ipmc_sim.model.runs import Runs
from ipmc_sim.model.segments import ExponentialSegments


def _coefficients(params, v):
    return (params.coupling_gain_k(v), params.coupling_zero_z_per_s(v),
            params.coupling_p1_per_s(v), params.coupling_p2_per_s2(v))


def test_step_response_matches_partial_fractions(params):
    v, u0, h, n = 2.0, 3.7, 0.05, 2000
    K, Z, P1, P2 = _coefficients(params, v)
    # sigma(t) for u = u0 step: K u0 [Z/(m1 m2) + sum_i (m_i + Z)/(m_i (m_i - m_j)) e^{m_i t}],
    # m_1,2 the roots of s^2 + P1 s + P2.
    m1, m2 = np.roots([1.0, P1, P2])
    t = np.arange(n) * h
    expected = K * u0 * (Z / (m1 * m2) + (m1 + Z) / (m1 * (m1 - m2)) * np.exp(m1 * t)
                         + (m2 + Z) / (m2 * (m2 - m1)) * np.exp(m2 * t))
    # One run of held voltage: u is one constant segment over the whole series.
    u = ExponentialSegments(np.array([u0]), np.zeros((0, 1)), np.zeros((0, 1)))
    _, stress = Coupling(params).respond(Runs.of(np.full(n, v), h), u, np.zeros(2))
    np.testing.assert_allclose(stress, expected, rtol=1e-10, atol=1e-9 * abs(expected).max())


def test_exponential_input_matches_ode(params):
    # u(t) = 2 + 5 exp(-0.3 t) - 1 exp(-4 t), held coefficients at 1 V.
    v, h, n = 1.0, 0.1, 300
    K, Z, P1, P2 = _coefficients(params, v)
    t = np.arange(n) * h
    u = ExponentialSegments(np.array([2.0]), np.array([[5.0], [-1.0]]), np.array([[-0.3], [-4.0]]))
    _, stress = Coupling(params).respond(Runs.of(np.full(n, v), h), u, np.zeros(2))

    def rhs(s, q):
        uu = 2 + 5 * np.exp(-0.3 * s) - np.exp(-4 * s)
        return [q[1], -P2 * q[0] - P1 * q[1] + uu]
    sol = solve_ivp(rhs, (0, t[-1]), [0, 0], t_eval=t, method='Radau', rtol=1e-11, atol=1e-14)
    expected = K * (Z * sol.y[0] + sol.y[1])
    np.testing.assert_allclose(stress, expected, rtol=1e-7, atol=1e-9 * abs(expected).max())


def test_time_scale_runs_the_step_response_faster_at_the_same_static_gain(params):
    # C_EM(s / a): its step response at t is C_EM's at a t (the time-scaling theorem).
    v, u0, h, n, a = 2.0, 3.7, 0.05, 800, 2.9
    u = ExponentialSegments(np.array([u0]), np.zeros((0, 1)), np.zeros((0, 1)))
    _, fast = Coupling(params, a).respond(Runs.of(np.full(n, v), h), u, np.zeros(2))
    _, slow = Coupling(params).respond(Runs.of(np.full(n, v), a * h), u, np.zeros(2))
    np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-9 * abs(slow).max())
