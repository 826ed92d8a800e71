"""IFT maths: the two-experiment gradient against finite differences of J, the
Gauss-Newton step and the 100% rule (chapter section 2.4.3.2)."""
from linear_rig import LinearRig
import numpy as np
import pytest

from ipmc_control.closed_loop import run_loop
from ipmc_control.ift import IftError, StepSizes, gauss_newton_step, output_sensitivity
from ipmc_control.pid import Gains, Pid, PidConfig
from ipmc_control.reference import Reference

CONFIG = PidConfig(period_s=0.1, derivative_on='error', derivative_filter_s=0.05,
                   output_min_v=-10.0, output_max_v=10.0)


def experiments(rig, gains, reference):
    rig.reset()
    normal = run_loop(rig, Pid(gains, CONFIG), reference)
    rig.reset()
    gradient = run_loop(rig, Pid(gains, CONFIG), normal.error_m)    # reference e = r - y1
    return normal, gradient


def cost(rig, rho, reference):
    rig.reset()
    # J = 1/(2N) sum (r - y)^2 written out, not through the code under test.
    record = run_loop(rig, Pid(Gains(*rho), CONFIG), reference)
    return 0.5 * np.mean((record.reference_m - record.measurement_m) ** 2)


def finite_difference_gradient(rig, gains, reference, relative=1e-3):
    rho = np.array([gains.kp, gains.ki, gains.kd])
    grad = []
    for i in range(3):
        h = relative * rho[i]
        up, down = rho.copy(), rho.copy()
        up[i] += h
        down[i] -= h
        grad.append((cost(rig, up, reference) - cost(rig, down, reference)) / (2 * h))
    return np.array(grad)


STAIRS = Reference('stairs', 1e-3).sample(600, 0.1)


def test_gradient_is_exact_on_a_linear_loop():
    rig, gains = LinearRig(), Gains(800.0, 400.0, 40.0)
    normal, gradient = experiments(rig, gains, STAIRS)
    step = gauss_newton_step(gains, CONFIG, normal.error_m, gradient.measurement_m)
    fd = finite_difference_gradient(rig, gains, STAIRS)
    # Central differences on a J that is smooth in rho: truncation error ~ h^2, far below 1e-4.
    assert step.gradient == pytest.approx(fd, rel=1e-4)
    assert step.cost_j == pytest.approx(cost(rig, [800.0, 400.0, 40.0], STAIRS), rel=1e-12)


def test_the_effort_weighted_gradient_is_exact_on_a_linear_loop():
    # J = 1/(2N) sum(e^2 + lambda u^2), its derivative by central differences of the
    # criterion written out here; lambda chosen so that both terms weigh alike.
    rig, gains = LinearRig(), Gains(800.0, 400.0, 40.0)
    normal, gradient = experiments(rig, gains, STAIRS)
    lam = float(np.mean(normal.error_m ** 2) / np.mean(normal.output_v ** 2))

    def criterion(rho):
        rig.reset()
        record = run_loop(rig, Pid(Gains(*rho), CONFIG), STAIRS)
        return 0.5 * np.mean((record.reference_m - record.measurement_m) ** 2
                             + lam * record.output_v ** 2)
    rho = np.array([800.0, 400.0, 40.0])
    fd = []
    for i in range(3):
        up, down = rho.copy(), rho.copy()
        up[i] += 1e-3 * rho[i]
        down[i] -= 1e-3 * rho[i]
        fd.append((criterion(up) - criterion(down)) / (2e-3 * rho[i]))
    step = gauss_newton_step(gains, CONFIG, normal.error_m, gradient.measurement_m,
                             effort_weight=lam, u_normal=normal.output_v,
                             u_gradient=gradient.output_v)
    assert step.gradient == pytest.approx(np.array(fd), rel=1e-4)
    assert step.cost_j == pytest.approx(criterion(rho), rel=1e-12)
    plain = gauss_newton_step(gains, CONFIG, normal.error_m, gradient.measurement_m)
    assert not np.allclose(plain.gradient, step.gradient, rtol=1e-2, atol=0.0)
    with pytest.raises(IftError, match='effort_weight'):
        gauss_newton_step(gains, CONFIG, normal.error_m, gradient.measurement_m,
                          effort_weight=lam)


