"""The rig graph as real processes over DDS: tracking, complete bags, repeatability,
a killed recorder, and bad configuration stopping a node at start-up."""
import json
import os
import pathlib
import re
import signal
import subprocess
import time

from graph import REPO, RUN, Graph, experiment_config, record_stairs, send_stairs_goal, spinning
from ipmc_recordings.bags import read_experiment, recover
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest

from ipmc_common.ros.node import destroy_with_waitables

TOPICS = ('/actuator_state', '/voltage_command', '/controller_state')


def mcap_file(bag):
    return next(iter(sorted(bag.glob('*.mcap'))))


def raw_messages(bag):
    """(topic, log time, bytes) of every data message, read with the mcap library."""
    with open(mcap_file(bag), 'rb') as f:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()
                if c.topic in TOPICS]


@pytest.fixture(scope='module')
def stairs_run(tmp_path_factory):
    """One 60 s, 1 mm PID stair-step experiment (the chapter's reference) in lockstep."""
    result = record_stairs(tmp_path_factory.mktemp('stairs'))
    return result, read_experiment(result['bag_path'])


def test_pid_tracks_a_1mm_stair_step(stairs_run):
    result, data = stairs_run
    ctrl = data.topics['/controller_state']
    t = ctrl['experiment_sample'] / 10.0
    # Over the last 3 s of each 15 s level the integral action has removed the offset: at
    # +-1 mm the mean error is below 10% of the step (the rig's 48 um noise averages to 9 um
    # over 30 samples). Back at 0 the strip relaxes past it and the rig's 0.27 V dead band
    # swallows the proportional action there (Kp 1000 V/m: up to 0.27 mm of error), so the
    # integral, rising by Ki e per second, takes about 5 s per 0.1 mm to act: at most 15%.
    for start, bound in ((0.0, 1e-4), (15.0, 1.5e-4), (30.0, 1e-4), (45.0, 1.5e-4)):
        window = (t >= start + 12.0) & (t < start + 15.0)
        assert abs(np.mean(ctrl['error'][window])) < bound, start
    # J from the runner is eq. 2.15 over the recorded samples.
    assert result['cost_j'] == pytest.approx(np.sum(ctrl['error'] ** 2) / (2 * 600), rel=1e-9)


