"""The compiled blocks (kernels.py) against quadrature, scipy's matrix exponential and the
node equations written out here; the runs of a held series."""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import expm
from scipy.special import exprel as scipy_exprel

from ipmc_sim.model import kernels
from ipmc_sim.model.circuit import node_equation
from ipmc_sim.model.runs import Runs
from ipmc_sim.model.segments import exprel


def test_exprel_matches_scipy_including_zero_and_tiny_arguments():
    x = np.array([-800.0, -30.0, -1.0, -1e-9, -1e-300, 0.0, 1e-12, 0.5, 20.0])
    np.testing.assert_allclose(exprel(x), scipy_exprel(x), rtol=1e-14)


@pytest.mark.parametrize('a, b, h', [(-3.0, -0.2, 0.7), (-0.2, -3.0, 0.7), (-1.5, -1.5, 2.0),
                                     (-16.0, 0.0, 0.05), (-0.04, -0.0400001, 60.0)])
def test_exp_convolution_matches_quadrature(a, b, h):
    expected, _ = quad(lambda s: np.exp(a * (h - s)) * np.exp(b * s), 0.0, h,
                       epsabs=0.0, epsrel=1e-13)
    assert kernels._exp_convolution(a, b, h) == pytest.approx(expected, rel=1e-11)


def test_exp_convolution_does_not_overflow_on_long_intervals():
    # exp(+|a - b| h) would overflow here; the stable form returns ~ 1 / |a|.
    assert kernels._exp_convolution(-2000.0, 0.0, 3600.0) == pytest.approx(1 / 2000.0,
                                                                           rel=1e-12)


def test_an_electrode_section_steps_every_run_with_its_own_matrix():
    # Runs of 1, 3 and 7 samples at two |V| levels, elements of very different size. The
    # node equation at the polymer written out here, V_sec = (V / R + G_f v_f + G_s v_s) /
    # (1 / R + G_ss + G_f + G_s), the branches C_k dv_k/dt = G_k (V_sec - v_k) and
    # I = (V - V_sec) / R: stepped sample by sample with scipy's expm(A h) toward the
    # steady state, they must give the kernel's states, current and polymer voltage (the
    # kernel fed circuit.node_equation's gains, which this checks too); and
    # each run's exponential sum must give the current at the run's samples.
    G_ss, G_f, G_s = np.array([0.0, 2e-3]), np.array([0.05, 0.08]), np.array([4e-3, 9e-3])
    C_f, C_s = np.array([2e-3, 3e-3]), np.array([0.05, 0.04])
    R, h = 12.0, 0.2
    length, level = np.array([1, 3, 7]), np.array([1, 0, 1])
    voltage = np.array([-2.0, 1.0, 2.0])
    x0 = np.array([0.4, -0.1])
    gains = np.stack([*node_equation(G_ss, G_f, G_s, R), 1.0 / (1.0 + R * G_ss)])
    bad, states, current, polymer, constant, amplitude, rate = kernels.electrode_section(
        gains, np.stack([G_f / C_f, G_s / C_s]), voltage, length, level, h, x0)
    assert bad == -1
    x, k = x0.copy(), 0
    for r in range(3):
        lv, v = level[r], voltage[r]
        total = 1 / R + G_ss[lv] + G_f[lv] + G_s[lv]
        # V_sec = (v / R + G . x) / total; dx_k/dt = G_k / C_k (V_sec - x_k) = A x + b v
        G, C = np.array([G_f[lv], G_s[lv]]), np.array([C_f[lv], C_s[lv]])
        A = (G / C)[:, None] * (G[None, :] / total - np.eye(2))
        b = (G / C) / (R * total)
        steady = np.linalg.solve(A, -b * v)
        for j in range(length[r]):
            sec = (v / R + G @ x) / total
            np.testing.assert_allclose(states[:, k], x, rtol=1e-12, atol=1e-15)
            assert current[k] == pytest.approx((v - sec) / R, rel=1e-11)
            assert polymer[k] == pytest.approx(sec, rel=1e-11)
            assert constant[r] + amplitude[:, r] @ np.exp(rate[:, r] * j * h) == \
                pytest.approx(current[k], rel=1e-11)
            x = steady + expm(A * h) @ (x - steady)
            k += 1
    np.testing.assert_allclose(states[:, -1], x, rtol=1e-12, atol=1e-15)


