"""The IFT supervisor on the simulated rig, as real processes over DDS: a short tuning
session end to end, its arithmetic re-done from the bags, cancel at 0 V, and a supervisor
killed mid-session that resumes at its last completed iteration."""
import json
import os
import signal
import subprocess
import time

from graph import REPO, RUN, Graph, can_hide_folders, experiment_config, without_folder
from ipmc_recordings.bags import read_experiment
import numpy as np
import pytest
import yaml

from ipmc_common.ros.node import destroy_with_waitables
from ipmc_control.ift import gauss_newton_step
from ipmc_control.pid import Gains, PidConfig

# Two iterations of 20 s experiments (5 s levels) at 1 mm: short, but the real thing.
SHORT = {'iterations': 2, 'duration_s': 20.0, 'target_m': 1e-3, 'label': 'short'}


def short_config(tmp_path, **tune):
    return experiment_config(tmp_path, base='ift_tune_1p5mm.yaml', tune={**SHORT, **tune})


@pytest.fixture(scope='module')
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('ift')
    config = short_config(tmp)
    with Graph(config, tmp, supervisor=True) as graph:
        done = graph.client('tune', '--out', str(tmp / 'out'))
        logs = graph.log_tails()
    assert done.returncode == 0, done.stdout + done.stderr + logs
    return config, done.stdout, json.loads((tmp / 'out' / 'tuning.json').read_text()), tmp


def test_a_tuning_session_runs_through_the_graph(session):
    config, stdout, result, tmp = session
    assert result['success'] and len(result['cost_j']) == 3
    assert result['cost_j'][-1] < result['cost_j'][0]
    assert result['final']['cost_j'] == result['cost_j'][-1]
    assert len(result['bag_paths']) >= 5        # normal + gradient per iteration, final
    assert stdout.count('iteration 0 normal') == 1 and 'final' in stdout
    assert (tmp / 'out' / 'tuning.png').stat().st_size > 10_000
    for bag in result['bag_paths']:
        assert read_experiment(bag).count('/controller_state') == 200


def test_the_supervisor_step_is_ift_on_the_recorded_samples(session):
    config, _, result, _ = session
    state = json.loads(open(result['state_file']).read())
    first = state['history'][0]
    normal = read_experiment(first['bags'][0]).topics['/controller_state']
    gradient = read_experiment(first['bags'][1]).topics['/controller_state']
    # The gradient experiment's reference is the normal experiment's r - y, sample by sample.
    np.testing.assert_allclose(gradient['reference'], normal['error'], rtol=0, atol=1e-15)
    np.testing.assert_allclose(normal['error'], normal['reference'] - normal['measurement'],
                               rtol=0, atol=1e-15)
    # Re-doing the step from the two bags with the controller's own settings (10 Hz, D on the
    # error through its filter) and the session's effort weight gives the gains the
    # supervisor used next.
    document = yaml.safe_load(config.read_text())
    controller = document['controller']['ros__parameters']
    lam = document['tune']['ros__parameters']['effort_weight']
    pid = PidConfig(period_s=0.1, derivative_on='error',
                    derivative_filter_s=controller['derivative_filter_s'])
    step = gauss_newton_step(Gains(1000.0, 500.0, 0.0), pid, normal['error'],
                             gradient['measurement'], effort_weight=lam,
                             u_normal=normal['output'], u_gradient=gradient['output'])
    assert step.cost_j == pytest.approx(
        np.mean(normal['error'] ** 2 + lam * normal['output'] ** 2) / 2, rel=1e-12)
    assert [result['kp'][1], result['ki'][1], result['kd'][1]] == pytest.approx(
        [step.gains.kp, step.gains.ki, step.gains.kd], rel=1e-9)
    # ... and the normal bag of iteration 1 ran with those gains.
    second = read_experiment(state['history'][1]['bags'][0]).topics['/controller_state']
    assert second['kp'][0] == pytest.approx(step.gains.kp, rel=1e-12)


