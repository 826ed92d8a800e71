"""Online IFT on the linear test loop: the schedule of periods, the deviation it costs."""
from linear_rig import LinearRig
import numpy as np
import pytest

from ipmc_control.closed_loop import loop_runner
from ipmc_control.errors import ConfigError
from ipmc_control.online import run_online
from ipmc_control.pid import PidConfig
from ipmc_control.tuning import TuningSettings

CONFIG = PidConfig(period_s=0.1, derivative_on='error', derivative_filter_s=0.05,
                   output_min_v=-10.0, output_max_v=10.0)
SETTINGS = TuningSettings(target_m=1e-3, duration_s=20.0)


def online(every, periods):
    return run_online(SETTINGS, CONFIG, loop_runner(LinearRig(), CONFIG, SETTINGS.samples),
                      periods, every)


def test_every_kth_period_is_a_gradient_experiment_and_tuning_goes_on():
    report = online(3, 12)
    kinds = [p.kind for p in report.periods]
    assert kinds == ['normal', 'normal', 'gradient'] * 4
    normal = [p.cost_vs_reference for p in report.periods if p.kind == 'normal']
    assert normal[-1] < 0.8 * normal[0]            # the gains improved while working
    # A gradient period tracks r - y1 (small), not r: against r it scores about
    # 1/2 mean(r^2) = 2.5e-7 m^2 (less where y2 leans toward r), far above a normal period.
    r_energy = 0.25 * SETTINGS.target_m ** 2
    assert 0.5 * r_energy < report.mean_cost('gradient') < 1.1 * r_energy
    assert report.mean_cost('gradient') > 5 * report.mean_cost('normal')
    # ... and the deviation over the run is the mean J against r over the normal mean.
    costs = [p.cost_vs_reference for p in report.periods]
    assert report.deviation_percent == pytest.approx(
        100 * (np.mean(costs) / np.mean(normal) - 1), rel=1e-12)


def test_a_rarer_gradient_costs_less_deviation():
    assert online(10, 20).deviation_percent < online(3, 21).deviation_percent


def test_online_settings_are_checked():
    with pytest.raises(ConfigError, match="'online_every' must be an integer in"):
        online(1, 10)
    with pytest.raises(ConfigError, match="'online_periods' must be"):
        online(5, 3)


def test_online_ift_takes_back_a_step_by_the_offline_rule():
    """The same acceptance rule as offline (acceptance.py): unusable initial gains stop the
    run; a step whose normal period is unusable is tried again at half, then dropped."""
    from dataclasses import replace

    from ipmc_control.tuning import TuningStopped
    run = loop_runner(LinearRig(), CONFIG, SETTINGS.samples)

    def saturated(request):
        return replace(run(request), saturated=np.ones(SETTINGS.samples, bool))
    with pytest.raises(TuningStopped, match='initial gains are unstable: output saturated'):
        run_online(SETTINGS, CONFIG, saturated, 6, 3)
    calls = []

    def spoil_after_first_step(request):
        out = run(request)
        calls.append(request)
        if request.kind == 'normal' and request.iteration >= 3:    # every period after a step
            return replace(out, measurement_m=out.measurement_m + 5e-3)
        return out
    report = run_online(replace(SETTINGS, max_retries=2), CONFIG, spoil_after_first_step, 8, 3)
    notes = [p.note for p in report.periods if p.kind == 'normal' and p.note]
    assert notes[0].endswith('0.5 of the step') and notes[1].endswith('0.25 of the step')
    assert notes[2].endswith('step dropped')
    # ... and then the last good gains, the initial ones, run on.
    assert report.periods[-1].gains == SETTINGS.initial