def test_bag_holds_every_sample_in_both_readers(stairs_run):
    result, data = stairs_run
    assert result['samples_recorded'] == 600
    sequences = {}
    for topic in TOPICS:
        assert data.count(topic) == 600, topic
        sequences[topic] = data.topics[topic]['sequence']
        assert np.array_equal(np.diff(sequences[topic]), np.ones(599)), topic
    assert np.array_equal(sequences['/actuator_state'], sequences['/controller_state'])
    assert 'git_revision' in data.metadata and 'seed: 1' in data.metadata
    # The mcap library with the ROS 2 decoder reads the same messages from the embedded
    # ros2msg schemas.
    with open(mcap_file(pathlib.Path(result['bag_path'])), 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        schemas = {c.topic: s for s, c in
                   ((reader.get_summary().schemas[c.schema_id], c)
                    for c in reader.get_summary().channels.values())}
        decoded = [(c.topic, msg) for _, c, _, msg in reader.iter_decoded_messages()
                   if c.topic in TOPICS]
    assert {t: schemas[t].encoding for t in TOPICS} == {t: 'ros2msg' for t in TOPICS}
    states = [m for t, m in decoded if t == '/actuator_state']
    assert len(states) == 600
    assert np.allclose([m.displacement for m in states],
                       data.topics['/actuator_state']['displacement'])


def test_same_seed_gives_identical_data(tmp_path):
    config = experiment_config(tmp_path, run_experiment={'duration_s': 10.0})
    runs = []
    for name in ('a', 'b'):
        with Graph(config, tmp_path / name) as graph:
            done = graph.run_experiment(tmp_path / name / 'out')
        assert done.returncode == 0, done.stdout + done.stderr
        bag = json.loads((tmp_path / name / 'out' / 'result.json').read_text())['bag_path']
        runs.append(raw_messages(pathlib.Path(bag)))
    assert len(runs[0]) == 3 * 100
    key = lambda m: (m[0], m[1])  # noqa: E731  (topic, time): arrival order may differ
    assert sorted(runs[0], key=key) == sorted(runs[1], key=key)


def test_killed_recorder_leaves_a_recoverable_bag(tmp_path):
    config = experiment_config(tmp_path, recorder={'flush_period_s': 0.1},
                               run_experiment={'duration_s': 600.0})
    with Graph(config, tmp_path) as graph:
        client = subprocess.Popen([RUN, 'ipmc_control', 'run_experiment', '--config',
                                   str(config), '--out', str(tmp_path / 'out')],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  cwd=REPO, start_new_session=True)
        try:
            deadline = time.monotonic() + 60
            bags = tmp_path / 'bags'
            while time.monotonic() < deadline:
                files = list(bags.glob('*/*.mcap')) if bags.exists() else []
                if files and files[0].stat().st_size > 50_000:
                    break
                time.sleep(0.05)
            else:
                pytest.fail('the recorder wrote nothing\n' + graph.log_tails())
            os.killpg(graph.procs['recorder'].pid, signal.SIGKILL)
            graph.procs['recorder'].wait()
        finally:
            os.killpg(client.pid, signal.SIGKILL)   # the client's fate is not under test
            client.wait(20)
    damaged = files[0].parent
    assert not (damaged / 'metadata.yaml').exists()
    with pytest.raises(Exception, match='bag_recover'):
        read_experiment(damaged)
    counts = recover(damaged, tmp_path / 'recovered')
    data = read_experiment(tmp_path / 'recovered')
    n = data.count('/actuator_state')
    assert 0 < n == counts['/actuator_state'] < 6000
    seq = data.topics['/actuator_state']['sequence']
    assert np.array_equal(np.sort(seq), np.arange(seq.min(), seq.min() + n))


@pytest.mark.parametrize('node, package, key, value, message', [
    ('plant_sim', 'ipmc_sim', 'laser_noise_m', -1.0, "'laser_noise_m' must be in"),
    ('plant_sim', 'ipmc_sim', 'lazer_position_m', 0.02, 'unknown parameter.*lazer_position_m'),
    ('plant_sim', 'ipmc_sim', 'time_mode', 'fast', "'time_mode' must be one of"),
    ('plant_sim', 'ipmc_sim', 'sample_rate_hz', 'ten', "sample_rate_hz"),
    ('plant_sim', 'ipmc_sim', 'parameters_file', 'no/such.yaml',
     "cannot read parameter file 'no/such.yaml'"),
    ('plant_sim', 'ipmc_sim', 'device', 'stepper', "'device' must be one of cantilever"),
    # The base file's strip and laser are no settings of the first-order device.
    ('plant_sim', 'ipmc_sim', 'device', 'first_order_delay',
     'unknown parameter.*laser_position_m'),
    ('controller', 'ipmc_control', 'kp', -5.0, "'kp' must be in"),
    ('controller', 'ipmc_control', 'anti_windup', 'off', "'anti_windup' must be one of"),
])
def test_bad_parameter_stops_node_at_startup(tmp_path, node, package, key, value, message):
    config = experiment_config(tmp_path, **{node: {key: value}})
    done = subprocess.run([RUN, package, node, '--ros-args', '--params-file', str(config)],
                          capture_output=True, text=True, cwd=REPO, timeout=60)
    assert done.returncode != 0
    assert re.search(message, done.stderr + done.stdout), done.stderr


def test_cancel_stops_the_experiment_at_zero_volts(tmp_path):
    import rclpy

    from ipmc_common.ros.qos import SAMPLE_QOS
    from ipmc_interfaces.msg import VoltageCommand

    config = experiment_config(tmp_path, run_experiment={'duration_s': 600.0})
    with Graph(config, tmp_path):
        rclpy.init()
        node = rclpy.create_node('cancel_test')
        try:
            commands = []
            node.create_subscription(VoltageCommand, 'voltage_command', commands.append,
                                     SAMPLE_QOS)
            feedback = []
            handle = send_stairs_goal(node, 600.0, 150.0, 'cancel', feedback.append)
            deadline = time.monotonic() + 30
            while len(feedback) < 50 and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            assert len(feedback) >= 50
            cancel = handle.cancel_goal_async()
            rclpy.spin_until_future_complete(node, cancel, timeout_sec=20)
            done = handle.get_result_async()
            rclpy.spin_until_future_complete(node, done, timeout_sec=30)
            end = time.monotonic() + 1.0
            while time.monotonic() < end:          # let the last commands arrive
                rclpy.spin_once(node, timeout_sec=0.05)
            result = done.result()
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
    assert result.status == 5                      # GoalStatus.STATUS_CANCELED
    assert 0 < result.result.samples_recorded < 6000
    assert commands[-1].voltage == 0.0             # the controller's stop: 0 V
    data = read_experiment(result.result.bag_path)  # the bag was closed, and reads
    assert data.count('/controller_state') == result.result.samples_recorded


def test_rig_script_leaves_no_process_behind_on_ctrl_c(tmp_path):
    config = experiment_config(tmp_path, run_experiment={'duration_s': 600.0})
    rig = subprocess.Popen([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out')],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=REPO,
                           start_new_session=True)
    deadline = time.monotonic() + 60
    for line in rig.stdout:
        if 'sample' in line or time.monotonic() > deadline:
            break
    os.killpg(rig.pid, signal.SIGINT)     # what Ctrl-C sends: the whole foreground group
    rig.wait(30)
    result = json.loads((tmp_path / 'out' / 'result.json').read_text())
    assert 'canceled' in result['message']
    time.sleep(0.5)
    left = subprocess.run(['pgrep', '-f', str(config)], capture_output=True, text=True).stdout
    assert left.strip() == '', f'processes left running: {left}'


def test_gain_scheduled_mode_uses_eqs_2_21_to_2_23(tmp_path):
    from ipmc_control.schedule import LogGainSchedule
    config = experiment_config(tmp_path, run_experiment={
        'duration_s': 20.0, 'mode': 'gain_scheduled',
        'reference': {'kind': 'levels', 'levels_m': [2e-3, 1e-4], 'hold_s': 10.0}})
    with Graph(config, tmp_path) as graph:
        done = graph.run_experiment(tmp_path / 'out')
    assert done.returncode == 0, done.stdout + done.stderr
    bag = json.loads((tmp_path / 'out' / 'result.json').read_text())['bag_path']
    ctrl = read_experiment(bag).topics['/controller_state']
    schedule = LogGainSchedule()
    for r, kp, ki, kd in zip(ctrl['reference'], ctrl['kp'], ctrl['ki'], ctrl['kd']):
        g = schedule.gains(r)
        assert (kp, ki, kd) == pytest.approx((g.kp, g.ki, g.kd), rel=1e-12)
    # 100 um is below the 300 um cut-off: the 300 um gains hold there.
    assert ctrl['kp'][-1] == pytest.approx(schedule.gains(3e-4).kp)


def test_rig_script_stops_at_once_on_a_bad_config(tmp_path):
    config = experiment_config(tmp_path, controller={'kp': -1.0})
    start = time.monotonic()
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out')],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 2
    assert "'kp' must be in [0, 1e+06]" in done.stderr
    assert time.monotonic() - start < 25          # not the 30 s graph timeout
    assert not (tmp_path / 'out' / 'bags').exists()   # nothing ran, nothing written
    left = subprocess.run(['pgrep', '-f', str(config)], capture_output=True, text=True).stdout
    assert left.strip() == ''


def test_gain_change_at_run_time_is_bumpless(tmp_path):
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    config = experiment_config(tmp_path)
    with Graph(config, tmp_path):
        rclpy.init()
        node = rclpy.create_node('gain_change_test')
        try:
            params = AsyncParameterClient(node, 'controller')
            assert params.wait_for_services(timeout_sec=20)
            # A long first level (1 mm for 150 s): the change lands inside it however fast
            # the lockstep graph runs; the experiment is cancelled soon after.
            progress = []
            handle = send_stairs_goal(node, 600.0, 150.0, 'gains', lambda f: progress.append(
                f.feedback.samples_done))
            done = handle.get_result_async()
            changed, cancel = None, None
            while not done.done():
                rclpy.spin_once(node, timeout_sec=0.01)
                if changed is None and progress and progress[-1] >= 155:
                    changed = params.set_parameters([Parameter('kp', value=3000.0)])
                    changed_at = progress[-1]
                if changed is not None and cancel is None and progress[-1] > changed_at + 100:
                    cancel = handle.cancel_goal_async()
            assert changed is not None, 'the experiment ended before the change was sent'
            rclpy.spin_until_future_complete(node, changed, timeout_sec=10)
            assert changed.result().results[0].successful
            refused = params.set_parameters([Parameter('kp', value=-1.0)])
            rclpy.spin_until_future_complete(node, refused, timeout_sec=10)
            assert not refused.result().results[0].successful
            assert 'kp out of range' in refused.result().results[0].reason   # rclpy's check
            bag = done.result().result.bag_path
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
    ctrl = read_experiment(bag).topics['/controller_state']
    k = int(np.flatnonzero(ctrl['kp'] == 3000.0)[0])
    assert 150 < k < 1500 and np.all(ctrl['kp'][k:] == 3000.0) and not ctrl['saturated'][k]
    e = ctrl['error']                                # control error r - y
    u = ctrl['output']
    # Integrator re-based at the switch: u_k = u_k-1 + Kp_new (e_k - e_k-1) + Ki T e_k-1,
    # where a bump would add (Kp_new - Kp_old) e_k (here about 1 V).
    expected = u[k - 1] + 3000.0 * (e[k] - e[k - 1]) + 500.0 * 0.1 * e[k - 1]
    assert u[k] == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # The bump hypothesis differs from the one checked by 2000 e_k; the test tells them apart
    # as long as that is far beyond the tolerance above (e_k is set by when the change lands).
    assert abs(2000.0 * e[k]) > 1e-4


def test_a_second_experiment_is_refused_while_one_runs(tmp_path):
    import rclpy
    from rclpy.action import ActionClient

    from ipmc_interfaces.action import RunExperiment

    config = experiment_config(tmp_path)
    with Graph(config, tmp_path) as graph:
        rclpy.init()
        node = rclpy.create_node('second_goal_test')
        try:
            first = send_stairs_goal(node, 600.0, 150.0, 'first', lambda f: None)
            client = ActionClient(node, RunExperiment, 'run_experiment')
            # A goal sent by a client that has not yet matched the server can be lost on
            # the wire (seen once in a full run: no answer in 20 s): match first.
            assert client.wait_for_server(timeout_sec=20), 'no run_experiment server'
            second = client.send_goal_async(RunExperiment.Goal(
                duration_s=1.0, sample_rate_hz=10.0, mode='pid', kp=1.0, label='second'))
            rclpy.spin_until_future_complete(node, second, timeout_sec=20)
            assert second.done(), 'the second goal got no answer in 20 s'
            refused = not second.result().accepted
            cancel = first.cancel_goal_async()
            rclpy.spin_until_future_complete(node, cancel, timeout_sec=20)
            done = first.get_result_async()
            rclpy.spin_until_future_complete(node, done, timeout_sec=30)
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
        logs = graph.log_tails()
    assert refused
    first_result = done.result()
    # The first ran on until cancelled (5 = CANCELED); anything else says why in its message.
    assert first_result.status == 5, f'{first_result.result.message}\n{logs}'


def test_the_recorder_answers_a_repeated_start_as_the_first(tmp_path):
    # A start whose answer was lost is sent again (the runner does: call_service attempts);
    # the same request gets the same answer, not a refusal, and opens nothing new. Another
    # request while one records is refused, and the first bag closes whole.
    import rclpy

    from ipmc_interfaces.srv import StartRecording, StopRecording

    with Graph(experiment_config(tmp_path), tmp_path):
        rclpy.init()
        node = rclpy.create_node('repeated_start_test')
        try:
            start = node.create_client(StartRecording, 'recorder/start')
            stop = node.create_client(StopRecording, 'recorder/stop')
            assert start.wait_for_service(timeout_sec=20) and stop.wait_for_service(
                timeout_sec=20)

            def call(client, request):
                future = client.call_async(request)
                rclpy.spin_until_future_complete(node, future, timeout_sec=20)
                return future.result()
            request = StartRecording.Request(bag_path=str(tmp_path / 'bags' / 'once'),
                                             metadata_yaml='label: once', first_sequence=7,
                                             samples=50)
            first, again = call(start, request), call(start, request)
            other = call(start, StartRecording.Request(
                bag_path=str(tmp_path / 'bags' / 'other'), metadata_yaml='label: once',
                first_sequence=7, samples=50))
            closed = call(stop, StopRecording.Request(force=True))
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
    assert first.accepted and again.accepted and again.message == first.message
    assert not other.accepted and other.message == f'already recording {first.message}'
    assert closed.closed and closed.bag_path == first.message
    assert sorted(p.name for p in (tmp_path / 'bags').iterdir()) == ['once']


def test_rig_script_loads_a_fitted_schedule_for_the_controller(tmp_path):
    import yaml

    from ipmc_control.schedule import LogGainSchedule

    schedule_file = REPO / 'config' / 'schedule_simulated_rig.yaml'
    config = experiment_config(tmp_path, run_experiment={
        'mode': 'gain_scheduled', 'duration_s': 20.0,
        'reference': {'kind': 'stairs', 'amplitude_m': 1.0e-3, 'hold_s': 5.0}})
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out'),
                           '--params', str(schedule_file)],
                          capture_output=True, text=True, cwd=REPO, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    bag = json.loads((tmp_path / 'out' / 'result.json').read_text())['bag_path']
    ctrl = read_experiment(bag).topics['/controller_state']
    p = yaml.safe_load(schedule_file.read_text())['controller']['ros__parameters']
    fitted = LogGainSchedule(**{k: (p[f'schedule_{k}_a'], p[f'schedule_{k}_b'])
                                for k in ('kp', 'ki', 'kd')}, cutoff_m=p['schedule_cutoff_m'])
    assert ctrl['kp'][0] == pytest.approx(fitted.gains(1e-3).kp, rel=1e-12)
    assert ctrl['kp'][0] != pytest.approx(LogGainSchedule().gains(1e-3).kp, rel=1e-3)


def test_plant_sim_reports_force_as_not_measured(stairs_run):
    _, data = stairs_run
    force = data.topics['/actuator_state']['force']
    assert force.size == 600 and np.all(np.isnan(force))      # NaN: not measured, never 0


def test_the_result_carries_the_samples_the_bag_holds(tmp_path):
    """One road for results: the runner's action result holds every recorded sample, its
    feedback follows the recorder's status topic, and both agree with the bag."""
    import rclpy

    from ipmc_common.ros.qos import STATUS_QOS
    from ipmc_control.messages import record_from_msg
    from ipmc_interfaces.msg import RecorderStatus

    config = experiment_config(tmp_path)
    with Graph(config, tmp_path):
        rclpy.init()
        node = rclpy.create_node('results_road_test')
        try:
            statuses, feedback = [], []
            node.create_subscription(RecorderStatus, 'recorder/status', statuses.append,
                                     STATUS_QOS)
            handle = send_stairs_goal(node, 20.0, 5.0, 'road',
                                      lambda f: feedback.append(f.feedback.samples_done))
            done = handle.get_result_async()
            rclpy.spin_until_future_complete(node, done, timeout_sec=60)
            # The closing status is a topic and the result a service reply: the result can
            # come first. Wait for the status, up to 5 s.
            end = time.monotonic() + 5.0
            while time.monotonic() < end and not (statuses and statuses[-1].closed):
                rclpy.spin_once(node, timeout_sec=0.05)
            result = done.result().result
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
    assert result.success and result.samples_recorded == 200
    record = record_from_msg(result.samples, result.bag_path)
    ctrl = read_experiment(result.bag_path).topics['/controller_state']
    np.testing.assert_array_equal(record.reference_m, ctrl['reference'])
    np.testing.assert_array_equal(record.measurement_m, ctrl['measurement'])
    np.testing.assert_array_equal(record.output_v, ctrl['output'])
    np.testing.assert_array_equal(record.saturated, ctrl['saturated'].astype(bool))
    np.testing.assert_allclose(record.time_s, np.arange(200) * 0.1, atol=1e-9)   # lockstep
    assert result.cost_j == pytest.approx(record.cost_j, rel=1e-12)
    ours = [s for s in statuses if s.bag_path == result.bag_path]
    assert ours and ours[-1].closed and ours[-1].complete and ours[-1].controller_states == 200
    # Feedback rises with the recorder's count. The last of it (200) is not required: the
    # runner sends it just before the result, and rclpy's action client drops the feedback
    # of a goal whose result it already has (the suite twice saw it end at 59 and 157).
    assert feedback and feedback == sorted(feedback) and 0 <= feedback[-1] <= 200
    assert ours[-1].cost_j == pytest.approx(result.cost_j, rel=1e-12)


def test_an_experiment_file_over_the_base_runs_the_rig_the_files_describe(tmp_path):
    """rig.sh gives the nodes the base file and the experiment file (rcl merges them); the
    tools merge the same chain themselves. A noise-free overlay makes the graph's run
    comparable sample by sample with the same loop in-process on the merged settings."""
    import yaml

    from ipmc_common.parameter_files import load_document, section
    from ipmc_control.closed_loop import run_loop
    from ipmc_control.pid import Gains, Pid, config_from_parameters
    from ipmc_control.reference import Reference
    from ipmc_sim.rig import rig_from_plant_section

    overlay = tmp_path / 'noise_free.yaml'
    overlay.write_text(yaml.safe_dump({
        'rig': {'ros__parameters': {'base_files': [str(REPO / 'config' / 'simulated_rig.yaml')]}},
        'plant_sim': {'ros__parameters': {'laser_noise_m': 0.0, 'laser_resolution_m': 0.0}},
        'controller': {'ros__parameters': {'kp': 1500.0}},
        'run_experiment': {'ros__parameters': {
            'reference': {'kind': 'stairs', 'amplitude_m': 1e-3, 'hold_s': 2.5},
            'duration_s': 10.0, 'kp': 1500.0, 'ki': 500.0, 'kd': 0.0}}}))
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(overlay), str(tmp_path / 'out')],
                          capture_output=True, text=True, cwd=REPO, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    bag = json.loads((tmp_path / 'out' / 'result.json').read_text())['bag_path']
    data = read_experiment(bag)
    # Both files are in the bag's metadata, base first.
    meta = yaml.safe_load(data.metadata)['config_files']
    assert list(meta) == [str(REPO / 'config' / 'simulated_rig.yaml'), str(overlay)]
    doc = load_document(overlay)
    rig = rig_from_plant_section(section(doc, 'plant_sim'))
    pid = Pid(Gains(1500.0, 500.0, 0.0), config_from_parameters(section(doc, 'controller')))
    expected = run_loop(rig, pid, Reference('stairs', 1e-3, 2.5).sample(100, 0.1))
    ctrl = data.topics['/controller_state']
    np.testing.assert_allclose(ctrl['measurement'], expected.measurement_m, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ctrl['output'], expected.output_v, rtol=0, atol=1e-12)


