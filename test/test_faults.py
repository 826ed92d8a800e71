"""Faults on the rig's node graph, as real processes: a signal to rig.sh, a server that dies
under its client, a recorder that dies under the runner. Each must end at 0 V, say what
happened, and keep what was recorded."""
import json
import os
import signal
import subprocess
import threading
import time

from graph import REPO, RUN, Graph, experiment_config, send_stairs_goal
import pytest
import rclpy

from ipmc_common.ros.node import destroy_with_waitables
from ipmc_common.ros.qos import SAMPLE_QOS


class Commands:
    """Every voltage command on the graph, with the time it arrived, spun in a thread."""

    def __init__(self, name):
        from ipmc_interfaces.msg import VoltageCommand
        rclpy.init()
        self.node = rclpy.create_node(name)
        self.seen = []
        self.node.create_subscription(VoltageCommand, 'voltage_command',
                                      lambda m: self.seen.append((time.monotonic(),
                                                                  m.voltage)), SAMPLE_QOS)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.spin)
        self.thread.start()

    def spin(self):
        while not self.stop.is_set():
            rclpy.spin_once(self.node, timeout_sec=0.02)

    def close(self):
        self.stop.set()
        self.thread.join()
        destroy_with_waitables(self.node)
        rclpy.try_shutdown()

    def zero_after(self, t0):
        return zero_after(self.seen, t0)


def zero_after(seen, t0):
    """Time of the 0 V command after which no other voltage came, if it came after t0;
    `seen`: (arrival time, volts) of every command."""
    last_nonzero = max((t for t, v in seen if v != 0.0), default=None)
    zeros = [t for t, v in seen if v == 0.0 and t >= t0
             and (last_nonzero is None or t > last_nonzero)]
    return zeros[0] if zeros else None


def _log_tail(tmp_path, node, lines=8):
    """The last lines of a node's log in the graph's folder (for a failure's message)."""
    path = tmp_path / 'logs' / f'{node}.log'
    return '\n'.join(path.read_text().splitlines()[-lines:]) if path.exists() else ''


def lines_until(proc, text, timeout_s=60):
    deadline = time.monotonic() + timeout_s
    for line in proc.stdout:
        if text in line or time.monotonic() > deadline:
            return line
    return ''


