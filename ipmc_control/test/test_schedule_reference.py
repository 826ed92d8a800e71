"""Gain schedule against eqs. 2.21-2.23, references, J and the experiment file."""
import math

import numpy as np
import pytest

from ipmc_control.chapter import GS_VS_PID, STEPPER_MOTOR, TABLE_2_3
from ipmc_control.cost import tracking_cost
from ipmc_control.errors import ConfigError
from ipmc_control.experiment_file import load_goal
from ipmc_control.pid import Gains
from ipmc_control.reference import Reference
from ipmc_control.schedule import (
    CHAPTER_COEFFICIENTS,
    LogGainSchedule,
    fit_log_schedule,
    schedule_parameters,
)


def test_schedule_coefficients_are_the_chapters(chapter):
    for name, (a, b) in CHAPTER_COEFFICIENTS.items():
        assert chapter['gain_schedule'][name[0].upper() + name[1:]] == {'a': a, 'b': b}
    assert LogGainSchedule().cutoff_m == chapter['gain_schedule']['cutoff_m']


def test_fitting_table_2_3_gives_eqs_2_21_to_2_23(chapter):
    # The chapter's schedule is the least-squares log fit of its Table 2.3 (0.3-3 mm).
    rows = chapter['table_2_3']
    fit = fit_log_schedule([row['target_mm'] * 1e-3 for row in rows],
                           [Gains(row['Kp'], row['Ki'], row['Kd']) for row in rows])
    for name in ('kp', 'ki', 'kd'):
        expected = chapter['gain_schedule'][name[0].upper() + name[1:]]
        # The chapter prints a to 4 significant figures, b to 5.
        assert getattr(fit.schedule, name) == pytest.approx((expected['a'], expected['b']),
                                                            rel=2e-4)
    assert fit.r_squared['kp'] > 0.9 and fit.r_squared['kd'] < 0.5   # Kd scatters
    assert schedule_parameters(fit.schedule)['schedule_kp_a'] == fit.schedule.kp[0]


def test_the_chapter_results_module_matches_the_transcription(chapter):
    for row in chapter['table_2_3']:
        ours = TABLE_2_3[min(TABLE_2_3, key=lambda r: abs(r - row['target_mm'] * 1e-3))]
        assert ours == pytest.approx((row['Kp'], row['Ki'], row['Kd'], row['J_initial_e9'] * 1e-9,
                                      row['J_final_e9'] * 1e-9, row['improvement_percent']),
                                     rel=1e-12)
    assert len(TABLE_2_3) == len(chapter['table_2_3'])
    for name, values in chapter['gs_vs_pid'].items():
        assert GS_VS_PID[name] == pytest.approx({'pid': values['PID'], 'gs': values['GS']},
                                                rel=1e-12)
    motor = chapter['stepper_motor']
    assert {k: STEPPER_MOTOR[k] for k in ('length_total_m', 'length_clamped_m', 'width_m')} \
        == motor['chosen_ipmc']
    assert (STEPPER_MOTOR['pulse_voltage_v'], STEPPER_MOTOR['step_angle_deg'],
            STEPPER_MOTOR['four_ipmc_pair_phase_deg'], STEPPER_MOTOR['friction_static_gf'],
            STEPPER_MOTOR['friction_dynamic_gf']) == (
        motor['pulse_voltage_V'], motor['step_angle_deg'], motor['four_ipmc_pair_phase_deg'],
        motor['friction_static_gf'], motor['friction_dynamic_gf'])


def test_fit_leaves_out_targets_below_the_cutoff():
    exact = LogGainSchedule(kp=(-800.0, -3000.0), ki=(-700.0, -3000.0), kd=(80.0, 1000.0))
    targets = [1e-4, 2e-4, 3e-4, 1e-3, 3e-3]
    gains = [exact.gains(r) if r >= 3e-4 else Gains(1.0, 1.0, 1.0) for r in targets]
    fit = fit_log_schedule(targets, gains)
    assert fit.targets_m == (3e-4, 1e-3, 3e-3)
    assert fit.schedule.kp == pytest.approx((-800.0, -3000.0), rel=1e-9)
    assert fit.rms['kd'] == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(ValueError, match='at least two targets'):
        fit_log_schedule([1e-4, 1e-3], [Gains(1, 1, 1)] * 2, cutoff_m=5e-4)