@pytest.mark.skipif(not can_hide_folders(), reason='no mount namespaces here (unshare)')
def test_a_supervisor_that_cannot_see_the_bags_still_tunes(tmp_path):
    """Results travel over ROS: the supervisor and the tune CLI run where the recorder's
    folder is an empty tmpfs (a lab PC apart from the rig PC), and the session is the one
    the bags record."""
    config = short_config(tmp_path, iterations=1)
    with Graph(config, tmp_path, supervisor=True, blind=['ift_supervisor']) as graph:
        done = graph.client('tune', '--out', str(tmp_path / 'out'), blind=True)
        logs = graph.log_tails()
    assert done.returncode == 0, done.stdout + done.stderr + logs
    result = json.loads((tmp_path / 'out' / 'tuning.json').read_text())
    assert (tmp_path / 'out' / 'tuning.png').stat().st_size > 10_000
    # What the supervisor computed on is what the recorder wrote (read here, outside).
    first, final = (read_experiment(result['bag_paths'][i]).topics['/controller_state']
                    for i in (0, -1))
    lam = yaml.safe_load(config.read_text())['tune']['ros__parameters']['effort_weight']
    for k, record in ((0, first), (-1, final)):
        e2, u2 = np.mean(record['error'] ** 2), np.mean(record['output'] ** 2)
        assert result['tracking_cost_j'][k] == pytest.approx(e2 / 2, rel=1e-12)
        assert result['cost_j'][k] == pytest.approx((e2 + lam * u2) / 2, rel=1e-12)
    assert result['final']['cost_j'] == result['cost_j'][-1]
    assert final['kp'][0] == pytest.approx(result['final']['kp'], rel=1e-12)
    # ... and from where they ran the bags were not there to read.
    seen = subprocess.run(without_folder(tmp_path / 'bags', ['ls', str(tmp_path / 'bags')]),
                          capture_output=True, text=True)
    assert seen.returncode == 0 and seen.stdout == '' and any((tmp_path / 'bags').iterdir())


def test_a_measurement_derivative_controller_is_refused(tmp_path):
    config = experiment_config(tmp_path, base='ift_tune_1p5mm.yaml', tune=SHORT,
                               controller={'derivative_on': 'measurement'})
    with Graph(config, tmp_path, supervisor=True) as graph:
        done = graph.client('tune', '--out', str(tmp_path / 'out'))
    assert done.returncode == 1
    assert "'derivative_on' is 'measurement'" in done.stdout + done.stderr
    assert not (tmp_path / 'bags').exists()      # refused before any experiment


def test_cancel_leaves_zero_volts_and_the_saved_state(tmp_path):
    import threading

    import rclpy

    from ipmc_common.ros.qos import SAMPLE_QOS
    from ipmc_interfaces.msg import VoltageCommand

    config = short_config(tmp_path, iterations=5)
    with Graph(config, tmp_path, supervisor=True):
        rclpy.init()
        node = rclpy.create_node('ift_cancel_test')
        commands, times = [], []
        node.create_subscription(VoltageCommand, 'voltage_command',
                                 lambda m: (commands.append(m.voltage),
                                            times.append(time.monotonic())), SAMPLE_QOS)
        stop = threading.Event()
        spinner = threading.Thread(target=lambda: [rclpy.spin_once(node, timeout_sec=0.05)
                                                   for _ in iter(stop.is_set, True)])
        spinner.start()
        try:
            tune = subprocess.Popen([RUN, 'ipmc_control', 'tune', '--config', str(config),
                                     '--out', str(tmp_path / 'out')], stdout=subprocess.PIPE,
                                    text=True, cwd=REPO, start_new_session=True)
            for line in tune.stdout:              # into the second iteration
                if 'iteration 1 normal' in line:
                    break
            interrupted_at = time.monotonic()
            os.killpg(tune.pid, signal.SIGINT)    # Ctrl-C: the CLI cancels the goal
            rest = tune.communicate(timeout=60)[0]
            time.sleep(1.0)                       # let the last commands arrive
        finally:
            stop.set()
            spinner.join()
            destroy_with_waitables(node)
            rclpy.try_shutdown()
    state = json.loads((tmp_path / 'ift_state' / 'short.json').read_text())
    assert 'cancelled' in rest and tune.returncode == 1
    # Cancelled in iteration 1 (its gradient experiment may have finished meanwhile).
    assert state['iteration'] in (1, 2) and len(state['history']) == state['iteration']
    assert len(commands) > 400 and commands[-1] == 0.0   # the runner stopped the controller
    # Cancel passes CLI -> supervisor -> runner -> controller within a sample period or two
    # (10 Hz: 0.1 s), not at the next experiment's end.
    stopped = next(t for t, v in zip(times, commands) if t > interrupted_at and v == 0.0
                   and all(w == 0.0 for u, w in zip(times, commands) if u >= t))
    print(f'cancel: 0 V {stopped - interrupted_at:.3f} s after the Ctrl-C')
    assert stopped - interrupted_at < 0.3


