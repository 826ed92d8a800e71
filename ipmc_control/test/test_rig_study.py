"""The rig study's trend checks and its config validation (pure)."""
from dataclasses import replace
import pathlib

import pytest

from ipmc_common.parameter_files import load_document
from ipmc_control.chapter import TABLE_2_3
from ipmc_control.errors import ConfigError
from ipmc_control.studies.rig_study import load_study, run_study, study_rig, trends
from ipmc_sim.devices.first_order import FirstOrderDelayRig

REPO = pathlib.Path(__file__).resolve().parents[2]


def rows_from(table):
    return [{'target_m': t, 'kp': v[0], 'ki': v[1], 'kd': v[2], 'cost_j_initial': v[3],
             'cost_j_final': v[4], 'improvement_percent': v[5]} for t, v in table.items()]


def test_the_chapters_own_table_passes_every_trend_it_can_be_checked_for():
    checks = trends(rows_from(TABLE_2_3))
    assert checks == {'kp_falls': True, 'ki_falls': True, 'kp_range': True,
                      'kd_hundreds': True, 'improves': True}   # no 0.1/0.2 mm rows: no low_snr


def test_each_trend_can_fail():
    rows = rows_from(TABLE_2_3)
    flat = [dict(r, kp=1000.0 + 100.0 * i) for i, r in enumerate(rows)]   # Kp rising
    assert trends(flat)['kp_falls'] is False
    assert trends([dict(r, kd=2000.0) for r in rows])['kd_hundreds'] is False
    assert trends([dict(r, improvement_percent=10.0) for r in rows])['improves'] is False
    low = rows + [{'target_m': 1e-4, 'kp': 9000.0, 'ki': 1.0, 'kd': 1.0,
                   'cost_j_initial': 1.0, 'cost_j_final': 1.0, 'improvement_percent': 50.0}]
    assert trends(low)['low_snr'] is False


def test_a_bad_variant_setting_stops_before_any_tuning():
    doc = load_document(REPO / 'config' / 'rig_study.yaml')
    doc['plant_sim']['ros__parameters']['parameters_file'] = str(
        REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml')
    plan = load_study(doc)
    assert 'mode_water' in plan.variants and len(plan.targets_m) == 9
    assert plan.variants['mode_water']['beam_dynamics'] == 'first_mode'
    assert plan.overrides['mode_water'] == {
        'parameters_file': 'config/materials/nafion_pt_table_2_2.yaml', 'laser_noise_m': 2e-6,
        'beam_dynamics': 'first_mode'}
    assert plan.controller.derivative_on == 'error' and plan.tuning.iterations == 5
    doc['rig_study']['ros__parameters']['mode_water']['sensor_delay_s'] = 20.0
    with pytest.raises(ConfigError, match="variant 'mode_water': .*'sensor_delay_s' must be "
                       r'in \[0, 10\]'):
        load_study(doc)


def test_a_missing_variant_list_is_named():
    doc = load_document(REPO / 'config' / 'rig_study.yaml')
    del doc['rig_study']['ros__parameters']['variants']
    with pytest.raises(ConfigError, match="'rig_study.variants' must be a non-empty list"):
        load_study(doc)


def test_a_missing_section_is_named_not_a_key_error():
    doc = load_document(REPO / 'config' / 'rig_study.yaml')
    del doc['plant_sim']
    with pytest.raises(ConfigError, match="needs a 'plant_sim: ros__parameters:' section"):
        load_study(doc)


def test_the_comparison_plan_names_what_is_missing(tmp_path):
    import json

    from ipmc_control.studies.comparison import load_compare
    doc = load_document(REPO / 'config' / 'gs_vs_pid.yaml')
    doc['compare']['ros__parameters']['schedule_file'] = str(
        REPO / 'config' / 'schedule_simulated_rig.yaml')
    plan = load_compare(doc)
    assert [name for name, _, _ in plan.runs][0] == 'random_stair_step'
    assert [label for label, _ in plan.controllers()] == ['PID', 'GS 300 um', 'GS 500 um']
    assert set(plan.schedule) == {f'schedule_{g}_{c}' for g in ('kp', 'ki', 'kd')
                                  for c in 'ab'}
    bad = tmp_path / 'tuning.json'
    bad.write_text(json.dumps({'success': True}))
    with pytest.raises(ConfigError, match="is not a tuning.json with final kp, ki, kd"):
        load_compare(doc, pid_from=bad)
    with pytest.raises(ConfigError, match="cannot read tuning result"):
        load_compare(doc, pid_from=tmp_path / 'none.json')
    doc['compare']['ros__parameters']['schedule_file'] = str(tmp_path / 'no_schedule.yaml')
    with pytest.raises(ConfigError, match="cannot read parameter file"):
        load_compare(doc)


def test_a_yardstick_variant_tunes_on_the_first_order_strip():
    doc = load_document(REPO / 'config' / 'rig_study_seeds.yaml')
    plan = load_study(doc)
    rig = study_rig(plan.variants['yardstick_seed_2'])
    assert isinstance(rig, FirstOrderDelayRig)
    assert (rig.gain_m_per_v, rig.time_constant_s, rig.delay_s, rig.dead_band_v) == (
        2.46e-3, 1.38, 0.22, 0.27)
    assert rig.sensor.seed == 2
    # Two IFT iterations at 1 mm on it: the session runs and moves the gains (a strip that
    # did not respond, or a reading that did not reach the tuner, would leave them).
    one = replace(plan, variants={'y': plan.variants['yardstick_seed_2']},
                  overrides={'y': {}}, targets_m=[1e-3],
                  tuning=replace(plan.tuning, iterations=2))
    row = run_study(one, jobs=1)['y']['rows'][0]
    assert row['kp'] != 1000.0 and row['improvement_percent'] > 5.0
    doc['rig_study']['ros__parameters']['yardstick_seed_1']['E_Pa'] = 1e8
    with pytest.raises(ConfigError, match="variant 'yardstick_seed_1': unknown "
                       'first_order_delay setting'):
        load_study(doc)
    doc['rig_study']['ros__parameters']['yardstick_seed_1'] = {'plant_model': 'fopdt'}
    with pytest.raises(ConfigError, match="'plant_model' must be one of ipmc, "
                       'first_order_delay'):
        load_study(doc)
