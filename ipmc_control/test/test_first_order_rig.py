"""The chapter case's yardstick strip: its response against the closed form, its settings
checks, and a chapter_case fit that recovers a known one from J alone (pure, offline)."""
from dataclasses import replace
import math
import pathlib

import numpy as np
import pytest

from ipmc_common.parameter_files import load_document
from ipmc_control.errors import ConfigError
from ipmc_control.pid import PidConfig
from ipmc_control.studies.chapter_case import (
    CasePlan,
    Variant,
    build_rig,
    case_markdown,
    chapter_runs,
    fit_variant,
    load_case,
    log_rms,
    run_all,
    run_case,
    step_response,
)
from ipmc_sim.devices.first_order import FirstOrderDelayRig, first_order_rig_from_settings

REPO = pathlib.Path(__file__).resolve().parents[2]
CONFIG = PidConfig(period_s=0.1, derivative_filter_s=0.1, derivative_on='error')


def delayed_step(t, gain, tau, delay, volts):
    """y(t) of G exp(-d s) / (tau s + 1) after a step of `volts` at t = 0."""
    return np.where(t > delay, gain * volts * (1.0 - np.exp(-(t - delay) / tau)), 0.0)


@pytest.mark.parametrize('delay_s', [0.0, 0.2, 0.234])   # whole and part periods
def test_a_step_reads_the_closed_form_delayed_first_order(delay_s):
    rig = FirstOrderDelayRig(2e-3, 0.8, delay_s, dead_band_v=0.25, driver_limit_v=3.0)
    readings = [rig.sample.displacement_m] + [rig.advance((5.0,)).displacement_m
                                              for _ in range(40)]
    t = 0.1 * np.arange(41)
    # The driver holds 3 V of the 5 V asked; the strip sees 3 - 0.25 V.
    np.testing.assert_allclose(readings, delayed_step(t, 2e-3, 0.8, delay_s, 2.75),
                               rtol=1e-12, atol=1e-15)
    assert rig.sample.applied_voltage_v == 3.0


def test_a_voltage_within_the_band_moves_nothing_and_rest_is_restored_on_reset():
    rig = FirstOrderDelayRig(2e-3, 0.5, 0.1, dead_band_v=0.3)
    assert all(rig.advance((-0.3,)).displacement_m == 0.0 for _ in range(20))
    rig.advance((-1.0,))
    rig.advance((-1.0,))
    assert rig.sample.displacement_m < 0.0          # it follows the sign
    rig.reset()
    assert rig.sample.displacement_m == 0.0
    assert rig.advance((0.0,)).displacement_m == 0.0


def test_noise_is_the_lasers_and_each_reset_draws_a_new_stream_of_the_seed():
    def series(rig):
        return np.array([rig.advance((0.0,)).displacement_m for _ in range(2000)])
    rig = FirstOrderDelayRig(1e-3, 1.0, laser_noise_m=5e-5, laser_resolution_m=3e-6, seed=4)
    first = series(rig)
    rig.reset()
    second = series(rig)
    again = series(FirstOrderDelayRig(1e-3, 1.0, laser_noise_m=5e-5,
                                      laser_resolution_m=3e-6, seed=4))
    np.testing.assert_array_equal(first, again)          # a seed replays
    assert not np.array_equal(first, second)
    # 2000 samples: the standard deviation within 5% (its standard error is 1.6%).
    assert np.std(first) == pytest.approx(5e-5, rel=0.05)
    np.testing.assert_allclose(first / 3e-6, np.round(first / 3e-6), atol=1e-9)


def test_settings_are_checked_against_their_ranges():
    rig = first_order_rig_from_settings({'gain_m_per_v': 1e-3, 'time_constant_s': 2.0,
                                         'sample_rate_hz': 20.0, 'parameters_file': 'x'})
    assert (rig.gain_m_per_v, rig.time_constant_s, rig.sample_period_s) == (1e-3, 2.0, 0.05)
    with pytest.raises(ConfigError, match="'time_constant_s' must be in"):
        first_order_rig_from_settings({'time_constant_s': 0.0})
    with pytest.raises(ConfigError, match="'sensor_delay_s' must be in"):
        first_order_rig_from_settings({'sensor_delay_s': -0.1})


