"""The IFT session: iterations, safety, persistence and resume (pure, in-process loop)."""
from dataclasses import replace
import json

from linear_rig import LinearRig
import numpy as np
import pytest

from ipmc_control.closed_loop import loop_runner
from ipmc_control.errors import ConfigError
from ipmc_control.pid import PidConfig
from ipmc_control.schedule import fit_log_schedule
from ipmc_control.studies.sweep import table_markdown
from ipmc_control.tuning import Tuner, TuningSettings, TuningStopped
from ipmc_control.tuning_state import TuningState, load_state, save_state

CONFIG = PidConfig(period_s=0.1, derivative_on='error', derivative_filter_s=0.05,
                   output_min_v=-10.0, output_max_v=10.0)
SETTINGS = TuningSettings(target_m=1e-3, iterations=4)


def runner():
    return loop_runner(LinearRig(), CONFIG, SETTINGS.samples)


def test_a_session_lowers_j_and_keeps_the_100_percent_rule():
    saved, events = [], []
    tuner = Tuner(SETTINGS, CONFIG)
    state = tuner.run(runner(), save=lambda s: saved.append(json.dumps(s.to_json())),
                      report=events.append)
    costs = [h.cost_j for h in state.history] + [state.final.cost_j]
    assert len(costs) == 5 and all(b < a for a, b in zip(costs, costs[1:]))
    assert len(saved) == 5                      # after each of 4 iterations, and at the end
    for h in state.history:
        rho = np.array([h.gains.kp, h.gains.ki, h.gains.kd])
        scale = np.maximum(rho, [0.0, 0.0, rho[0] * 0.1])
        assert np.all(np.abs(h.step) <= scale * (1 + 1e-12))
        assert h.cost_j == pytest.approx(0.5 * np.mean((h.normal.reference_m
                                                        - h.normal.measurement_m) ** 2))
    assert len(state.bags) == 9                 # normal + gradient per iteration, final
    row = tuner.table_row()
    assert row['improvement_percent'] == pytest.approx(100 * (1 - costs[-1] / costs[0]))
    assert [e.phase for e in events][-1] == 'final'


def test_the_gradient_experiment_plays_the_normal_error():
    seen = []
    run = runner()

    def recording(request):
        seen.append(request)
        return run(request)
    Tuner(TuningSettings(target_m=1e-3, iterations=1), CONFIG).run(recording)
    normal, gradient = seen[0], seen[1]
    out = run(normal)
    assert gradient.kind == 'gradient' and gradient.reference.hold_s == pytest.approx(0.1)
    assert np.array(gradient.reference.levels_m) == pytest.approx(out.error_m, abs=1e-15)
    assert out.error_m == pytest.approx(out.reference_m - out.measurement_m)   # e = r - y


def test_a_killed_session_resumes_at_the_last_completed_iteration(tmp_path):
    path = tmp_path / 'state.json'
    whole = Tuner(SETTINGS, CONFIG).run(runner())
    run, calls = runner(), []

    def dies_in_iteration_2(request):
        calls.append(request)
        if len(calls) == 6:                     # the gradient experiment of iteration 2
            raise KeyboardInterrupt
        return run(request)
    with pytest.raises(KeyboardInterrupt):
        Tuner(SETTINGS, CONFIG).run(dies_in_iteration_2, save=lambda s: save_state(path, s))
    state = load_state(path)
    assert isinstance(state, TuningState)
    assert state.iteration == 2 and len(state.history) == 2
    assert len(state.bags) == 4                 # the bags before the kill stay listed
    resumed_calls = []

    def counting(request):
        resumed_calls.append(request)
        return run(request)
    resumed = Tuner(SETTINGS, CONFIG, state).run(counting)
    assert resumed_calls[0].iteration == 2 and resumed_calls[0].kind == 'normal'
    # The plant is deterministic, and the saved state round-trips through its JSON form.
    assert resumed.to_json() == whole.to_json()


def test_a_state_file_of_other_settings_is_refused(tmp_path):
    state = Tuner(SETTINGS, CONFIG).state
    with pytest.raises(ConfigError, match='other settings'):
        Tuner(TuningSettings(target_m=2e-3, iterations=4), CONFIG, state)
    (tmp_path / 'bad.json').write_text('{"version": 99}')
    with pytest.raises(ConfigError, match='version'):
        load_state(tmp_path / 'bad.json')
    (tmp_path / 'cut.json').write_text('{"version": 2, "settings": {}}')
    with pytest.raises(ConfigError, match='incomplete'):
        load_state(tmp_path / 'cut.json')