def test_a_broken_base_file_stops_rig_sh_before_any_node_starts(tmp_path):
    overlay = tmp_path / 'broken.yaml'
    overlay.write_text('rig:\n  ros__parameters:\n    base_files: [no_such_base.yaml]\n'
                       'run_experiment:\n  ros__parameters:\n'
                       '    reference: {kind: step, amplitude_m: 1.0e-3}\n')
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(overlay), str(tmp_path / 'out')],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 2
    assert "cannot read parameter file" in done.stderr and 'no_such_base.yaml' in done.stderr
    assert list((tmp_path / 'out' / 'logs').iterdir()) == []


def test_the_readme_pictures_the_graph_the_nodes_declare(tmp_path):
    """The README's graph is drawn from the live graph (graph_diagram), not by hand."""
    from ipmc_common.graph_diagram import replace_block

    config = experiment_config(tmp_path, base='ift_tune_1p5mm.yaml')
    readme = (REPO / 'README.md').read_text()
    copy = tmp_path / 'README.md'
    copy.write_text(replace_block(readme, '', '<!-- graph:begin -->', '<!-- graph:end -->'))
    with Graph(config, tmp_path, supervisor=True) as graph:
        done = subprocess.run([RUN, 'ipmc_common', 'graph_diagram', *graph.nodes,
                               '--update', str(copy)], capture_output=True, text=True,
                              cwd=REPO, timeout=60)
    assert done.returncode == 0, done.stderr
    assert copy.read_text() == readme, ('the graph changed: redraw the README\'s picture with '
                                        'graph_diagram ... --update README.md')


