"""Whole-plant behaviour: back relaxation, hysteresis, exactness, state, energy, bad input."""
import numpy as np
import pytest

from ipmc_sim import inputs, studies
from ipmc_sim.model.errors import ConfigError, ExtrapolationError
from ipmc_sim.model.plant import Plant
from ipmc_sim.model.sensor import LaserSensor


def test_dc_step_shows_back_relaxation(plant):
    # 1 V step: the tip peaks and then relaxes back toward its (smaller) steady value.
    r = plant.simulate(np.full(1200, 1.0), 0.5)
    y = r.tip_displacement_m
    k = int(np.argmax(y))
    assert 0 < k < y.size - 1
    assert y[-1] < 0.8 * y[k]
    steady = plant.simulate(np.array([1.0, 1.0]), 36000.0).tip_displacement_m[-1]
    assert 0 < steady < 0.5 * y[k]


def test_result_does_not_depend_on_sample_period(plant):
    # Exact discretisation: 1 ms and 100 ms samples agree at common instants.
    v_fine = inputs.Stairs((0.0, 2.0, -1.0, 3.0), 5.0).sample(20.0, 1000.0)
    fine = plant.simulate(v_fine, 1e-3)
    coarse = plant.simulate(v_fine[::100], 0.1)
    np.testing.assert_allclose(coarse.tip_displacement_m, fine.tip_displacement_m[::100],
                               rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(coarse.current_a, fine.current_a[::100], rtol=1e-9)
    assert coarse.energy_j == pytest.approx(fine.energy_j, rel=1e-9)


def test_closed_form_within_runs_equals_stepping_sample_by_sample(plant):
    # One call steps once per run of held voltage and fills in the samples in closed form;
    # one call per sample steps every sample. Both are exact, so they agree to rounding.
    v = inputs.Stairs((1.0, -2.0, 3.0, 0.0), 2.5).sample(12.0, 20.0)
    whole = plant.simulate(v, 0.05)
    state, tip, current = None, [], []
    for vk in v:
        r = plant.simulate(np.array([vk]), 0.05, state=state)
        state = r.final_state
        tip.append(r.tip_displacement_m[0])
        current.append(r.current_a[0])
    scale = np.abs(whole.tip_displacement_m).max()
    np.testing.assert_allclose(whole.tip_displacement_m, tip, rtol=1e-9, atol=1e-12 * scale)
    np.testing.assert_allclose(whole.current_a, current, rtol=1e-9)


def test_state_carries_over_between_calls(plant):
    v = 3.0 * np.sin(2 * np.pi * 0.1 * np.arange(2000) * 0.01)
    whole = plant.simulate(v, 0.01)
    first = plant.simulate(v[:777], 0.01)
    second = plant.simulate(v[777:], 0.01, state=first.final_state)
    np.testing.assert_allclose(second.stress_pa, whole.stress_pa[777:], rtol=1e-10, atol=1e-9)


def test_energy_is_integral_of_power(plant):
    r = plant.simulate(inputs.Sine(2.0, 0.2).sample(10.0, 20000.0), 5e-5)
    # Trapezoid rule on a 50 us grid: error well below 1e-4 of the total.
    assert r.energy_j == pytest.approx(np.sum(r.power_w) * 5e-5, rel=1e-3)


@pytest.mark.parametrize('frequency', [0.2, 0.1, 0.025])
def test_sinusoid_gives_hysteresis_loops(plant, frequency):
    v, i, y = studies.hysteresis(plant, frequency, rate_hz=100.0)
    period = int(round(100.0 / frequency))
    last = slice(v.size - period, v.size)
    # The path up differs from the path down: the loops enclose area.
    assert studies.loop_area(v[last], i[last]) > 0.05 * np.ptp(v) * np.ptp(i[last])
    assert studies.loop_area(v[last], y[last]) > 0.05 * np.ptp(v) * np.ptp(y[last])


def test_hysteresis_shape_changes_with_frequency(plant):
    areas, spans = [], []
    for f in (0.2, 0.1, 0.025):
        v, _, y = studies.hysteresis(plant, f, rate_hz=100.0)
        last = slice(v.size - int(round(100.0 / f)), v.size)
        areas.append(studies.loop_area(v[last], y[last]))
        spans.append(np.ptp(y[last]))
    # Slower sinusoids move the tip further (Fig. 2.10), and the loops differ by > 20 %.
    assert spans[0] < spans[1] < spans[2]
    pairs = ((areas[0], areas[1]), (areas[1], areas[2]))
    assert min(abs(a - b) / max(a, b) for a, b in pairs) > 0.2


def test_negative_voltage_mirrors_positive(plant):
    pos = plant.simulate(np.full(100, 2.0), 0.1, blocked_force=True)
    neg = plant.simulate(np.full(100, -2.0), 0.1, blocked_force=True)
    np.testing.assert_allclose(neg.current_a, -pos.current_a)
    np.testing.assert_allclose(neg.tip_displacement_m, -pos.tip_displacement_m)
    np.testing.assert_allclose(neg.blocked_force_n, -pos.blocked_force_n, atol=1e-15)


def test_voltage_beyond_identified_range_is_refused_or_flagged(params, plant):
    # rho_f reaches 0 first, at 4.4083 / 1.2561 = 3.510 V (rho_s at 3.512 V); extrapolation
    # stops 2% below: 3.439 V.
    limit = 0.98 * 4.4083 / 1.2561
    with pytest.raises(ExtrapolationError, match=r"'voltage' must be in \[-3, 3\] V.*"
                       r"permits up to 3\.44 V"):
        plant.simulate(np.full(10, 3.2), 0.1)
    lenient = Plant(params.identification_geometry, params, allow_extrapolation=True)
    r = lenient.simulate(np.array([1.0, 3.2, limit - 1e-6, 1.0]), 0.1)
    assert r.extrapolated.tolist() == [False, True, True, False]
    with pytest.raises(ExtrapolationError, match=r'must be in \[-3\.44, 3\.44\] V even when '
                       'extrapolating'):
        lenient.simulate(np.full(10, limit + 1e-6), 0.1)


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_non_finite_input_is_refused(plant, bad):
    with pytest.raises(ConfigError, match="'voltage' command must be finite.*sample 3"):
        plant.simulate(np.array([0.0, 1.0, 1.0, bad]), 0.1)


def test_bad_sample_period_and_empty_input(plant):
    with pytest.raises(ConfigError, match="'sample_period_s' must be in"):
        plant.simulate(np.ones(3), 0.0)
    with pytest.raises(ConfigError, match='non-empty 1-D'):
        plant.simulate(np.array([]), 0.1)


def test_laser_outside_beam_is_refused(params):
    with pytest.raises(ConfigError, match=r"laser 'position_m' must be in \(0, L_B"):
        Plant(params.identification_geometry, params, sensor=LaserSensor(0.02))


def test_laser_noise_is_seeded_and_quantised(params):
    def reading(seed):
        p = Plant(params.identification_geometry, params,
                  sensor=LaserSensor(0.015, 3e-6, 5e-6, seed))
        return p.simulate(np.full(200, 1.0), 0.1).sensor_m
    a, b, c = reading(1), reading(1), reading(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_allclose(a / 3e-6, np.round(a / 3e-6), atol=1e-9)


@pytest.mark.parametrize('before_v, after_v', [(3.0, 0.0), (2.0, 3.0), (3.0, -3.0)])
def test_displacement_and_force_are_continuous_when_the_voltage_changes(plant, before_v,
                                                                        after_v):
    """A strip cannot teleport: across a change of the held voltage, the tip and the force on
    a stop move by an amount that shrinks with the sample period (what a continuous response
    does), where the controllable-form realisation jumped by 46% (2.168 -> 3.159 mm when
    3 V was switched off after 30 s). One sample either side at 1 ms: below 2 um and
    0.01 gf, against a 2 mm, 5 gf response."""
    h = 1e-3
    n = int(30.0 / h)
    v = np.r_[np.full(n, before_v), np.full(n // 10, after_v)]
    r = plant.simulate(v, h, blocked_force=True)
    y, f = r.tip_displacement_m, r.blocked_force_n
    assert abs(y[n] - y[n - 1]) < 2e-6 and abs(y[n + 1] - y[n]) < 2e-6
    assert abs(f[n] - f[n - 1]) < 0.01 * 9.80665e-3
    # ... and at 10 ms the step across the switch is about ten times larger: O(h), no jump.
    coarse = plant.simulate(v[::10], 10 * h, blocked_force=True).tip_displacement_m
    k = n // 10
    assert abs(coarse[k] - coarse[k - 1]) < 2e-5


def test_a_change_of_voltage_keeps_the_stress_and_relaxes_from_it(plant):
    """After 30 s at 3 V the strip is at 2.17 mm; switched off it starts from there and
    relaxes back (the slow mode), it does not first overshoot."""
    h = 0.01
    r = plant.simulate(np.r_[np.full(3000, 3.0), np.zeros(6000)], h)
    y = r.tip_displacement_m
    assert y[2999] == pytest.approx(2.168e-3, abs=2e-6)
    assert np.max(y[3000:]) <= y[2999] + 1e-6
    assert y[-1] < 0.5 * y[2999]