def test_runs_of_a_held_series():
    v = np.array([1.0, 1.0, -1.0, -1.0, -1.0, 2.0, 1.0])
    runs = Runs.of(v, 0.5)
    np.testing.assert_array_equal(runs.voltage, [1.0, -1.0, 2.0, 1.0])
    np.testing.assert_array_equal(runs.duration_s, [1.0, 1.5, 0.5, 0.5])
    np.testing.assert_array_equal(runs.length, [2, 3, 1, 1])
    # |V| levels: +1 and -1 share their coefficients.
    np.testing.assert_array_equal(runs.levels_v[runs.level_of_run], np.abs(runs.voltage))
    assert runs.levels_v.size == 2
    np.testing.assert_array_equal(np.repeat(runs.voltage, runs.length), v)


def test_the_second_order_filter_is_scipys_lfilter():
    from scipy.signal import lfilter
    x = np.random.default_rng(4).normal(size=500).cumsum()
    b, a = np.array([0.02, 0.05, 0.01]), np.array([1.0, -1.6, 0.68])
    np.testing.assert_allclose(kernels.second_order_filter(b, a, x), lfilter(b, a, x),
                               rtol=1e-13, atol=1e-13)


def test_a_section_at_one_voltage_has_the_circuits_element_values(params):
    # The compiled element values (what a run's levels and driver_run's solved
    # voltages use) are the same numbers as the circuit's elements, steady conductivity
    # and node equation written as array operations (what the rig's switch current uses),
    # to the last bit.
    from ipmc_common.geometry import Geometry
    from ipmc_sim.model.circuit import Circuit, steady_conductivity, steady_conductivity_constants
    circuit = Circuit(Geometry(0.024, 0.005, 0.010, 0.0007), params)
    steady = steady_conductivity_constants(params)
    levels = np.array([0.0, 1e-3, 0.7, 1.5, 2.999])
    for section in (circuit.clamped, circuit.beam):
        G_ss, G_f, G_s, C_f, C_s = section.elements(levels, steady_conductivity(params, levels))
        R = section.series_resistance_ohm
        expected = np.stack([*node_equation(G_ss, G_f, G_s, R), 1.0 / (1.0 + R * G_ss),
                             G_f / C_f, G_s / C_s])
        got = np.array([kernels._section_at(section.coefficients(), steady, v)
                        for v in levels]).T
        np.testing.assert_array_equal(got, expected)
        # ...and at every level of a run at once, as ElectrodeSection.respond takes them.
        gains, rates = kernels.section_gains(section.coefficients(), steady, levels)
        np.testing.assert_array_equal(np.vstack([gains, rates]), expected)


@pytest.mark.parametrize('moment, target_m, laser_m', [
    (0.0, 1e-3, 0.028), (2e-6, 0.0, 0.028), (6e-6, 4e-3, 0.028), (-6e-6, -1e-4, 0.028),
    (1.2e-5, 1e-2, 0.012)])
def test_one_sample_under_a_tip_force_is_the_array_paths(moment, target_m, laser_m):
    # The compiled single-sample forms (Beam.tip_force_at, Beam.tip_loaded) take the same
    # fixed point and secant as force_at_displacement and shape: the same numbers but for
    # the last bits of the sines and cosines (numpy's and libm's; measured: at most 7e-16
    # relative). Moments from straight to curled (1.2e-5 N m turns this strip's free tip by
    # about 2 rad).
    from ipmc_common.geometry import Geometry
    from ipmc_sim.model.beam import Beam, PointForce
    beam = Beam(Geometry(0.035, 0.005, 0.010, 0.0002), 1.757e8)
    force = beam.tip_force_at(moment, target_m)
    want = float(beam.force_at_displacement(moment, target_m)[0])
    assert force == pytest.approx(want, rel=1e-12, abs=1e-18)
    y, angle = beam.tip_loaded(moment, -force, laser_m)
    curve = beam.shape(np.array([moment]), [PointForce(beam.length_m, -want)])
    expected = float(curve.displacement_at_x(laser_m)[0])
    assert np.isfinite(expected) and y == pytest.approx(expected, rel=1e-12, abs=1e-18)
    assert angle == pytest.approx(float(curve.tip_angle[0]), rel=1e-12, abs=1e-18)
    # And the tip is where it was asked to be.
    assert float(curve.tip_displacement[0]) == pytest.approx(target_m, abs=1e-11)