@pytest.mark.parametrize('section, values, named', [
    ('drivr', {'hard_limit_v': 0.5}, "section 'drivr' belongs to no node"),
    ('controler', {'kp': 100.0}, "did you mean 'controller'"),
])
def test_a_misspelt_section_stops_rig_sh_before_any_node_starts(tmp_path, section, values,
                                                                named):
    """rcl ignores a section no node is named after: the driver would run on its defaults
    (1.1 V reached the strip against an intended 0.5 V limit). rig.sh refuses the file."""
    config = experiment_config(tmp_path, **{section: values})
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out'),
                           '--emulate'], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 2
    assert named in done.stderr
    assert list((tmp_path / 'out' / 'logs').iterdir()) == []     # no node, no emulator


def test_plant_sim_in_real_time_goes_to_zero_volts_when_commands_stop(tmp_path):
    """As a board's own watchdog: the controller is SIGKILLed mid-experiment while the
    plant holds a voltage; within command_timeout_s (0.25 s) plus a period it applies 0 V."""
    import rclpy

    from ipmc_common.ros.qos import SAMPLE_QOS
    from ipmc_interfaces.msg import ActuatorState

    config = experiment_config(tmp_path, plant_sim={'time_mode': 'realtime'},
                               run_experiment={'duration_s': 60.0})
    with Graph(config, tmp_path) as graph:
        rclpy.init()
        node = rclpy.create_node('command_timeout_test')
        try:
            seen = []
            node.create_subscription(ActuatorState, 'actuator_state',
                                     lambda m: seen.append((time.monotonic(),
                                                            m.applied_voltage)), SAMPLE_QOS)
            send_stairs_goal(node, 60.0, 15.0, 'timeout', lambda f: None)
            end = time.monotonic() + 3.0
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.02)
            assert seen and seen[-1][1] != 0.0          # driving the strip
            killed_at = time.monotonic()
            os.killpg(graph.procs['controller'].pid, signal.SIGKILL)
            end = time.monotonic() + 1.5
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.02)
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
    after = [(t, v) for t, v in seen if t > killed_at]
    zero = next(t for t, v in after if v == 0.0)
    assert zero - killed_at < 0.25 + 0.1 + 0.15      # timeout + a period + delivery
    assert all(v == 0.0 for t, v in after if t > zero)


