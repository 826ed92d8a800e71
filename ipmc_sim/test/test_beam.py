"""Segmented beam against small-deflection formulas and the exact circular arc."""
import numpy as np
import pytest

from ipmc_sim.model.beam import Beam, PointForce


@pytest.fixture
def beam(params):
    return Beam(params.identification_geometry, params.youngs_modulus_pa, 1e-3)


def test_small_moment_gives_m_l2_over_2ei(beam):
    M = 1e-7   # tip angle ~ 1e-4 rad: geometric nonlinearity ~ 1e-8 relative
    curve = beam.shape(M)
    expected = M * beam.length_m ** 2 / (2 * beam.flexural_rigidity)
    assert curve.tip_displacement[0] == pytest.approx(expected, rel=1e-6)


def test_small_tip_force_gives_f_l3_over_3ei(beam):
    F = 1e-6
    curve = beam.shape(0.0, [PointForce(beam.length_m, F)])
    expected = F * beam.length_m ** 3 / (3 * beam.flexural_rigidity)
    assert curve.tip_displacement[0] == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize('tip_angle', [0.5, 1.5])
def test_uniform_moment_gives_circular_arc(beam, tip_angle):
    L = beam.length_m
    kappa = tip_angle / L
    curve = beam.shape(kappa * beam.flexural_rigidity)
    x_exact, y_exact = np.sin(kappa * L) / kappa, (1 - np.cos(kappa * L)) / kappa
    # Each 1 mm chord misses its arc by about kappa^2 ds^3 / 6: over L that bounds the error.
    ds = 1e-3
    bound = L * kappa ** 2 * ds ** 2 / 6
    assert curve.tip_angle[0] == pytest.approx(tip_angle, rel=1e-12)
    assert abs(curve.tip_displacement[0] - y_exact) < bound
    assert abs(curve.x[0, -1] - x_exact) < bound
    # ...and the linear formula is far off at this deflection: the test can tell them apart.
    assert abs(kappa * L ** 2 / 2 - y_exact) > 20 * bound


def test_arc_error_falls_with_segment_length_squared(params):
    geo = params.identification_geometry
    errors = []
    for ds in (2e-3, 1e-3, 0.5e-3):
        b = Beam(geo, params.youngs_modulus_pa, ds)
        kappa = 1.0 / b.length_m
        y = b.shape(kappa * b.flexural_rigidity).tip_displacement[0]
        errors.append(abs(y - (1 - np.cos(1.0)) / kappa))
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.15)
    assert errors[1] / errors[2] == pytest.approx(4.0, rel=0.15)


def test_blocked_force_returns_free_tip_to_zero(beam):
    M = np.array([1e-6, 2e-4, 1e-3])
    blocked = beam.blocked_force(M)
    # A stop pushing back with the blocked force holds the tip at zero.
    curve = beam.shape(M, [PointForce(beam.length_m, -blocked)])
    np.testing.assert_allclose(curve.tip_displacement, 0.0, atol=1e-11)
    # Small deflection: M L^2 / (2EI) = F L^3 / (3EI), so F = 3 M / (2 L).
    assert blocked[0] == pytest.approx(3 * M[0] / (2 * beam.length_m), rel=1e-6)


def test_force_displacement_relation(beam):
    d = np.array([-2e-3, -1e-3, 0.0, 1e-3, 2e-3])
    passive = np.array([beam.force_at_displacement(0.0, x)[0] for x in d])
    stiffness = 3 * beam.flexural_rigidity / beam.length_m ** 3
    # Passive: the beam pushes back with about -3 E I d / L^3 (large-deflection terms ~ (d/L)^2).
    np.testing.assert_allclose(passive, -stiffness * d, rtol=0.02, atol=1e-12)
    # With a moment, the force vanishes where the free tip would be.
    M = 5e-4
    free_tip = beam.shape(M).tip_displacement[0]
    assert abs(beam.force_at_displacement(M, free_tip)[0]) < 1e-9 * stiffness * free_tip
    # Mirror symmetry: reversing moment and displacement reverses the force.
    assert beam.force_at_displacement(-M, -1e-3)[0] == pytest.approx(
        -beam.force_at_displacement(M, 1e-3)[0], rel=1e-9)


def test_laser_spot_reads_the_arc(beam):
    kappa = 0.8 / beam.length_m
    curve = beam.shape(kappa * beam.flexural_rigidity)
    x_laser = 0.012
    # On a circle through the origin tangent to x: y = (1 - cos(asin(kappa x))) / kappa.
    expected = (1 - np.cos(np.arcsin(kappa * x_laser))) / kappa
    # Chord interpolation between 1 mm nodes adds at most kappa ds^2 / 8.
    assert abs(curve.displacement_at_x(x_laser)[0] - expected) < kappa * 1e-6 / 8 + \
        beam.length_m * kappa ** 2 * 1e-6 / 6
    # A spot beyond the curled tip gets no reading.
    assert np.isnan(beam.shape(3.0 / beam.length_m * beam.flexural_rigidity)
                    .displacement_at_x(beam.length_m * 0.9)[0])


def test_closed_form_tip_equals_chained_segments(beam):
    M = np.array([0.0, 1e-7, -3e-4, 2e-3, 8e-3])   # up to a curled, > 180 degree beam
    x, y, theta = beam.free_tip(M)
    curve = beam.shape(M, [PointForce(beam.length_m, 0.0)])   # the general chaining path
    np.testing.assert_allclose(y, curve.tip_displacement, rtol=1e-10, atol=1e-16)
    np.testing.assert_allclose(x, curve.x[:, -1], rtol=1e-10, atol=1e-16)
    np.testing.assert_allclose(theta, curve.tip_angle, rtol=1e-12, atol=1e-16)


def test_displacement_at_arc_length(beam):
    curve = beam.shape(np.array([1e-4, 2e-3]))
    np.testing.assert_allclose(curve.displacement_at_arc_length(beam.length_m),
                               curve.tip_displacement, rtol=1e-12)
    np.testing.assert_allclose(curve.displacement_at_arc_length(0.0105),
                               0.5 * (curve.y[:, 10] + curve.y[:, 11]), rtol=1e-12)


def test_the_laser_crossing_is_the_curve_s_without_building_it(beam):
    # Beam.displacement_at_x (compiled, walking only to the laser while the beam turns by
    # less than pi / 2) against the whole curve's crossing: moments from straight to a
    # beam curled past a half turn, spots before the tip, at it, and out of reach.
    EI, L = beam.flexural_rigidity, beam.length_m
    moments = np.linspace(-4.0, 4.0, 81) * EI / L          # tip turned by up to 4 rad
    curve = beam.shape(moments)
    for x_m in (0.3 * L, 0.7 * L, 0.999 * L, 1.5 * L):
        np.testing.assert_allclose(beam.displacement_at_x(moments, x_m),
                                   curve.displacement_at_x(x_m), rtol=1e-12, atol=1e-18)
    assert np.isnan(beam.displacement_at_x(moments, 1.5 * L)).all()
    # Curled far enough, the beam comes back short of a spot near its tip: NaN both ways.
    assert np.isnan(curve.displacement_at_x(0.999 * L)).any()