def test_a_killed_supervisor_resumes_at_the_last_iteration(tmp_path):
    config = short_config(tmp_path)
    state_file = tmp_path / 'ift_state' / 'short.json'
    with Graph(config, tmp_path, supervisor=True) as graph:
        tune = subprocess.Popen([RUN, 'ipmc_control', 'tune', '--config', str(config), '--out',
                                 str(tmp_path / 'out1')], stdout=subprocess.PIPE, text=True,
                                cwd=REPO, start_new_session=True)
        deadline = time.monotonic() + 120
        while not state_file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(graph.procs['ift_supervisor'].pid, signal.SIGKILL)
        graph.procs['ift_supervisor'].wait()
        os.killpg(tune.pid, signal.SIGKILL)
        tune.wait()
        saved = json.loads(state_file.read_text())
        graph.start('ift_supervisor')
        graph.wait_for('ift_supervisor')
        done = graph.client('tune', '--out', str(tmp_path / 'out2'))
        logs = graph.log_tails()
    assert done.returncode == 0, done.stdout + done.stderr + logs
    assert saved['iteration'] >= 1
    resumed = json.loads(state_file.read_text())
    assert resumed['history'][:len(saved['history'])] == saved['history']
    assert len(resumed['history']) == 2 and resumed['final'] is not None
    assert 'resuming' in (tmp_path / 'logs' / 'ift_supervisor.log').read_text()
    # The CLI says where the session starts, and its result lists the bags of before the
    # kill too (2 iterations of normal + gradient, and the final: at least 5).
    header = done.stdout.split('tune: resuming')[1].split('\n')[0]
    assert f"iteration {saved['iteration']} from Kp" in header
    tuning = json.loads((tmp_path / 'out2' / 'tuning.json').read_text())
    assert len(tuning['bag_paths']) >= 5
    assert tuning['bag_paths'][:len(saved['bags'])] == saved['bags']


def test_online_ift_inserts_a_gradient_period_every_kth(tmp_path):
    config = short_config(tmp_path, online_every=2, online_periods=4, label='online')
    with Graph(config, tmp_path, supervisor=True) as graph:
        done = graph.client('tune', '--out', str(tmp_path / 'out'))
        logs = graph.log_tails()
    assert done.returncode == 0, done.stdout + done.stderr + logs
    online = json.loads((tmp_path / 'out' / 'tuning.json').read_text())['online']
    assert online['periods'] == ['normal', 'gradient', 'normal', 'gradient']
    costs = online['period_cost_j']
    # The deviation is J over all periods against J of the normal ones, as reported.
    normal = [c for c, k in zip(costs, online['periods']) if k == 'normal']
    assert online['deviation_percent'] == pytest.approx(
        100 * (np.mean(costs) / np.mean(normal) - 1), rel=1e-9)
    # A gradient period follows r - y1 (small), not r: against r it scores about
    # 1/2 mean(r^2) = A^2 / 4 of the stair step.
    assert 0.5 * 0.25e-6 < costs[1] < 1.5 * 0.25e-6
    assert not (tmp_path / 'ift_state' / 'online.json').exists()   # online: no state file


def test_a_bad_tune_section_stops_rig_sh_before_any_node_starts(tmp_path):
    config = short_config(tmp_path, iterations=0)
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out'),
                           '--job', 'tune'], capture_output=True, text=True, cwd=REPO,
                          timeout=120)
    assert done.returncode == 2
    assert "'iterations' must be an integer in [1, 100], got 0" in done.stderr
    assert list((tmp_path / 'out' / 'logs').iterdir()) == []     # no node was started