def test_rig_sh_runs_the_device_plant_sim_names(tmp_path):
    """`device: first_order_delay` through rig.sh (its run check, plant_sim, the loop, the
    bag): every recorded reading is the first-order step of the voltage held before it,
    y_k+1 = a y_k + (1 - a) G v_k+1 (v_k+1 held over [t_k, t_k+1), reported at k + 1) with
    a = exp(-T / tau), noise and quantisation off."""
    import yaml

    from ipmc_common.parameter_files import load_document
    doc = load_document(REPO / 'config' / 'pid_stairs_1mm.yaml')
    doc['plant_sim'] = {'ros__parameters': {
        'device': 'first_order_delay', 'gain_m_per_v': 1e-3, 'time_constant_s': 0.5,
        'laser_resolution_m': 0.0, 'sample_rate_hz': 10.0, 'time_mode': 'lockstep'}}
    doc['run_experiment']['ros__parameters'].update(
        {'duration_s': 10.0, 'reference': {'kind': 'step', 'amplitude_m': 5e-4}})
    config = tmp_path / 'first_order.yaml'
    config.write_text(yaml.safe_dump(doc))
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out')],
                          capture_output=True, text=True, cwd=REPO, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads((tmp_path / 'out' / 'result.json').read_text())
    state = read_experiment(result['bag_path']).topics['/actuator_state']
    order = np.argsort(state['sequence'])
    y, v = state['displacement'][order], state['applied_voltage'][order]
    # The loop drove it (0.5 V at the first sample, Kp times the error) toward 0.5 mm.
    assert y.size == 100 and np.ptp(v) > 0.3 and y[-1] > 0.9 * 5e-4
    a = np.exp(-0.1 / 0.5)
    # A sample reports the voltage held over the period before it.
    np.testing.assert_allclose(y[1:], a * y[:-1] + (1 - a) * 1e-3 * v[1:], rtol=0,
                               atol=1e-12)