def test_sensitivity_is_the_derivative_of_the_closed_loop_output():
    rig, gains = LinearRig(), Gains(800.0, 400.0, 40.0)
    normal, gradient = experiments(rig, gains, STAIRS)
    dy = output_sensitivity(gains, CONFIG, gradient.measurement_m)
    h = 0.4   # 0.1% of Ki
    rig.reset()
    up = run_loop(rig, Pid(Gains(800.0, 400.0 + h, 40.0), CONFIG), STAIRS).measurement_m
    rig.reset()
    down = run_loop(rig, Pid(Gains(800.0, 400.0 - h, 40.0), CONFIG), STAIRS).measurement_m
    assert dy[1] == pytest.approx((up - down) / (2 * h), rel=1e-4, abs=1e-12)


def test_gauss_newton_step_reduces_j_on_a_known_plant():
    rig, gains = LinearRig(), Gains(1000.0, 500.0, 0.0)     # the chapter's initial gains
    history = [cost(rig, [1000.0, 500.0, 0.0], STAIRS)]
    for _ in range(3):
        normal, gradient = experiments(rig, gains, STAIRS)
        gains = gauss_newton_step(gains, CONFIG, normal.error_m, gradient.measurement_m).gains
        history.append(cost(rig, [gains.kp, gains.ki, gains.kd], STAIRS))
    assert all(b < a for a, b in zip(history, history[1:]))
    assert history[-1] < 0.8 * history[0]


def test_the_100_percent_rule_scales_the_whole_step():
    rig, gains = LinearRig(), Gains(1000.0, 500.0, 0.0)
    normal, gradient = experiments(rig, gains, STAIRS)
    big = gauss_newton_step(gains, CONFIG, normal.error_m, gradient.measurement_m,
                            StepSizes(10.0, 10.0, 10.0))
    assert big.limit_factor < 1.0
    scale = np.array([1000.0, 500.0, 1000.0 * 0.1])   # Kd's scale from 0 is Kp T
    assert np.max(np.abs(big.step) / scale) == pytest.approx(1.0, rel=1e-9)
    assert np.all(np.abs(big.step) <= scale * (1 + 1e-12))
    # Same direction as the unlimited Gauss-Newton step.
    assert big.step == pytest.approx(big.limit_factor * big.proposed, rel=1e-12)
    assert big.gains.kd > 0.0                     # Kd has left zero


def test_a_controller_zero_outside_the_unit_circle_is_refused():
    # Kp small against Ki T: N = Kp - (Kp - Ki T) q^-1 has its zero at 1 - Ki T / Kp = -4.
    with pytest.raises(IftError, match='zero at'):
        output_sensitivity(Gains(10.0, 500.0, 0.0), PidConfig(period_s=0.1,
                           derivative_on='error'), np.zeros(10))
    with pytest.raises(IftError, match='derivative_on'):
        output_sensitivity(Gains(1000.0, 500.0, 0.0), PidConfig(), np.zeros(10))


def test_gradient_on_the_noise_free_ipmc_plant():
    """The chapter's IFT sample, noise-free and below saturation (0.3 mm, max |u| 0.3 V).
    The plant is nonlinear (voltage-dependent parameters), so IFT is not exact here: the
    gradient experiment runs at the small voltages of r - y1, not along the normal run.
    Measured: error 8.5% of the gradient's size with the modal coupling (5.9% with the
    controllable form before: bench/ift_bias.py). Tolerance 10%, with the size taken in
    dJ/dln(rho) = rho dJ/drho so the three units compare; deterministic (no noise). The
    direction must agree in every component that carries more than a tenth of it (dJ/dKi is
    2% of the gradient here, within the bias)."""
    from ipmc_sim.rig import rig_from_settings
    rig = rig_from_settings({'laser_resolution_m': 0.0, 'laser_noise_m': 0.0})
    gains = Gains(1000.0, 500.0, 50.0)
    reference = Reference('stairs', 3e-4).sample(600, 0.1)
    normal, gradient = experiments(rig, gains, reference)
    assert not normal.saturated.any()
    ift = gauss_newton_step(gains, CONFIG, normal.error_m, gradient.measurement_m).gradient
    fd = finite_difference_gradient(rig, gains, reference)
    rho = np.array([1000.0, 500.0, 50.0])
    assert np.linalg.norm(rho * (ift - fd)) < 0.10 * np.linalg.norm(rho * fd)
    large = np.abs(rho * fd) > 0.1 * np.linalg.norm(rho * fd)
    assert large.sum() >= 1 and np.all(np.sign(ift[large]) == np.sign(fd[large]))
