"""Scalability (Fig. 2.12): every element follows from geometry; the predicted ratios."""
import numpy as np
import pytest

from ipmc_sim import studies
from ipmc_sim.model.circuit import Circuit


@pytest.mark.parametrize('length', [0.030, 0.035])
def test_elements_scale_with_geometry(params, length):
    plant = studies.scaled_plant(params, length)
    base = Circuit(params.identification_geometry, params)
    circuit = plant.circuit
    L_B, L_B0 = length - 0.005, 0.019
    # eq. 2.1: R_e = R_S L_B / w; eqs. 2.5-2.12: R ~ 1 / L, C ~ L for the same w and t.
    assert circuit.electrode_resistance_ohm == pytest.approx(21.12 * L_B / 0.010, rel=1e-12)
    v = np.array([2.0])
    sigma = circuit.steady_conductivity(v)
    G_ss, G_f, G_s, C_f, C_s = circuit.beam.elements(v, sigma)
    G_ss0, G_f0, G_s0, C_f0, C_s0 = base.beam.elements(v, sigma)
    for new, old in ((G_ss, G_ss0), (G_f, G_f0), (G_s, G_s0), (C_f, C_f0), (C_s, C_s0)):
        assert new[0] / old[0] == pytest.approx(L_B / L_B0, rel=1e-12)
    # The clamped section is the same 5 mm in every sample.
    assert circuit.clamped.elements(v, sigma)[1][0] == pytest.approx(
        base.clamped.elements(v, sigma)[1][0], rel=1e-12)
    # E I is the same cross-section: w t^3 / 12.
    assert plant.beam.flexural_rigidity == pytest.approx(0.1757e9 * 0.01 * 7e-4 ** 3 / 12)


def test_predicted_ratios_between_lengths(params):
    """Longer free length: more displacement, less blocked force, more steady current.

    Independent estimate of the ratios: with R_e in series, the beam current per unit length
    falls with L_B, so stress falls; small-deflection mechanics then scales displacement as
    sigma L_B^2 and blocked force as sigma / L_B. Steady currents follow from the steady
    circuit V/R_ssC + V/(R_ssB + R_e) written out here.
    """
    peaks = {}
    for length in (0.024, 0.030, 0.035):
        plant = studies.scaled_plant(params, length)
        m = studies.step_magnitudes(plant, 3.0)
        stress_peak = np.abs(plant.simulate(np.full(600, 3.0), 0.1).stress_pa).max()
        peaks[length] = (m, stress_peak, plant)
    m24, s24, _ = peaks[0.024]
    for length in (0.030, 0.035):
        m, s, plant = peaks[length]
        L_B = length - 0.005
        ratio = L_B / 0.019
        assert m.peak_blocked_force_n / m24.peak_blocked_force_n == pytest.approx(
            (s / s24) / ratio, rel=0.02)
        assert m.peak_displacement_m / m24.peak_displacement_m == pytest.approx(
            (s / s24) * ratio ** 2, rel=0.05)
        # Steady state, from the circuit alone.
        rho = 1.0 / plant.circuit.steady_conductivity(np.array([3.0]))[0]
        g_C, g_B = 0.005 * 0.01 / 7e-4, L_B * 0.01 / 7e-4
        R_e = 21.12 * L_B / 0.01
        expected = 3.0 / (rho / g_C) + 3.0 / (rho / g_B + R_e)
        assert m.steady_current_a == pytest.approx(expected, rel=1e-9)
    # Directions the chapter's Fig. 2.12 shows: longer moves more and pushes less.
    assert peaks[0.024][0].peak_displacement_m < peaks[0.030][0].peak_displacement_m \
        < peaks[0.035][0].peak_displacement_m
    assert peaks[0.024][0].peak_blocked_force_n > peaks[0.030][0].peak_blocked_force_n \
        > peaks[0.035][0].peak_blocked_force_n


def test_peak_force_at_displacements(plant):
    d = np.array([-2e-3, 0.0, 2e-3])
    passive = studies.peak_force_at_displacements(plant, 0.0, d)
    plus = studies.peak_force_at_displacements(plant, 3.0, d)
    minus = studies.peak_force_at_displacements(plant, -3.0, d)
    blocked = plant.simulate(np.full(600, 3.0), 0.1, blocked_force=True).blocked_force_n.max()
    assert plus[1] == pytest.approx(blocked, rel=1e-9)        # at 0 mm it is the blocked force
    assert passive[1] == 0.0 and passive[0] > 0 > passive[2]  # passive spring pushes back
    np.testing.assert_allclose(minus, -plus[::-1], rtol=1e-9)  # -3 V mirrors +3 V
    # Superposition holds to the beam's geometric nonlinearity (~ (d/L)^2, 1 % here).
    np.testing.assert_allclose(plus - passive, blocked, rtol=0.02)