def test_the_loop_closes_on_the_rotary_joints_angle(tmp_path):
    """`device: rotary_joint` over the simulated rig's base file, the controller on
    `measured_signal: joint_angle` with a 0.05 rad step: every sample's measurement is the
    joint's angle in the bag, the loop drives the joint toward the target, within its stops,
    the strip pushing the slot with more than the friction; the plot says radians."""
    config = experiment_config(tmp_path, plant_sim={'device': 'rotary_joint'},
                               controller={'measured_signal': 'joint_angle'},
                               run_experiment={'duration_s': 15.0, 'kp': 20.0, 'ki': 10.0,
                                               'reference': {'kind': 'step',
                                                             'amplitude_m': 0.05}})
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out')],
                          capture_output=True, text=True, cwd=REPO, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'urad, J so far' in done.stdout and 'rad^2' in done.stdout
    result = json.loads((tmp_path / 'out' / 'result.json').read_text())
    topics = read_experiment(result['bag_path']).topics
    state, control = topics['/actuator_state'], topics['/controller_state']
    angle = dict(zip(state['sequence'], state['joint_angle']))
    assert all(m == angle[k] for k, m in zip(control['sequence'], control['measurement']))
    push = state['force']
    assert np.isfinite(state['joint_angle']).all() and np.isfinite(push).all()
    assert 0.0 <= state['joint_angle'].min() and 0.025 < state['joint_angle'].max() < 0.698
    assert push.max() > 0.084 * 9.80665e-3 * 0.9
    # Its recording is a joint's, which calibrate refuses as a free strip.
    from ipmc_recordings.bag_recording import read_bag_recording
    assert read_bag_recording(result['bag_path']).info.condition == 'joint'


