"""The discretisation helpers and the compiled loops against quadrature and scipy."""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import expm
from scipy.special import exprel as scipy_exprel

from ipmc_sim.model import kernels, lti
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


def test_section_kernel_steps_every_run_with_its_own_matrix():
    # Runs of 1, 3 and 7 samples, each with its own A: stepping sample by sample with
    # scipy's expm(A h) (x - x_ss) + x_ss must give the kernel's states, current d V + e . x
    # and polymer voltage v V + w . x.
    rng = np.random.default_rng(3)
    length = np.array([1, 3, 7])
    h = 0.2
    A = [np.array([[-2.0, 0.5], [0.3, -0.4]]) * f for f in (1.0, 0.3, 2.5)]
    lam = np.stack([lti.eigenvalues_2x2(a[:, :, None], 'test')[:, 0] for a in A], axis=-1)
    P = np.stack([lti.spectral_projectors(a[:, :, None], lam[:, [r]])[..., 0]
                  for r, a in enumerate(A)], axis=-1)
    x_ss, voltage = rng.normal(size=3), rng.normal(size=3)
    d, v = rng.normal(size=3), rng.normal(size=3)
    e, w = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
    states, current, polymer = kernels.section_response(
        lti.transition(P, lam, h), x_ss, length, np.array([0.4, -0.1]), voltage, d, e, v, w)
    x, k = np.array([0.4, -0.1]), 0
    for r in range(3):
        for _ in range(length[r]):
            np.testing.assert_allclose(states[:, k], x, rtol=1e-13, atol=1e-15)
            assert current[k] == pytest.approx(d[r] * voltage[r] + e[:, r] @ x, rel=1e-12)
            assert polymer[k] == pytest.approx(v[r] * voltage[r] + w[:, r] @ x, rel=1e-12)
            x = x_ss[r] + expm(A[r] * h) @ (x - x_ss[r])
            k += 1
    np.testing.assert_allclose(states[:, -1], x, rtol=1e-13, atol=1e-15)


def test_runs_of_a_held_series():
    v = np.array([1.0, 1.0, -1.0, -1.0, -1.0, 2.0, 1.0])
    runs = Runs.of(v, 0.5)
    np.testing.assert_array_equal(runs.voltage, [1.0, -1.0, 2.0, 1.0])
    np.testing.assert_array_equal(runs.duration_s, [1.0, 1.5, 0.5, 0.5])
    np.testing.assert_array_equal(runs.start, [0, 2, 5, 6])
    # |V| levels: +1 and -1 share their coefficients.
    np.testing.assert_array_equal(runs.levels_v[runs.level_of_run], np.abs(runs.voltage))
    assert runs.levels_v.size == 2
    np.testing.assert_array_equal(runs.per_sample(runs.voltage), v)
