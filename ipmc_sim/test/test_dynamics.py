"""The reading path (beam mode, delay, laser filter) against independent solutions."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ipmc_sim.model.dynamics import BeamMode, ReadingPath
from ipmc_sim.model.errors import ConfigError

T = 0.1


def mode_by_ode(mode, t_samples, u_samples):
    """The mode ODE integrated with the input linear between samples (solve_ivp, tight)."""
    w, z = 2 * math.pi * mode.frequency_hz, mode.damping_ratio

    def rhs(t, x):
        u = np.interp(t, t_samples, u_samples)
        return [x[1], w * w * (u - x[0]) - 2 * z * w * x[1]]
    sol = solve_ivp(rhs, (t_samples[0], t_samples[-1]), [u_samples[0], 0.0], t_eval=t_samples,
                    rtol=1e-11, atol=1e-14, max_step=T / 20)
    return sol.y[0]


def test_mode_matches_the_ode_for_inputs_linear_between_samples():
    mode = BeamMode(2.0, 0.2)                    # 2 Hz, lightly damped: it rings at 10 Hz
    path = ReadingPath(mode, 0.0, 0.0, T)
    t = np.arange(0, 60) * T
    u = np.where(t < 1.0, 0.0, 1e-3) + 2e-4 * np.sin(2 * np.pi * 0.3 * t)
    path.reset(u[0])
    ours = [u[0]] + [path.advance(v) for v in u[1:]]
    np.testing.assert_allclose(ours, mode_by_ode(mode, t, u), rtol=0, atol=1e-10)


def test_mode_gain_and_phase_are_the_second_order_response():
    mode = BeamMode(3.0, 0.3)
    h = 1e-3                                     # fine samples: first-order hold ~ exact
    path = ReadingPath(mode, 0.0, 0.0, h)
    f = 2.5
    t = np.arange(0, 6.0, h)
    u = np.sin(2 * np.pi * f * t)
    path.reset(0.0)
    y = np.array([0.0] + [path.advance(v) for v in u[1:]])
    late = t > 3.0                               # transient gone (z w = 5.7 1/s)
    r = f / mode.frequency_hz
    gain = 1 / math.sqrt((1 - r * r) ** 2 + (2 * 0.3 * r) ** 2)
    assert np.max(np.abs(y[late])) == pytest.approx(gain, rel=2e-3)
    assert path.advance(0.0) != 0.0              # state carried on


def test_delay_and_filter():
    path = ReadingPath(BeamMode(), 0.3, 0.0, T)  # 3 samples
    path.reset(0.0)
    out = [path.advance(v) for v in (1.0, 2.0, 3.0, 4.0, 5.0)]
    assert out == [0.0, 0.0, 0.0, 1.0, 2.0]
    tau = 0.25
    path = ReadingPath(BeamMode(), 0.0, tau, T)
    path.reset(0.0)
    out = np.array([path.advance(1.0) for _ in range(10)])
    np.testing.assert_allclose(out, 1 - np.exp(-T * np.arange(1, 11) / tau), rtol=1e-12)
    assert ReadingPath(BeamMode(), 0.0, 0.0, T).advance(0.123) == 0.123   # all off


def test_no_reading_passes_as_nan_and_the_mode_holds():
    path = ReadingPath(BeamMode(2.0, 0.5), 0.0, 0.0, T)
    path.reset(1e-3)
    assert math.isnan(path.advance(float('nan')))
    assert path.advance(1e-3) == pytest.approx(1e-3, abs=1e-12)      # still at rest


def test_bad_settings_name_the_field():
    with pytest.raises(ConfigError, match="'sensor_delay_s' must be a whole number"):
        ReadingPath(BeamMode(), 0.05, 0.0, T)
    with pytest.raises(ConfigError, match="'mode_damping_ratio' must be in"):
        BeamMode(2.0, 0.0)
    with pytest.raises(ConfigError, match="'sensor_filter_s' must be in"):
        ReadingPath(BeamMode(), 0.0, -1.0, T)


def test_a_rig_with_a_mode_settles_on_the_quasi_static_reading(params):
    from ipmc_sim.rig import rig_from_settings
    from conftest import CONFIG
    base = {'parameters_file': str(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml')}
    plain = rig_from_settings(base)
    rung = rig_from_settings({**base, 'mode_frequency_hz': 2.0, 'mode_damping_ratio': 0.3})
    a = [plain.advance(1.0).displacement_m for _ in range(600)]
    b = [rung.advance(1.0).displacement_m for _ in range(600)]
    assert b[-1] == pytest.approx(a[-1], rel=1e-6)   # DC gain 1: same steady state
    assert max(abs(x - y) for x, y in zip(a[:20], b[:20])) > 1e-6   # but not the transient