def test_the_four_strip_stepper_runs_through_the_graph_as_in_process(tmp_path):
    """rig.sh --job run_stepper on the four-strip motor (two steps of each pair): every
    step made, the bag holding every strip's state and command per sample, readable by the
    bag reader, and the shaft's angle the in-process dry run's at every sample."""
    import yaml

    from ipmc_common.parameter_files import load_document
    from ipmc_control.run_check import stepper_program

    config = tmp_path / 'stepper.yaml'
    document = yaml.safe_load((REPO / 'config' / 'stepper_motor_4.yaml').read_text())
    document['stepper_sequencer']['ros__parameters']['steps'] = 4
    config.write_text(yaml.safe_dump(document))
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out'),
                           '--job', 'run_stepper'], capture_output=True, text=True, cwd=REPO,
                          timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads((tmp_path / 'out' / 'result.json').read_text())
    assert result['steps_made'] == result['steps_planned'] == 4
    assert [s['strip'] for s in result['steps']] == [0, 1, 3, 2]
    topics = read_experiment(result['bag_path']).topics
    state, command = topics['/device_state'], topics['/device_command']
    rows = len(state['sequence'])
    assert state['applied_voltage'].shape == state['displacement'].shape == (rows, 4)
    assert list(state['sequence']) == list(command['sequence'])
    assert list(command['experiment_sample']) == list(range(rows))   # one per state answered
    assert np.array_equal(np.diff(state['sequence']), np.ones(len(state['sequence']) - 1))
    # The strips held what the sequencer sent (no dead band on the commanded levels).
    assert np.array_equal(command['voltages'][:-1], state['applied_voltage'][1:])
    # The graph advanced the motor sample by sample; the dry run ran it all at once.
    _, dry = stepper_program(load_document(config))
    first = state['sequence'][0]
    graph_angles = dict(zip(state['sequence'] - first, state['angle']))
    for k, angle in enumerate(dry.angles_rad[:len(graph_angles)]):
        assert graph_angles[k] == pytest.approx(angle, abs=1e-9)
    assert (tmp_path / 'out' / 'stepper.png').stat().st_size > 0
    # The run is an experiment like any other: indexed, analysed, exported (ipmc-csv-2)
    # with the numbers the bag holds.
    from ipmc_recordings.bag_recording import device_recording_of
    from ipmc_recordings.csv_format import read_device_csv
    bag = result['bag_path']
    index = subprocess.run([RUN, 'ipmc_control', 'index', str(tmp_path / 'out')],
                           capture_output=True, text=True, cwd=REPO, timeout=60)
    assert index.returncode == 0, index.stderr
    row = json.loads((tmp_path / 'out' / 'index.json').read_text())['experiments'][0]
    assert (row['condition'], row['mode'], row['samples']) == ('stepper', 'stepper', rows)
    analyze = subprocess.run([RUN, 'ipmc_control', 'analyze', bag, '--out',
                              str(tmp_path / 'analysis')], capture_output=True, text=True,
                             cwd=REPO, timeout=60)
    assert analyze.returncode == 0, analyze.stderr
    runs = json.loads((tmp_path / 'analysis' / 'analysis.json').read_text())['stepper_runs']
    assert runs[0]['steps_made'] == 4 and '4 of 4 steps made' in (
        tmp_path / 'analysis' / 'analysis.md').read_text()
    export = subprocess.run([RUN, 'ipmc_recordings', 'export_csv', bag, '--out',
                             str(tmp_path / 'motor')], capture_output=True, text=True,
                            cwd=REPO, timeout=60)
    assert export.returncode == 0, export.stderr
    exported, _ = read_device_csv(tmp_path / 'motor')
    held = device_recording_of(read_experiment(bag), bag)
    assert np.array_equal(exported.displacement_m, held.displacement_m, equal_nan=True)
    assert np.array_equal(exported.angle_rad, state['angle'])
    # And replayed: the bag's device states to a live subscriber, as recorded.
    import rclpy

    from ipmc_common.ros.qos import SAMPLE_QOS
    from ipmc_interfaces.msg import DeviceState
    rclpy.init()
    try:
        node = rclpy.create_node('stepper_replay_listener')
        got = []
        node.create_subscription(DeviceState, '/device_state', got.append, SAMPLE_QOS)
        with spinning(node):
            replay = subprocess.run([RUN, 'ipmc_recordings', 'replay', '--ros-args', '-p',
                                     f'bag:={bag}', '-p', 'speed:=100.0', '-p',
                                     "topics:=['/device_state']", '-p',
                                     'wait_for_subscribers:=1'],
                                    capture_output=True, text=True, cwd=REPO, timeout=60)
        destroy_with_waitables(node)
    finally:
        rclpy.shutdown()
    assert replay.returncode == 0, replay.stdout + replay.stderr
    assert [m.sequence for m in got] == list(state['sequence'])
    assert np.array_equal([m.angle for m in got], state['angle'])
    assert np.array_equal(np.array([m.displacement for m in got]), state['displacement'],
                          equal_nan=True)


