"""Fault drill: every fault issue 9 names (and those that passed before), each on a fresh
rig graph in real time, against the device emulator or the simulated rig.

Per fault: the time from the fault to 0 V at the strip (the emulator's board trace, or
plant_sim's reported applied voltage), whether anything was lost (samples actuated but not
in any bag), and whether it survived: 0 V within its goal and nothing unaccounted, or the
bad input refused before any voltage. Goals: 0.5 s (5 periods at 10 Hz) for a fault in the
path to the board (driver, controller, commands, cancel, signals); 5 s for a dead
orchestrating server (runner, supervisor), noticed by DDS liveliness; 1.5 s for a dead
recorder (the runner's recorder_timeout_s of 1 s, then the stop).
Last line: faults=<n> survived=<m> worst_time_to_0V_s=<t> (the worst over the board path).

    ros2_ws/setup.sh && ros2_ws/.venv/bin/python bench/fault_drill.py    (about 4 minutes)
"""
import json
import math
import os
import pathlib
import random
import signal
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
WS = REPO / 'ros2_ws'
if 'AMENT_PREFIX_PATH' not in os.environ or 'ipmc_interfaces' not in os.environ.get(
        'AMENT_PREFIX_PATH', ''):
    # Run inside the built workspace, on a DDS domain of its own, as ros2_ws/test.sh does.
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', MPLBACKEND='Agg',
               ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', str(random.randint(100, 199))),
               FASTRTPS_DEFAULT_PROFILES_FILE=str(WS / 'fastdds.xml'),
               FASTDDS_DEFAULT_PROFILES_FILE=str(WS / 'fastdds.xml'))
    os.execvpe('bash', ['bash', '-c', f'set +u; . "{WS}/install/setup.sh"; exec "$0" "$@"',
                        sys.executable, *sys.argv], env)

sys.path.insert(0, str(REPO / 'test'))
sys.path.insert(0, str(REPO / 'bench'))
from graph import RUN, Graph, experiment_config, send_stairs_goal  # noqa: E402
from machine import Phase, require_idle  # noqa: E402
import rclpy  # noqa: E402

from ipmc_common.ros.qos import SAMPLE_QOS  # noqa: E402
from ipmc_interfaces.msg import ActuatorState, ControllerState, VoltageCommand  # noqa: E402

BOARD, SERVER, RECORDER, REFUSAL = 0.5, 5.0, 1.5, None   # goals [s]
REALTIME = {'plant_sim': {'time_mode': 'realtime'},
            'experiment_runner': {'rest_window_s': 1.0, 'rest_tolerance_m': 2e-5}}


def settled_zero(points, t0):
    """Seconds from t0 until the voltage went to 0 V for good; `points`: (time, volts) in
    time order, the first at or before t0 (the voltage then). None: not at 0 V at the end."""
    before = [(t, v) for t, v in points if t < t0]
    later = ([(t0, before[-1][1])] if before else []) + [(t, v) for t, v in points if t >= t0]
    for i, (t, v) in enumerate(later):
        if v == 0.0 and all(w == 0.0 for _, w in later[i:]):
            return t - t0
    return None


def board_trace(trace: pathlib.Path):
    """(time, volts) of every change of the emulated board's voltage at the strip."""
    return [tuple(map(float, line.split())) for line in trace.read_text().splitlines()]


