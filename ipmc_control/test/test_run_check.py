"""The run check: every section and key of a run's files belongs to a node or job."""
import pathlib

import pytest

from ipmc_common.errors import ConfigError
from ipmc_common.parameter_files import load_document
from ipmc_control.run_check import check_run

REPO = pathlib.Path(__file__).resolve().parents[2]
RIG_FILES = ['pid_stairs_1mm.yaml', 'ift_tune_1p5mm.yaml', 'ift_sweep.yaml', 'gs_vs_pid.yaml',
             'rig_study.yaml', 'rig_study_seeds.yaml', 'simulated_rig.yaml',
             'schedule_simulated_rig.yaml', 'rotary_joint_step_1mm.yaml',
             'rotary_joint_hold_0p02rad.yaml', 'rotary_joint_sweep.yaml']


@pytest.mark.parametrize('name', RIG_FILES)
def test_the_shipped_rig_files_pass(name, monkeypatch):
    monkeypatch.chdir(REPO)               # relative paths in them are the repo's
    check_run(load_document(REPO / 'config' / name))


def pid_stairs():
    return load_document(REPO / 'config' / 'pid_stairs_1mm.yaml')


@pytest.mark.parametrize('change, message', [
    (lambda d: d.update(drivr={'ros__parameters': {'hard_limit_v': 0.5}}),
     r"section 'drivr' belongs to no node or job.*did you mean 'driver'\?"),
    (lambda d: d.update(controler={'ros__parameters': {'kp': 1.0}}),
     r"section 'controler'.*did you mean 'controller'\?"),
    (lambda d: d['driver']['ros__parameters'].update(hard_limt_v=0.5),
     r"section 'driver': unknown driver setting\(s\): hard_limt_v"),
    (lambda d: d['driver']['ros__parameters'].update(hard_limit_v=50.0),
     r"section 'driver': 'hard_limit_v' must be in \[0.01, 10\] V, got 50.0"),
    (lambda d: d['controller']['ros__parameters'].update(anti_windup='off'),
     r"section 'controller': 'anti_windup' must be one of clamping, back_calculation, none"),
    (lambda d: d['plant_sim']['ros__parameters'].update(time_mode='fast'),
     r"section 'plant_sim': 'time_mode' must be one of realtime, lockstep"),
    (lambda d: d['experiment_runner']['ros__parameters'].update(config_files='a.yaml'),
     r"'config_files' must be a list of strings"),
    (lambda d: d['run_experiment']['ros__parameters'].update(durration_s=1.0),
     r"section 'run_experiment': unknown key\(s\) in 'run_experiment': durration_s"),
])
def test_a_stray_section_or_key_is_named(change, message):
    doc = pid_stairs()
    change(doc)
    with pytest.raises(ConfigError, match=message):
        check_run(doc, 'run_experiment')


def on_the_joint(plant=None, **reference):
    doc = pid_stairs()
    doc['plant_sim']['ros__parameters'].update({'device': 'rotary_joint'} if plant is None
                                               else plant)
    doc['controller']['ros__parameters']['measured_signal'] = 'joint_angle'
    doc['run_experiment']['ros__parameters']['reference'] = {'kind': 'step', **reference}
    return doc


def test_a_loop_on_the_joints_angle_is_checked_against_the_joint():
    # 0.5 rad: within the 40 degrees (a unit error on the laser, signals.py).
    check_run(on_the_joint(amplitude_m=0.5), 'run_experiment')
    with pytest.raises(ConfigError, match=r"'reference' reaches 0.8 rad, beyond the joint's "
                                          r"end stops at \+-0.698132 rad"):
        check_run(on_the_joint(amplitude_m=0.8), 'run_experiment')
    with pytest.raises(ConfigError, match=r"'reference' reaches 0.03 rad, beyond the joint's "
                                          r"end stops at \+-0.02 rad \(plant_sim "
                                          r"'joint_limit_rad'\)"):
        check_run(on_the_joint({'device': 'rotary_joint', 'joint_limit_rad': 0.02},
                               amplitude_m=-0.03), 'run_experiment')
    with pytest.raises(ConfigError, match="'measured_signal' joint_angle needs a device with "
                                          "a joint.*got 'cantilever'"):
        check_run(on_the_joint({}, amplitude_m=0.01), 'run_experiment')


def test_a_tuning_and_a_sweep_on_the_joint_stay_within_its_stops(monkeypatch):
    monkeypatch.chdir(REPO)
    doc = load_document(REPO / 'config' / 'rotary_joint_sweep.yaml')
    doc['plant_sim']['ros__parameters']['joint_limit_rad'] = 0.04
    with pytest.raises(ConfigError, match=r"section 'sweep': 'targets_m' reaches 0.05 rad, "
                                          r"beyond the joint's end stops at \+-0.04 rad"):
        check_run(doc, 'sweep')
    doc['tune']['ros__parameters']['target_m'] = 0.045
    with pytest.raises(ConfigError, match=r"section 'tune': the normal experiment's "
                                          r"reference reaches 0.045 rad"):
        check_run(doc, 'tune')


def test_the_runs_job_needs_its_section():
    with pytest.raises(ConfigError, match="section 'tune': needs a 'tune: ros__parameters:'"):
        check_run(pid_stairs(), 'tune')
