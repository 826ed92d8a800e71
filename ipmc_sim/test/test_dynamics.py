"""The reading path (beam mode, delay, laser filter) against independent solutions."""
import math
import pathlib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ipmc_sim.model.dynamics import BeamMode, ReadingPath
from ipmc_sim.model.errors import ConfigError

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config'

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


def test_a_delay_between_samples_is_linear_between_them():
    # A ramp delayed by 2.3 periods is the same ramp 2.3 periods later, exactly.
    path = ReadingPath(BeamMode(), 2.3 * T, 0.0, T)
    path.reset(0.0)
    out = np.array([path.advance(k * 1e-3) for k in range(1, 11)])
    np.testing.assert_allclose(out, np.clip((np.arange(1, 11) - 2.3) * 1e-3, 0.0, None),
                               rtol=1e-12, atol=1e-18)


def test_bad_settings_name_the_field():
    with pytest.raises(ConfigError, match=r"'sensor_delay_s' must be in \[0, 10\] s"):
        ReadingPath(BeamMode(), -0.05, 0.0, T)
    with pytest.raises(ConfigError, match="'mode_damping_ratio' must be in"):
        BeamMode(2.0, 0.0)
    with pytest.raises(ConfigError, match="'sensor_filter_s' must be in"):
        ReadingPath(BeamMode(), 0.0, -1.0, T)


def test_a_rig_with_a_mode_settles_on_the_quasi_static_reading(params):
    from ipmc_sim.rig import rig_from_settings
    base = {'parameters_file': str(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml')}
    plain = rig_from_settings(base)
    rung = rig_from_settings({**base, 'beam_dynamics': 'first_mode', 'mode_frequency_hz': 2.0,
                              'mode_damping_ratio': 0.3})
    a = [plain.advance((1.0,)).displacement_m for _ in range(600)]
    b = [rung.advance((1.0,)).displacement_m for _ in range(600)]
    assert b[-1] == pytest.approx(a[-1], rel=1e-6)   # DC gain 1: same steady state
    assert max(abs(x - y) for x, y in zip(a[:20], b[:20])) > 1e-6   # but not the transient


def cantilever_first_frequency_fd(length_m, ei_nm2, mass_per_length, n=400):
    """First natural frequency [Hz] of a clamped-free beam, EI y'''' = mu w^2 y, by finite
    differences (an independent check of the closed form): y_0 = y'_0 = 0 at the clamp,
    y'' = y''' = 0 at the free end, imposed through ghost points."""
    h = length_m / n
    a = np.zeros((n, n))                     # unknowns y_1..y_n
    stencil = (1.0, -4.0, 6.0, -4.0, 1.0)
    for i in range(1, n + 1):
        for k, c in zip(range(i - 2, i + 3), stencil):
            if k == -1:                      # ghost y_-1 = y_1 (zero slope at the clamp)
                a[i - 1, 0] += c
            elif k == 0:                     # y_0 = 0
                continue
            elif k <= n:
                a[i - 1, k - 1] += c
            elif k == n + 1:                 # y_n+1 = 2 y_n - y_n-1 (y'' = 0)
                a[i - 1, n - 1] += 2 * c
                a[i - 1, n - 2] -= c
            else:                            # y_n+2 = y_n-2 - 4 y_n-1 + 4 y_n (y''' = 0 too)
                a[i - 1, n - 3] += c
                a[i - 1, n - 2] -= 4 * c
                a[i - 1, n - 1] += 4 * c
    eig = np.linalg.eigvals(a).real
    omega2 = np.min(eig[eig > 0]) * ei_nm2 / (mass_per_length * h ** 4)
    return math.sqrt(omega2) / (2 * math.pi)


def test_the_medium_sets_the_first_mode_of_the_strip(params):
    from ipmc_common.geometry import Geometry
    from ipmc_sim.model.dynamics import first_mode
    g = Geometry(0.035, 0.005, 0.010, 0.0002)         # the chapter's IFT sample
    ei = params.youngs_modulus_pa * g.second_moment_m4
    air = first_mode(g, params.youngs_modulus_pa, 2000.0, 'air')
    water = first_mode(g, params.youngs_modulus_pa, 2000.0, 'water')
    mu_air = 2000.0 * 0.010 * 0.0002 + math.pi / 4 * 1.2 * 0.010 ** 2
    mu_water = 2000.0 * 0.010 * 0.0002 + math.pi / 4 * 998.0 * 0.010 ** 2
    # The finite-difference eigenvalue (400 nodes, O(h^2)) agrees with the closed form
    # to about 1e-4; 1e-3 leaves room.
    assert air.frequency_hz == pytest.approx(cantilever_first_frequency_fd(0.030, ei, mu_air),
                                             rel=1e-3)
    assert water.frequency_hz == pytest.approx(
        cantilever_first_frequency_fd(0.030, ei, mu_water), rel=1e-3)
    assert water.frequency_hz == pytest.approx(2.34, abs=0.01)   # config/rig_study.yaml
    assert (air.damping_ratio, water.damping_ratio) == (0.02, 0.2)
    assert first_mode(g, params.youngs_modulus_pa, 2000.0, 'water', 0.5).damping_ratio == 0.5


def test_a_mode_setting_without_the_mode_is_refused():
    from ipmc_sim.rig import rig_from_settings
    base = {'parameters_file': str(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml')}
    with pytest.raises(ConfigError, match="'mode_frequency_hz' is set but 'beam_dynamics' is "
                       'quasi_static'):
        rig_from_settings({**base, 'mode_frequency_hz': 2.0})
    water = rig_from_settings({**base, 'beam_dynamics': 'first_mode'})
    air = rig_from_settings({**base, 'beam_dynamics': 'first_mode', 'medium': 'air'})
    assert water.path.mode.frequency_hz < 0.3 * air.path.mode.frequency_hz
