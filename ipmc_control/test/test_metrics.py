"""Overshoot and settling time against responses whose figures are known in closed form."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ipmc_control.metrics import step_figures


def test_second_order_step_overshoot_and_settling():
    # Underdamped unit step y = 1 - exp(-z w t) (cos(wd t) + z/sqrt(1-z^2) sin(wd t)):
    # overshoot exp(-pi z / sqrt(1 - z^2)). Its extrema sit at t_n = n pi / wd with
    # |y - 1| = exp(-z w t_n), so the response last leaves the +-5% band on the way from
    # the last extremum beyond it, t_n*, to the zero of y - 1 after it; the settling time is
    # that crossing (solved on the continuous y), to the 1 ms sample grid.
    z, w = 0.3, 2.0
    wd = w * math.sqrt(1 - z * z)
    dt = 0.001

    def y_of(t):
        return 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z)
                                          * np.sin(wd * t))
    t = np.arange(0, 30, dt)
    y = y_of(t)
    (fig,) = step_figures(t, 1e-3 * np.ones_like(t), 1e-3 * y, band_min_m=0.0)
    overshoot = 100 * math.exp(-math.pi * z / math.sqrt(1 - z * z))
    assert fig.overshoot_percent == pytest.approx(overshoot, rel=1e-4)
    n_last = max(n for n in range(1, 50) if math.exp(-z * w * n * math.pi / wd) > 0.05)
    t_peak = n_last * math.pi / wd
    t_zero = brentq(lambda s: y_of(s) - 1, t_peak + 1e-9, t_peak + math.pi / wd - 1e-9)
    t_cross = brentq(lambda s: abs(y_of(s) - 1) - 0.05, t_peak, t_zero)
    assert fig.settling_s == pytest.approx(t_cross, abs=dt)
    assert fig.from_m == 0.0 and fig.to_m == 1e-3


def test_steps_down_and_a_response_that_never_settles():
    t = np.arange(0, 20, 0.1)
    r = np.where(t < 10, 1e-3, -1e-3)
    y = np.where(t < 10, 1e-3, -1.2e-3)          # 20% beyond the -1 mm level: 2 mm step
    first, second = step_figures(t, r, y)
    assert first.overshoot_percent == 0.0 and first.settling_s == 0.0
    assert second.time_s == pytest.approx(10.0) and second.overshoot_percent == pytest.approx(10.0)
    assert math.isnan(second.settling_s)          # 0.2 mm off, band 0.1 mm, to the end