def test_theil_sen_is_not_dragged_by_one_target_far_off():
    # A sweep on a noisy rig: six targets on the line, one (2 mm) tuned to three times its
    # gains. Theil-Sen gives the line back exactly (15 of the 21 pairwise slopes are its
    # own, the median among them); least squares tilts it.
    exact = LogGainSchedule(kp=(500.0, 7000.0), ki=(300.0, 3000.0), kd=(200.0, 2000.0))
    targets = [3e-4, 5e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3, 3e-3]
    gains = [exact.gains(r) for r in targets]
    g = gains[4]
    gains[4] = Gains(3 * g.kp, 3 * g.ki, 3 * g.kd)
    robust = fit_log_schedule(targets, gains, method='theil_sen')
    plain = fit_log_schedule(targets, gains)
    assert (robust.method, plain.method) == ('theil_sen', 'least_squares')
    for name in ('kp', 'ki', 'kd'):
        assert getattr(robust.schedule, name) == pytest.approx(getattr(exact, name), rel=1e-9)
        a, _ = getattr(plain.schedule, name)
        assert abs(a - getattr(exact, name)[0]) > 0.2 * abs(getattr(exact, name)[0])
    with pytest.raises(ValueError, match="schedule_fit must be one of least_squares, "
                                         "theil_sen, got 'median'"):
        fit_log_schedule(targets, gains, method='median')
    from ipmc_control.studies.sweep import load_sweep
    assert load_sweep({'sweep': {'ros__parameters': {'schedule_fit': 'theil_sen'}}})[2] == \
        'theil_sen'
    with pytest.raises(ConfigError, match="'schedule_fit' must be one of"):
        load_sweep({'sweep': {'ros__parameters': {'schedule_fit': 'median'}}})


def test_schedule_values_and_cutoff():
    s = LogGainSchedule()
    # Kp(1 mm) = -839.7 ln(1e-3) - 3757.6 = 2042.8 (the chapter notes 2043 vs Table 2.3's 2020).
    assert s.gains(1e-3).kp == pytest.approx(-839.7 * math.log(1e-3) - 3757.6, rel=1e-12)
    assert s.gains(-2e-3) == s.gains(2e-3)
    assert s.gains(0.0) == s.gains(1e-4) == s.gains(3e-4)
    assert s.gains(5e-4).kp < s.gains(3e-4).kp          # Kp falls with the target
    assert LogGainSchedule(cutoff_m=5e-4).gains(3e-4) == s.gains(5e-4)


def test_stairs_reference_is_the_chapters_60s_sequence():
    r = Reference('stairs', 1e-3, 15.0).sample(600, 0.1)
    assert np.all(r[:150] == 1e-3) and np.all(r[150:300] == 0.0)
    assert np.all(r[300:450] == -1e-3) and np.all(r[450:] == 0.0)


def test_other_references():
    assert Reference('sine', 5e-4, frequency_hz=0.1).at(2.5) == pytest.approx(5e-4)
    assert Reference('levels', hold_s=2.0, levels_m=(1e-4, 2e-3)).sample(6, 1.0).tolist() == \
        [1e-4, 1e-4, 2e-3, 2e-3, 2e-3, 2e-3]
    with pytest.raises(ConfigError, match="'reference.kind' must be one of"):
        Reference('ramp', 1e-3)
    with pytest.raises(ConfigError, match=r"'reference.amplitude_m' must be in \[-1.5708, "
                       r"1.5708\] m or rad"):
        Reference('step', 2.0)
    with pytest.raises(ConfigError, match="'reference.levels_m' must hold"):
        Reference('levels')


def test_cost_is_eq_2_15():
    from ipmc_control.cost import RunningCost
    y, r = np.array([1.0, 2.0, 4.0]), np.array([1.0, 1.0, 1.0])
    assert tracking_cost(r - y) == pytest.approx((0 + 1 + 9) / 6)
    running = RunningCost()
    assert np.isnan(running.value)
    for e in r - y:
        running.add(e)
    assert running.value == pytest.approx((0 + 1 + 9) / 6, rel=1e-15)
    with pytest.raises(ValueError, match='non-empty'):
        tracking_cost([])