@pytest.fixture
def sigint_heard():
    """rig.sh started as from a terminal: a suite run in the background without job control
    ignores SIGINT, every child inherits that, and bash cannot trap a signal ignored at its
    start. A handler in this process is reset to the default in the child at exec."""
    kept = signal.getsignal(signal.SIGINT)
    if kept == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, kept)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_to_rig_sh_alone_cancels_the_experiment(tmp_path, sig, sigint_heard):
    config = experiment_config(tmp_path, run_experiment={'duration_s': 600.0})
    rig = subprocess.Popen([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out')],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=REPO,
                           start_new_session=True)
    assert '  sample ' in lines_until(rig, '  sample ')
    rig.send_signal(sig)                        # its own PID only, as kill or timeout does
    output = rig.communicate(timeout=60)[0]
    assert rig.returncode != 0, f'rig.sh said:\n{output}'
    result_file = tmp_path / 'out' / 'result.json'
    assert result_file.exists(), f'no result.json; rig.sh said:\n{output}'
    result = json.loads(result_file.read_text())
    assert 'canceled' in result['message'] and not result['success']
    assert 0 < result['samples_recorded'] < 6000
    time.sleep(0.5)
    left = subprocess.run(['pgrep', '-f', str(config)], capture_output=True, text=True).stdout
    assert left.strip() == '', f'processes left running: {left}'


def test_run_experiment_notices_a_killed_runner(tmp_path):
    config = experiment_config(tmp_path, run_experiment={'duration_s': 600.0})
    with Graph(config, tmp_path) as graph:
        commands = Commands('killed_runner_test')
        try:
            client = subprocess.Popen([RUN, 'ipmc_control', 'run_experiment', '--config',
                                       str(config), '--out', str(tmp_path / 'out')],
                                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                      text=True, cwd=REPO, start_new_session=True)
            assert '  sample ' in lines_until(client, '  sample ')
            killed_at = time.monotonic()
            os.killpg(graph.procs['experiment_runner'].pid, signal.SIGKILL)
            output = client.communicate(timeout=30)[0]
            noticed_s = time.monotonic() - killed_at
            time.sleep(0.5)
        finally:
            commands.close()
    assert client.returncode == 1
    assert 'the run_experiment server vanished' in output and 'safe stop' in output
    assert noticed_s < 5.0, noticed_s
    assert commands.zero_after(killed_at) is not None      # the controller stopped: 0 V


def test_tune_notices_a_killed_supervisor(tmp_path):
    config = experiment_config(tmp_path, base='ift_tune_1p5mm.yaml',
                               tune={'iterations': 5, 'label': 'orphan'})
    with Graph(config, tmp_path, supervisor=True) as graph:
        commands = Commands('killed_supervisor_test')
        try:
            tune = subprocess.Popen([RUN, 'ipmc_control', 'tune', '--config', str(config),
                                     '--out', str(tmp_path / 'out')], stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True, cwd=REPO,
                                    start_new_session=True)
            assert 'iteration 0 normal' in lines_until(tune, 'iteration 0 normal')
            killed_at = time.monotonic()
            os.killpg(graph.procs['ift_supervisor'].pid, signal.SIGKILL)
            output = tune.communicate(timeout=30)[0]
            noticed_s = time.monotonic() - killed_at
            time.sleep(0.5)
        finally:
            commands.close()
    assert tune.returncode == 1
    assert 'the ift_supervisor/tune server vanished' in output and 'safe stop' in output
    assert noticed_s < 5.0, noticed_s
    assert commands.zero_after(killed_at) is not None


def test_a_dead_recorder_stops_the_experiment_at_once(tmp_path):
    from ipmc_interfaces.msg import VoltageCommand
    # Flushed every 0.1 s: the 300 samples before the kill (under 0.5 s in lockstep) are in
    # complete chunks that bag_recover can keep.
    config = experiment_config(tmp_path, recorder={'flush_period_s': 0.1},
                               run_experiment={'duration_s': 600.0})
    with Graph(config, tmp_path) as graph:
        rclpy.init()
        node = rclpy.create_node('dead_recorder_test')
        seen = []
        node.create_subscription(VoltageCommand, 'voltage_command',
                                 lambda m: seen.append((time.monotonic(), m.voltage)),
                                 SAMPLE_QOS)
        try:
            feedback = []
            handle = send_stairs_goal(node, 600.0, 150.0, 'recorder',
                                      lambda f: feedback.append(f.feedback.samples_done))
            done = handle.get_result_async()
            deadline = time.monotonic() + 30
            while (not feedback or feedback[-1] < 300) and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.02)
            killed_at = time.monotonic()
            os.killpg(graph.procs['recorder'].pid, signal.SIGKILL)
            while not done.done() and time.monotonic() < killed_at + 20:
                rclpy.spin_once(node, timeout_sec=0.02)
            stopped_s = time.monotonic() - killed_at
            end = time.monotonic() + 0.3
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.02)
            result = done.result().result
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
    # recorder_timeout_s (1 s) to notice, then the stop. The full suite once took 3.04 s
    # (alone and beside two busy loops 1.03-1.05 s): 1 s plus, most likely, Fast DDS's 2 s
    # lease (ros2_ws/fastdds.xml), until which the controller's and the plant's reliable
    # writers still serve the dead recorder's subscriptions. The bound allows that.
    assert stopped_s < 1.0 + 2.0 + 0.5, (stopped_s, _log_tail(tmp_path, 'experiment_runner'))
    assert not result.success and 'the recorder stopped answering' in result.message
    assert result.bag_path and f'bag_recover {result.bag_path}' in result.message
    assert 300 <= result.samples_recorded < 6000
    assert zero_after(seen, killed_at) is not None
    # What it wrote is recovered with the command it names.
    done = subprocess.run([RUN, 'ipmc_recordings', 'bag_recover', result.bag_path],
                          capture_output=True, text=True, cwd=REPO, timeout=60)
    assert done.returncode == 0, done.stderr


