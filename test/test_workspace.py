"""The built workspace: interfaces import, and run.sh starts installed tools like ros2 run."""
import json
import os
import pathlib
import subprocess

REPO = pathlib.Path(__file__).resolve().parents[1]


def test_actuator_state_message_has_si_fields():
    from ipmc_interfaces.msg import ActuatorState
    msg = ActuatorState(applied_voltage=1.5, current=0.01, displacement=1e-3,
                        tip_angle=0.1, force=1e-3)
    assert ActuatorState.get_fields_and_field_types() == {
        'header': 'std_msgs/Header', 'sequence': 'uint64', 'applied_voltage': 'double',
        'current': 'double',
        'displacement': 'double', 'tip_angle': 'double', 'force': 'double',
        'joint_angle': 'double'}
    assert msg.applied_voltage == 1.5


def test_run_sh_runs_installed_simulate(tmp_path):
    out = tmp_path / 'out'
    done = subprocess.run(
        [str(REPO / 'ros2_ws' / 'run.sh'), 'ipmc_sim', 'simulate',
         '--config', str(REPO / 'config' / 'simulate_sine_0p1hz.yaml'), '--out', str(out)],
        capture_output=True, text=True, timeout=300, env=dict(os.environ, MPLBACKEND='Agg'))
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['samples'] == 60000
    assert 0 < abs(summary['peak_tip_displacement_m']) < 0.019   # within the beam length


def test_run_sh_rejects_unknown_executable():
    done = subprocess.run([str(REPO / 'ros2_ws' / 'run.sh'), 'ipmc_sim', 'nope'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode != 0
    assert "no executable 'nope' in package 'ipmc_sim'" in done.stderr