def test_experiment_file_is_checked():
    doc = {'run_experiment': {'ros__parameters': {
        'reference': {'kind': 'stairs', 'amplitude_m': 1e-3}, 'duration_s': 60.0}}}
    goal = load_goal(doc)
    assert goal.reference.hold_s == 15.0 and goal.kp == 1000.0 and goal.mode == 'pid'
    doc['run_experiment']['ros__parameters']['durtion_s'] = 1.0
    with pytest.raises(ConfigError, match='unknown key.*durtion_s'):
        load_goal(doc)
    with pytest.raises(ConfigError, match="'sample_rate_hz' must be in"):
        load_goal({'run_experiment': {'ros__parameters': {
            'reference': {'kind': 'step', 'amplitude_m': 1e-3}, 'sample_rate_hz': 0.0}}})


def test_rest_detection_ignores_noise_but_not_drift():
    from ipmc_control.rest import at_rest
    rng = np.random.default_rng(0)
    t = np.arange(50) * 0.1
    noisy = list(zip(t, 2e-6 * rng.standard_normal(50)))        # still, 2 um noise
    drifting = list(zip(t, 1e-5 * t + 2e-6 * rng.standard_normal(50)))   # 10 um/s creep
    assert at_rest(noisy, 5.0, 5e-6)
    assert not at_rest(drifting, 5.0, 5e-6)
    assert not at_rest(noisy[:20], 5.0, 5e-6)                   # window not yet filled


def test_schedule_parameters_round_trip():
    # The controller reads back what the sweep writes (schedule_kp_a, ... schedule_cutoff_m).
    from ipmc_control.schedule import schedule_from_parameters, schedule_parameters
    s = LogGainSchedule(kp=(506.0, 6323.3), ki=(358.7, 3091.9), kd=(256.3, 1956.9),
                        cutoff_m=5e-4)
    assert schedule_from_parameters(schedule_parameters(s)) == s
    assert schedule_from_parameters(schedule_parameters(s)).gains(2e-3) == s.gains(2e-3)


def test_the_reference_bound_follows_the_signal():
    """0.2 is a unit error on the laser (metres) and a macro target on a joint (radians):
    each loader takes the bound of the signal the document's controller measures."""
    from ipmc_control.experiment_file import load_goal
    from ipmc_control.signals import check_reference
    from ipmc_control.studies.sweep import load_sweep
    from ipmc_control.tuning_file import load_tune
    assert check_reference(Reference('step', 0.2), 'joint_angle').amplitude_m == 0.2
    with pytest.raises(ConfigError, match=r"'reference.levels_m\[1\]' must be in \[-0.05, 0.05\] "
                       r"m for a loop on the displacement \(no IPMC cantilever moves 5 cm\)"):
        check_reference(Reference('levels', levels_m=(0.01, 0.2)), 'displacement')

    def document(signal, **sections):
        return {'controller': {'ros__parameters': {'measured_signal': signal}},
                **{k: {'ros__parameters': v} for k, v in sections.items()}}
    joint = document('joint_angle', run_experiment={'reference': {'kind': 'step',
                                                                  'amplitude_m': 0.2}},
                     tune={'target_m': 0.2}, sweep={'targets_m': [0.01, 0.2],
                                                    'schedule_cutoff_m': 0.01})
    assert load_goal(joint).reference.amplitude_m == 0.2
    assert load_tune(joint).settings.target_m == 0.2 and load_tune(joint).settings.unit == 'rad'
    assert load_sweep(joint)[:2] == ([0.01, 0.2], 0.01)
    laser = {**joint, 'controller': {'ros__parameters': {}}}
    for load, field in ((load_goal, 'reference.amplitude_m'), (load_tune, 'target_m'),
                        (load_sweep, r'targets_m\[1\]')):
        with pytest.raises(ConfigError, match=f"'{field}' must be in [(\\[].*0.05\\] m"):
            load(laser)
    with pytest.raises(ConfigError, match=r"'target_m' must be in \[-1.5708, 1.5708\] rad"):
        load_tune(document('joint_angle', tune={'target_m': 2.0}))
