"""The discretisation helpers against quadrature, scipy and a plain loop."""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import expm
from scipy.special import exprel as scipy_exprel

from ipmc_sim.model import lti
from ipmc_sim.model.runs import Runs


def test_exprel_matches_scipy_including_zero_and_tiny_arguments():
    x = np.array([-800.0, -30.0, -1.0, -1e-9, -1e-300, 0.0, 1e-12, 0.5, 20.0])
    np.testing.assert_allclose(lti.exprel(x), scipy_exprel(x), rtol=1e-14)


@pytest.mark.parametrize('a, b, h', [(-3.0, -0.2, 0.7), (-0.2, -3.0, 0.7), (-1.5, -1.5, 2.0),
                                     (-16.0, 0.0, 0.05), (-0.04, -0.0400001, 60.0)])
def test_exp_convolution_matches_quadrature(a, b, h):
    expected, _ = quad(lambda s: np.exp(a * (h - s)) * np.exp(b * s), 0.0, h,
                       epsabs=0.0, epsrel=1e-13)
    assert lti.exp_convolution(np.array([a]), np.array([b]), h)[0] == pytest.approx(
        expected, rel=1e-11)


def test_exp_convolution_does_not_overflow_on_long_intervals():
    # exp(+|a - b| h) would overflow here; the stable form returns ~ 1 / |a|.
    value = lti.exp_convolution(np.array([-2000.0]), np.array([0.0]), np.array([3600.0]))
    assert value[0] == pytest.approx(1 / 2000.0, rel=1e-12)


def test_transition_equals_matrix_exponential():
    A = np.array([[-2.0, 0.5], [0.3, -0.4]])
    lam = lti.eigenvalues_2x2(A[:, :, None], 'test')
    P = lti.spectral_projectors(A[:, :, None], lam)
    for h in (1e-3, 0.8, 25.0):
        np.testing.assert_allclose(lti.transition(P, lam, h)[:, :, 0], expm(A * h),
                                   rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize('n', [1, 31, 32, 33, 100, 1001])
def test_affine_scan_equals_a_loop(n):
    rng = np.random.default_rng(n)
    Phi = rng.uniform(-0.9, 0.9, (2, 2, n)) / 1.5
    g = rng.normal(size=(2, n))
    x = np.empty((2, n + 1))
    x[:, 0] = [0.3, -1.2]
    for k in range(n):
        x[:, k + 1] = Phi[:, :, k] @ x[:, k] + g[:, k]
    np.testing.assert_allclose(lti.affine_scan(Phi, g, x[:, 0]), x, rtol=1e-12, atol=1e-12)


def test_runs_of_a_held_series():
    v = np.array([1.0, 1.0, -1.0, -1.0, -1.0, 2.0, 1.0])
    runs = Runs.of(v, 0.5)
    np.testing.assert_array_equal(runs.voltage, [1.0, -1.0, 2.0, 1.0])
    np.testing.assert_array_equal(runs.duration_s, [1.0, 1.5, 0.5, 0.5])
    np.testing.assert_array_equal(runs.offset_s, [0.0, 0.5, 0.0, 0.5, 1.0, 0.0, 0.0])
    # |V| levels: +1 and -1 share their coefficients.
    np.testing.assert_array_equal(runs.levels_v[runs.level_of_run], np.abs(runs.voltage))
    assert runs.levels_v.size == 2
    np.testing.assert_array_equal(runs.per_sample(runs.voltage), v)
