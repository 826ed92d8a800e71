"""The Faradaic branch (model/electrolysis.py) against independent solutions of its equation,
eta = I / G + b ln(1 + I / i0), and its two limits."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ipmc_sim.model.electrolysis import faradaic_current

VOLTAGES = np.linspace(-3.0, 3.0, 121)
# (G_F [S], V_d [V], b [V], i0 [A]): a branch the resistance limits, one the kinetics do
# over the whole 3 V, a sharp onset (b 1 mV) and a wide one (b 1 V).
BRANCHES = [(5e-3, 1.23, 0.05, 1e-6), (10.0, 1.23, 0.25, 2e-5), (1e-2, 1.5, 1e-3, 1e-9),
            (1e-4, 1.0, 1.0, 1e-3)]


@pytest.mark.parametrize('branch', BRANCHES)
def test_the_current_solves_its_equation(branch):
    g, onset, slope, exchange = branch
    got = faradaic_current(VOLTAGES, g, onset, slope, exchange)
    for v, current in zip(VOLTAGES, got):
        over = abs(v) - onset
        if over <= 0.0:
            assert current == 0.0
            continue
        # Bisection-bracketed root: 0 < I < G eta (the kinetics only take voltage away).
        expected = brentq(lambda i, eta=over: i / g + slope * math.log1p(i / exchange) - eta,
                          0.0, g * over, xtol=1e-300, rtol=1e-13)
        assert math.copysign(1.0, current) == math.copysign(1.0, v)
        # 1e-6: the closed form subtracts i0 from G b W, which costs digits where I << i0.
        assert abs(current) == pytest.approx(expected, rel=1e-6)


def test_no_tafel_slope_is_the_linear_branch():
    got = faradaic_current(VOLTAGES, 5e-3, 1.23)
    np.testing.assert_array_equal(
        got, 5e-3 * np.sign(VOLTAGES) * np.clip(np.abs(VOLTAGES) - 1.23, 0.0, None))


def test_a_small_resistance_leaves_tafel_kinetics_and_a_large_one_ohms_law():
    over = np.abs(VOLTAGES) - 1.23
    tafel = 2e-5 * np.expm1(np.clip(over, 0.0, None) / 0.25)
    # Through 1 mOhm the largest current (24 mA) loses 24 uV of its 1.77 V: 1e-4 of b.
    np.testing.assert_allclose(np.abs(faradaic_current(VOLTAGES, 1e3, 1.23, 0.25, 2e-5)),
                               tafel, rtol=2e-4)
    # Behind 1 kOhm, kinetics with 1 A exchange current take at most b I / i0 = 1e-4 of it.
    ohmic = 1e-3 * np.clip(over, 0.0, None)
    np.testing.assert_allclose(np.abs(faradaic_current(VOLTAGES, 1e-3, 1.23, 0.1, 1.0)),
                               ohmic, rtol=2e-4)