def test_an_unstable_iteration_restores_the_last_good_gains_with_half_the_step():
    run, spoiled = runner(), []

    def unstable_in_iteration_1(request):
        out = run(request)
        if request.kind == 'normal' and request.iteration == 1 and not spoiled:
            spoiled.append(request)             # once: a 5 mm excursion
            return replace(out, measurement_m=out.measurement_m + 5e-3)
        return out
    reports = []
    state = Tuner(SETTINGS, CONFIG).run(unstable_in_iteration_1, report=reports.append)
    rejected = [e for e in reports if e.phase == 'rejected']
    assert len(rejected) == 1 and 'bound' in rejected[0].message
    first, retried = state.history[0], state.history[1].gains
    rho0 = np.array([first.gains.kp, first.gains.ki, first.gains.kd])
    assert [retried.kp, retried.ki, retried.kd] == pytest.approx(
        rho0 + 0.5 * np.array(first.step), rel=1e-12)
    sizes = state.step_sizes
    assert (sizes.kp, sizes.ki, sizes.kd) == pytest.approx((0.5, 0.5, 0.25))


def test_unstable_initial_gains_stop_the_session():
    run = runner()

    def saturated(request):
        out = run(request)
        return replace(out, saturated=np.ones_like(out.saturated))
    with pytest.raises(TuningStopped, match='initial gains are unstable: output saturated'):
        Tuner(SETTINGS, CONFIG).run(saturated)


def test_settings_are_checked_with_their_ranges():
    with pytest.raises(ConfigError, match="'iterations' must be an integer in"):
        TuningSettings(iterations=0)
    with pytest.raises(ConfigError, match="'gradient_experiment' must be one of"):
        TuningSettings(gradient_experiment='other')
    with pytest.raises(ConfigError, match='does not match'):
        Tuner(TuningSettings(sample_rate_hz=20.0), CONFIG)


def test_an_effort_weight_tunes_for_less_voltage_and_reports_its_criterion():
    # lambda weighs the mean u^2 as much as the mean e^2 of the initial experiment: the
    # session then trades tracking for voltage, so its final voltage is gentler than the
    # chapter's criterion gives, and every J it reports is the weighted one.
    plain = Tuner(SETTINGS, CONFIG).run(runner())
    first = plain.history[0].normal
    lam = float(np.mean(first.error_m ** 2) / np.mean(first.output_v ** 2))
    weighted = Tuner(replace(SETTINGS, effort_weight=lam), CONFIG).run(runner())
    for h in weighted.history:
        e, u = h.normal.reference_m - h.normal.measurement_m, h.normal.output_v
        assert h.cost_j == pytest.approx(0.5 * np.mean(e ** 2 + lam * u ** 2))
    costs = [h.cost_j for h in weighted.history] + [weighted.final.cost_j]
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    rms = [np.sqrt(np.mean(s.final.normal.output_v ** 2)) for s in (plain, weighted)]
    assert rms[1] < rms[0]
    with pytest.raises(ConfigError, match="'effort_weight' must be in"):
        TuningSettings(effort_weight=-1.0)


def test_table_2_3_gives_eq_2_15_beside_the_weighted_criterion():
    # With an effort weight the session's J is the weighted criterion; Table 2.3's row also
    # carries eq. 2.15's J (what the chapter reports), recomputed here from the errors.
    lam = 1e-6
    tuner = Tuner(replace(SETTINGS, effort_weight=lam), CONFIG)
    st = tuner.run(runner())
    row = tuner.table_row()
    for name, record in (('initial', st.history[0].normal), ('final', st.final.normal)):
        e, u = record.reference_m - record.measurement_m, record.output_v
        assert row[f'tracking_cost_j_{name}'] == pytest.approx(0.5 * np.mean(e ** 2))
        assert row[f'cost_j_{name}'] == pytest.approx(0.5 * np.mean(e ** 2 + lam * u ** 2))
    table = table_markdown([row], fit_log_schedule([1e-3, 2e-3], [st.final.gains] * 2), lam)
    cells = [c.strip() for c in table.splitlines()[2].split('|')[1:-1]]
    j0, j1 = row['tracking_cost_j_initial'], row['tracking_cost_j_final']
    assert [float(c) for c in cells[4:6]] == pytest.approx([j0 * 1e9, j1 * 1e9], rel=1e-3)
    assert [float(c) for c in cells[6:8]] == pytest.approx(    # printed to 0.1%
        [100 * (1 - j1 / j0), row['improvement_percent']], abs=0.051)
    assert f'lambda = {lam:g} m^2/V^2' in table
