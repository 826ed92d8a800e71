"""Overshoot and settling time against responses whose figures are known in closed form."""
import math

import numpy as np
import pytest

from ipmc_control.metrics import step_figures


def test_second_order_step_overshoot_and_settling():
    # Underdamped y = 1 - exp(-z w t) (cos(wd t) + z/sqrt(1-z^2) sin(wd t)) for a unit step:
    # overshoot exp(-pi z / sqrt(1 - z^2)); settling into +-5% found by brute force below.
    z, w = 0.3, 2.0
    wd = w * math.sqrt(1 - z * z)
    t = np.arange(0, 30, 0.001)
    y = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    r = np.ones_like(t)
    (fig,) = step_figures(t, 1e-3 * r, 1e-3 * y, band_min_m=0.0)
    overshoot = 100 * math.exp(-math.pi * z / math.sqrt(1 - z * z))
    assert fig.overshoot_percent == pytest.approx(overshoot, rel=1e-4)
    last_out = t[np.flatnonzero(np.abs(y - 1) > 0.05)[-1] + 1]
    assert fig.settling_s == pytest.approx(last_out, abs=1e-9)
    assert fig.from_m == 0.0 and fig.to_m == 1e-3


def test_steps_down_and_a_response_that_never_settles():
    t = np.arange(0, 20, 0.1)
    r = np.where(t < 10, 1e-3, -1e-3)
    y = np.where(t < 10, 1e-3, -1.2e-3)          # 20% beyond the -1 mm level: 2 mm step
    first, second = step_figures(t, r, y)
    assert first.overshoot_percent == 0.0 and first.settling_s == 0.0
    assert second.time_s == pytest.approx(10.0) and second.overshoot_percent == pytest.approx(10.0)
    assert math.isnan(second.settling_s)          # 0.2 mm off, band 0.1 mm, to the end