def test_a_second_rig_on_the_same_domain_is_refused(tmp_path):
    """Users export ROS_DOMAIN_ID: a second rig.sh on a domain where a rig graph runs must
    not start (it would take the first one's samples and goals)."""
    config = experiment_config(tmp_path, plant_sim={'time_mode': 'realtime'},
                               run_experiment={'duration_s': 60.0})
    env = dict(os.environ, ROS_DOMAIN_ID='97')
    first = subprocess.Popen([str(REPO / 'ros2_ws' / 'rig.sh'), str(config),
                              str(tmp_path / 'first')], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, cwd=REPO, env=env,
                             start_new_session=True)
    try:
        assert '  sample ' in lines_until(first, '  sample ')
        second = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config),
                                 str(tmp_path / 'second')], capture_output=True, text=True,
                                cwd=REPO, env=env, timeout=120)
        assert second.returncode == 2
        assert 'ROS domain 97 already has a rig graph' in second.stderr
        assert list((tmp_path / 'second' / 'logs').iterdir()) == []
        assert first.poll() is None                  # the first run goes on
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    result = json.loads((tmp_path / 'first' / 'result.json').read_text())
    assert 'canceled' in result['message']           # stopped by us, not by the second run


def test_the_actuator_takes_commands_of_its_own_run_only(tmp_path):
    from ipmc_interfaces.msg import ActuatorState, VoltageCommand
    config = experiment_config(tmp_path, plant_sim={'time_mode': 'realtime', 'run_id': 'ours'})
    with Graph(config, tmp_path) as graph:
        rclpy.init()
        node = rclpy.create_node('foreign_commands_test')
        applied = []
        node.create_subscription(ActuatorState, 'actuator_state',
                                 lambda m: applied.append(m.applied_voltage), SAMPLE_QOS)
        pub = node.create_publisher(VoltageCommand, 'voltage_command', SAMPLE_QOS)
        try:
            def drive(run_id, seconds=1.5):
                applied.clear()
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    pub.publish(VoltageCommand(voltage=2.0, run_id=run_id))
                    rclpy.spin_once(node, timeout_sec=0.05)
                return list(applied)
            theirs = drive('theirs')
            ours = drive('ours')
        finally:
            destroy_with_waitables(node)
            rclpy.try_shutdown()
        log = graph.log_tails()
    assert theirs and max(abs(v) for v in theirs) == 0.0
    assert ours and ours[-1] == pytest.approx(2.0)
    assert "ignoring voltage commands of run 'theirs'" in log


def test_the_drivers_clamp_counts_as_saturation(tmp_path):
    """The driver clamps at 0.5 V under a controller limited to 3 V: the clipped samples are
    saturated in the result (it read 0.0 before), and the integrator does not wind up. The
    target, 3 mm, is out of reach at 0.5 V in 10 s, so every sample is clipped (at 1 mm the
    strip got there in 3 s and the count hung on how late the driver's reports came)."""
    config = experiment_config(tmp_path, driver={'clamp_v': 0.5, 'hard_limit_v': 0.5},
                               run_experiment={'duration_s': 10.0, 'reference': {
                                   'kind': 'step', 'amplitude_m': 3.0e-3}})
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out'),
                           '--emulate'], capture_output=True, text=True, cwd=REPO, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads((tmp_path / 'out' / 'result.json').read_text())
    assert result['saturated_fraction'] > 0.5, result
    from ipmc_recordings.bags import read_experiment

    from ipmc_control.recorded_loops import read_loop_record
    record = read_loop_record(result['bag_path'])
    applied = read_experiment(result['bag_path']).topics['/actuator_state']['applied_voltage']
    assert max(abs(applied)) <= 0.5 + 1e-9
    # No windup: the output falls with the error (Kp e, 3 V at the start) while the strip
    # creeps towards 3 mm at 0.5 V; an integrator winding up over 10 s of a 1-2 mm error
    # (Ki 500: 10-20 V) would hold it at the controller's 3 V limit instead.
    assert record.output_v[-10:].mean() < record.output_v[:10].mean() - 0.5
    assert record.saturated_fraction == pytest.approx(result['saturated_fraction'], abs=0.01)