def test_chapter_case_fits_a_known_first_order_strip_from_j_alone():
    # "Chapter" J made by a yardstick strip at four runs of both tables; fitted on all of
    # them (fit_on all) from the middle of its bounds, the fit must find it again. The
    # noise is off so that the truth is an exact zero of the loss; 0.05 in ln leaves room
    # for Nelder-Mead's stopping tolerance.
    truth = {'gain_m_per_v': 1.5e-3, 'time_constant_s': 0.7, 'laser_noise_m': 0.0}
    made_by = Variant('truth', truth, {}, {}, 'first_order_delay')
    runs = [r for r in chapter_runs() if r.name in (
        'table_2_3 1 mm initial', 'table_2_3 3 mm tuned', 'random_stair_step PID',
        'sine_0p1Hz_3mm GS')]
    made = run_all(made_by, CONFIG, runs=runs)
    runs = [replace(r, chapter_j=m['simulated_j']) for r, m in zip(runs, made)]
    start = Variant('fit', {'laser_noise_m': 0.0},
                    {}, {'gain_m_per_v': (3e-4, 6e-3), 'time_constant_s': (0.1, 5.0)},
                    'first_order_delay', 'all')
    fitted, record = fit_variant(start, CONFIG, 60, runs=runs)
    assert record['fit_on'] == 'all'
    assert record['log_rms_fitted'] < 0.02
    assert math.log(fitted.plant['gain_m_per_v'] / 1.5e-3) == pytest.approx(0.0, abs=0.05)
    assert math.log(fitted.plant['time_constant_s'] / 0.7) == pytest.approx(0.0, abs=0.05)
    assert isinstance(build_rig(fitted), FirstOrderDelayRig)
    # Fitted on Table 2.3 (the default), the loss is that of its two runs alone: with the
    # "chapter" J of the section 2.4.6 runs doubled, the loss the fit reports is still the
    # table's.
    runs = [replace(r, chapter_j=2 * r.chapter_j) if r.table == 'section_2_4_6' else r
            for r in runs]
    table_fit, record = fit_variant(replace(start, fit_on='table_2_3'), CONFIG, 8, runs=runs)
    assert record['fit_on'] == 'table_2_3'
    table_runs = [r for r in runs if r.table == 'table_2_3']
    assert record['log_rms_fitted'] == pytest.approx(
        log_rms(run_all(table_fit, CONFIG, runs=table_runs)), rel=1e-12)
    assert log_rms(run_all(table_fit, CONFIG, runs=runs)) > record['log_rms_fitted'] + 0.1


def test_a_case_file_keeps_each_plant_models_keys_apart():
    doc = load_document(REPO / 'config' / 'chapter_case.yaml')
    params = doc['chapter_case']['ros__parameters']
    plan = {v.name: v for v in load_case(doc).variants}
    assert plan['first_order_delay'].plant_model == 'first_order_delay'
    assert plan['first_order_delay_all'].fit_on == 'all'
    assert plan['simulated_rig'].plant_model == 'ipmc'
    params['first_order_delay']['E_Pa'] = 1e8
    with pytest.raises(ConfigError, match=r"'first_order_delay.E_Pa' is neither a plant_sim "
                       r'setting nor one of \[.gain_m_per_v., .time_constant_s.\]'):
        load_case(doc)
    del params['first_order_delay']['E_Pa']
    params['thin_membrane']['gain_m_per_v'] = 1e-3
    with pytest.raises(ConfigError, match="'thin_membrane.gain_m_per_v' is neither"):
        load_case(doc)
    del params['thin_membrane']['gain_m_per_v']
    params['first_order_delay']['plant_model'] = 'fopdt'
    with pytest.raises(ConfigError, match=r"'first_order_delay.plant_model' must be one of "
                       'ipmc, first_order_delay'):
        load_case(doc)
    params['first_order_delay']['plant_model'] = 'first_order_delay'
    params['first_order_delay']['fit_on'] = 'both'
    with pytest.raises(ConfigError, match="'first_order_delay.fit_on' must be one of"):
        load_case(doc)
    params['first_order_delay']['fit_on'] = 'table_2_3'
    params['first_order_delay']['time_constant_s'] = [0.0, 5.0]
    with pytest.raises(ConfigError, match="'first_order_delay.time_constant_s' must be in"):
        load_case(doc)


def test_the_case_probes_each_variant_open_loop_with_the_noise_off():
    # A noisy yardstick variant: the probe must read the closed form, noise off, at
    # 0.5-10 s after 1 V and 3 V steps (3 V: the driver's limit, so 3 V less the band).
    noisy = Variant('ruler', {'gain_m_per_v': 1.2e-3, 'time_constant_s': 0.9,
                              'dead_band_v': 0.2, 'sensor_delay_s': 0.25,
                              'laser_noise_m': 5e-5, 'laser_resolution_m': 0.0}, {}, {},
                    'first_order_delay')
    probe = step_response(noisy)
    t = np.array([0.5, 1.0, 2.0, 3.0, 5.0, 10.0])
    for key, volts in (('1 V', 1.0), ('3 V', 3.0)):
        np.testing.assert_allclose(probe[key], delayed_step(t, 1.2e-3, 0.9, 0.25, volts - 0.2),
                                   rtol=1e-9)


def test_the_case_report_names_what_was_fitted_on_and_shows_the_probes():
    ruler = {'gain_m_per_v': 2e-3, 'time_constant_s': 1.0, 'laser_noise_m': 0.0}
    plan = CasePlan([Variant('fixed', ruler, {}, {}, 'first_order_delay'),
                     Variant('all', ruler, {}, {'time_constant_s': (0.5, 2.0)},
                             'first_order_delay', 'all')], CONFIG, 3)
    results = run_case(plan, jobs=1)
    assert results['all']['fit']['evaluations'] == 3
    assert len(results['fixed']['rows']) == 24
    report = case_markdown(results)
    fixed_row = next(line for line in report.splitlines() if line.startswith('| fixed |'))
    all_row = next(line for line in report.splitlines() if line.startswith('| all |'))
    assert fixed_row.endswith('| - |')
    assert 'on all 24 (nothing held out): time_constant_s = ' in all_row
    # The probe of the unfitted ruler, 1 s after 1 V: 2 mm/V (1 - e^-1).
    probe = f"| fixed | 1 V | {2.0 * (1 - math.exp(-0.5)):.2f} | {2.0 * (1 - math.exp(-1)):.2f} |"
    assert probe in report