def test_the_stepper_runs_on_the_driver_of_an_emulated_board_of_four_channels(tmp_path):
    """rig.sh --emulate --job run_stepper: the lifecycle driver with `channels: 4` drives a
    board of four channels (the device emulator running the motor in real time, 100 Hz
    inside) through the one-line protocol; a short program (15 mm strips, 4 s steps, two
    steps) is made, and the bag holds every channel per sample with the board's encoder."""
    import yaml

    document = yaml.safe_load((REPO / 'config' / 'stepper_motor_4.yaml').read_text())
    document['plant_sim']['ros__parameters'].update(length_total_m=0.015,
                                                    laser_position_m=0.006)
    document['stepper_sequencer']['ros__parameters'].update(steps=2, step_time_s=4.0,
                                                            settle_s=1.0)
    config = tmp_path / 'stepper.yaml'
    config.write_text(yaml.safe_dump(document))
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out'),
                           '--emulate', '--job', 'run_stepper'], capture_output=True, text=True,
                          cwd=REPO, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads((tmp_path / 'out' / 'result.json').read_text())
    assert result['steps_made'] == 2 and [s['strip'] for s in result['steps']] == [0, 1]
    state = read_experiment(result['bag_path']).topics['/device_state']
    assert state['applied_voltage'].shape[1] == 4
    assert np.isnan(state['force']).all()               # the board has no force cells
    assert np.isfinite(state['angle']).all() and state['angle'][-1] > np.radians(85.0)
    # rig.sh's SIGTERM lands under a running tick: the driver stops without a traceback
    # (rcl may still say that a last log line could not reach /rosout).
    log = (tmp_path / 'out' / 'logs' / 'driver.log').read_text()
    assert 'Traceback' not in log and 'RCLError' not in log