def test_a_driver_that_reports_late_is_not_read_as_a_clamp(tmp_path):
    """The emulated board reports what it applied a sample or two after the command. With
    no clamp in reach (1 mm needs about 1 V of the 3 V) no sample is saturated; read
    against the previous output alone, 96% of such a run's samples were (a changing
    output and a late report never agree)."""
    config = experiment_config(tmp_path, run_experiment={'duration_s': 10.0, 'reference': {
        'kind': 'step', 'amplitude_m': 1.0e-3}})
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(tmp_path / 'out'),
                           '--emulate'], capture_output=True, text=True, cwd=REPO, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads((tmp_path / 'out' / 'result.json').read_text())
    from ipmc_control.recorded_loops import read_loop_record
    record = read_loop_record(result['bag_path'])
    assert abs(record.output_v).max() < 2.9                     # the controller's own limit
    assert result['saturated_fraction'] < 0.05, result


def in_small_folder(folder, command, options):
    """`command` where `folder` is a tmpfs mounted with `options` (size=16k, ro)."""
    return ['unshare', '--mount', '--propagation', 'private', 'sh', '-c',
            f'mount -t tmpfs -o {options} none "$0" && exec "$@"', str(folder), *command]


@pytest.mark.parametrize('options, cause', [('size=16k', 'the disk is full'),
                                            ('ro', 'Read-only file system')])
def test_an_output_folder_that_cannot_take_the_files_is_named(tmp_path, options, cause):
    from graph import can_hide_folders
    if not can_hide_folders():
        pytest.skip('no mount namespaces here (unshare)')
    folder = tmp_path / 'disk'
    folder.mkdir()
    simulate = [RUN, 'ipmc_sim', 'simulate', '--config',
                str(REPO / 'config' / 'simulate_step_3v.yaml'), '--out', str(folder / 'out')]
    done = subprocess.run(in_small_folder(folder, simulate, options), capture_output=True,
                          text=True, cwd=REPO, timeout=120)
    assert done.returncode == 2, done.stderr
    assert f"output folder '{folder / 'out'}' cannot take the results: {cause}" in done.stderr
    assert 'Traceback' not in done.stderr


def test_an_output_path_that_is_a_file_is_named(tmp_path):
    taken = tmp_path / 'taken'
    taken.write_text('a file')
    for command in ([RUN, 'ipmc_sim', 'simulate', '--config',
                     str(REPO / 'config' / 'simulate_step_3v.yaml'), '--out', str(taken)],
                    [RUN, 'ipmc_control', 'run_experiment', '--config',
                     str(REPO / 'config' / 'pid_stairs_1mm.yaml'), '--out', str(taken),
                     '--check']):
        done = subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=120)
        assert done.returncode == 2 and f"output folder '{taken}' is a file" in done.stderr
        assert 'Traceback' not in done.stderr
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'),
                           str(REPO / 'config' / 'pid_stairs_1mm.yaml'), str(taken)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 2 and 'cannot use the output folder' in done.stderr


def test_bag_recover_refuses_junk_and_an_existing_output(tmp_path):
    junk = tmp_path / 'junk'
    junk.mkdir()
    (junk / 'junk.mcap').write_bytes(os.urandom(4096))
    done = subprocess.run([RUN, 'ipmc_recordings', 'bag_recover', str(junk)], capture_output=True,
                          text=True, cwd=REPO, timeout=60)
    assert done.returncode == 2 and 'is not an MCAP file' in done.stderr
    (tmp_path / 'junk_recovered').mkdir()
    done = subprocess.run([RUN, 'ipmc_recordings', 'bag_recover', str(junk)], capture_output=True,
                          text=True, cwd=REPO, timeout=60)
    assert done.returncode == 2 and 'exists already' in done.stderr
    assert 'Traceback' not in done.stderr