class Watch:
    """What the drill sees on the graph: applied voltages and controller samples."""

    def __init__(self, name):
        self.node = rclpy.create_node(name)
        self.applied, self.samples = [], set()
        self.node.create_subscription(
            ActuatorState, 'actuator_state',
            lambda m: self.applied.append((time.monotonic(), m.applied_voltage)), SAMPLE_QOS)
        self.node.create_subscription(ControllerState, 'controller_state',
                                      lambda m: self.samples.add(m.sequence), SAMPLE_QOS)
        self.pub = self.node.create_publisher(VoltageCommand, 'voltage_command', SAMPLE_QOS)

    def spin(self, seconds, until=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end and not (until and until()):
            rclpy.spin_once(self.node, timeout_sec=0.01)

    def command(self, voltage, seconds, run_id=''):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.pub.publish(VoltageCommand(voltage=voltage, run_id=run_id))
            self.spin(0.05)

    def close(self):
        self.node.destroy_node()


def emulated(tmp, name, **changes):
    config = experiment_config(tmp, f'{name}.yaml', **{**REALTIME, **changes})
    trace = tmp / f'{name}.trace'
    return Graph(config, tmp / name, emulator_args=['--trace', str(trace)]), trace


def simulated(tmp, name, supervisor=False, base='pid_stairs_1mm.yaml', **changes):
    config = experiment_config(tmp, f'{name}.yaml', base=base, **{**REALTIME, **changes})
    return Graph(config, tmp / name, supervisor=supervisor), config


def driving(watch, seconds=3.0):
    """Start the chapter's stair step (1 mm, 60 s) and let it drive the strip."""
    handle = send_stairs_goal(watch.node, 60.0, 15.0, 'drill', lambda f: None)
    watch.spin(seconds)
    return handle


def node_killed(tmp, node, emulator=True):
    """SIGKILL of `node` while an experiment drives the strip."""
    graph, trace = (emulated(tmp, f'{node}_killed') if emulator else
                    (simulated(tmp, f'{node}_killed_sim')[0], None))
    with graph:
        watch = Watch(f'drill_{node}_killed_{"emulated" if emulator else "simulated"}')
        driving(watch)
        t0 = time.monotonic()
        os.killpg(graph.procs[node].pid, signal.SIGKILL)
        watch.spin(1.5)
        watch.close()
    return settled_zero(board_trace(trace) if emulator else watch.applied, t0)


def bad_command(tmp, name, voltage, run_id=''):
    """1 V from the drill's own commands, then `voltage`, then nothing: (the peak at the
    board after the bad command began, seconds to 0 V after the last command)."""
    graph, trace = emulated(tmp, name, driver={'run_id': 'drill'} if run_id else {})
    with graph:
        watch = Watch(f'drill_{name}')
        watch.command(1.0, 1.0, 'drill' if run_id else '')
        t_bad = time.monotonic()
        watch.command(voltage, 1.0, run_id)
        t_last = time.monotonic()
        watch.spin(1.0)
        watch.close()
    changes = board_trace(trace)
    peak = max((abs(v) for t, v in changes if t >= t_bad), default=0.0)
    return peak, settled_zero(changes, t_bad), settled_zero(changes, t_last)


def deactivated(tmp):
    """From the moment the deactivate request goes out (the drill's own client)."""
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    graph, trace = emulated(tmp, 'deactivate')
    with graph:
        watch = Watch('drill_deactivate')
        client = watch.node.create_client(ChangeState, 'driver/change_state')
        client.wait_for_service(timeout_sec=10.0)
        driving(watch)
        t0 = time.monotonic()
        future = client.call_async(ChangeState.Request(
            transition=Transition(id=Transition.TRANSITION_DEACTIVATE)))
        watch.spin(2.0, until=future.done)
        watch.spin(0.5)
        watch.close()
    return settled_zero(board_trace(trace), t0)


def client_fault(tmp, name, exe, sig, target, supervisor=False, base='pid_stairs_1mm.yaml'):
    """A job CLI drives a simulated graph; `sig` to the CLI ('client') or to a node."""
    graph, config = simulated(tmp, name, supervisor=supervisor, base=base)
    with graph:
        watch = Watch(f'drill_{name}')
        client = subprocess.Popen([RUN, 'ipmc_control', exe, '--config', str(config), '--out',
                                   str(tmp / name / 'out')], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL, cwd=REPO, start_new_session=True)
        watch.spin(20.0, until=lambda: len(watch.samples) > 30)
        t0 = time.monotonic()
        os.killpg(client.pid if target == 'client' else graph.procs[target].pid, sig)
        watch.spin(SERVER + 1.0)
        client.wait(30)
        watch.close()
    return settled_zero(watch.applied, t0)


def recorder_killed(tmp):
    """(seconds to 0 V, samples actuated but in no bag)."""
    graph, _ = simulated(tmp, 'recorder_killed', recorder={'flush_period_s': 0.1})
    with graph:
        watch = Watch('drill_recorder_killed')
        handle = driving(watch)
        t0 = time.monotonic()
        os.killpg(graph.procs['recorder'].pid, signal.SIGKILL)
        done = handle.get_result_async()
        watch.spin(5.0, until=done.done)
        watch.spin(0.5)
        result = done.result().result if done.done() else None
        watch.close()
    if result is None or not result.bag_path:
        return None, None
    recovered = pathlib.Path(result.bag_path + '_drill')
    subprocess.run([RUN, 'ipmc_recordings', 'bag_recover', result.bag_path, '--out',
                    str(recovered)], capture_output=True, cwd=REPO)
    from ipmc_recordings.bags import read_experiment
    in_bag = read_experiment(recovered).count('/controller_state')
    return settled_zero(watch.applied, t0), len(watch.samples) - in_bag


def rig_sh_signal(tmp, sig):
    config = experiment_config(tmp, f'rig_{sig.name}.yaml', **REALTIME)
    watch = Watch(f'drill_rig_{sig.name}')
    rig = subprocess.Popen([str(WS / 'rig.sh'), str(config), str(tmp / f'rig_{sig.name}')],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=REPO)
    watch.spin(60.0, until=lambda: len(watch.samples) > 30)
    t0 = time.monotonic()
    rig.send_signal(sig)
    watch.spin(1.5)
    rig.wait(60)
    watch.close()
    result = json.loads((tmp / f'rig_{sig.name}' / 'result.json').read_text())
    return settled_zero(watch.applied, t0) if 'canceled' in result['message'] else None


def refused(tmp, run):
    """True when `run` exits with 2 and no voltage reached the graph meanwhile."""
    watch = Watch('drill_refused')
    done = run(tmp)
    watch.spin(0.5)
    watch.close()
    return done.returncode == 2 and not any(v != 0.0 for _, v in watch.applied)


def misspelt(tmp):
    config = experiment_config(tmp, 'misspelt.yaml', drivr={'hard_limit_v': 0.5})
    return subprocess.run([str(WS / 'rig.sh'), str(config), str(tmp / 'misspelt'),
                           '--emulate'], capture_output=True, cwd=REPO)


def second_graph(tmp):
    graph, config = simulated(tmp, 'first_graph')
    with graph:
        return subprocess.run([str(WS / 'rig.sh'), str(config), str(tmp / 'second_graph')],
                              capture_output=True, cwd=REPO,
                              env=dict(os.environ))     # the exported ROS_DOMAIN_ID


def drills(tmp):
    """(fault, goal [s] or REFUSAL, seconds to 0 V or None, lost samples or 0), one by one."""
    yield 'driver SIGKILL (board watchdog)', BOARD, node_killed(tmp, 'driver'), 0
    yield 'controller SIGKILL (driver watchdog)', BOARD, node_killed(tmp, 'controller'), 0
    yield ('controller SIGKILL (plant_sim command timeout)', BOARD,
           node_killed(tmp, 'controller', emulator=False), 0)
    peak, at_bad, _ = bad_command(tmp, 'nan', math.nan)
    yield 'non-finite command', BOARD, at_bad, 0
    peak, _, after = bad_command(tmp, 'over_limit', 9.0)
    yield (f'9 V command, then none (held at {peak:g} V, then the watchdog)', BOARD,
           after if peak <= 3.0 else None, 0)
    peak, _, _ = bad_command(tmp, 'foreign', 2.0, run_id='another_run')
    yield 'commands of another run', REFUSAL, 0.0 if peak <= 1.0 else None, 0
    yield 'driver deactivate', BOARD, deactivated(tmp), 0
    yield ('Ctrl-C to tune', BOARD, client_fault(tmp, 'tune_ctrl_c', 'tune', signal.SIGINT,
                                                 'client', True, 'ift_tune_1p5mm.yaml'), 0)
    yield 'SIGINT to rig.sh', BOARD, rig_sh_signal(tmp, signal.SIGINT), 0
    yield 'SIGTERM to rig.sh', BOARD, rig_sh_signal(tmp, signal.SIGTERM), 0
    yield ('experiment_runner SIGKILL (client safe stop)', SERVER,
           client_fault(tmp, 'runner_killed', 'run_experiment', signal.SIGKILL,
                        'experiment_runner'), 0)
    yield ('ift_supervisor SIGKILL (client safe stop)', SERVER,
           client_fault(tmp, 'supervisor_killed', 'tune', signal.SIGKILL, 'ift_supervisor',
                        True, 'ift_tune_1p5mm.yaml'), 0)
    zero, lost = recorder_killed(tmp)
    yield (f'recorder SIGKILL ({lost} samples actuated after its last flush, named in the '
           'result)', RECORDER, zero, lost)
    yield 'misspelt section (drivr:)', REFUSAL, 0.0 if refused(tmp, misspelt) else None, 0
    yield 'second graph on the domain', REFUSAL, 0.0 if refused(tmp, second_graph) else None, 0


def main():
    require_idle()
    rclpy.init()
    rows = []
    with tempfile.TemporaryDirectory() as tmp, Phase() as phase:
        for name, goal, zero_s, lost in drills(pathlib.Path(tmp)):
            survived = zero_s is not None and (goal is REFUSAL or zero_s <= goal)
            rows.append((name, goal, zero_s, survived, lost))
            shown = 'refused' if goal is REFUSAL and survived else (
                '-' if zero_s is None else f'{zero_s:.3f} s')
            print(f'{name:70s} goal {"refused" if goal is REFUSAL else f"{goal:g} s":>8s}  '
                  f'0 V after {shown:>8s}  {"survived" if survived else "FAILED"}',
                  flush=True)
    rclpy.try_shutdown()
    board = [z for _, g, z, _, _ in rows if g == BOARD and z is not None]
    print(phase.report())
    print(f'faults={len(rows)} survived={sum(r[3] for r in rows)} '
          f'worst_time_to_0V_s={max(board) if board else float("nan"):.3f}')


if __name__ == '__main__':
    main()
