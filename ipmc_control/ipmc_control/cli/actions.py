"""Send one action goal from a CLI and wait for its result (ROS-facing).

What a user at the rig needs from a client:
- Ctrl-C, SIGTERM (`kill`, `timeout`) or a shell forwarding either cancels the goal within a
  few tens of milliseconds (the node is spun in short slices, so a signal is seen between
  them); the cancelled goal's result is still collected when it comes in time. The same
  signal delivered twice within 2 s (the terminal's and a forwarding shell's) counts once;
  a later one stops waiting: the rig is stopped directly (safe_stop) and the CLI leaves.
- A server that vanishes (killed, crashed) is noticed within about a second: the CLI says
  which, stops the rig directly and exits non-zero, instead of waiting for its timeout.

safe_stop: cancel every goal on the experiment runner (if it is there: it stops the
controller and closes the bag), then call controller/stop (0 V) directly.
"""
import contextlib
import signal
import sys
import time

from action_msgs.srv import CancelGoal
import rclpy
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger

SLICE_S = 0.02           # spin slices: the longest a signal waits to be seen [s]
VANISHED_S = 0.5         # a server missing from the graph this long is gone [s]
REPEAT_S = 2.0           # a second signal within this of the first is the same one [s]
CANCEL_WAIT_S = 15.0     # how long a cancelled goal's result is waited for [s]


class _Signals:
    """SIGINT and SIGTERM as KeyboardInterrupt, a repeat within REPEAT_S ignored."""

    def __init__(self):
        self.first = None

    def __call__(self, signum, frame):
        now = time.monotonic()
        if self.first is not None and now - self.first < REPEAT_S:
            return
        self.first = now
        raise KeyboardInterrupt


@contextlib.contextmanager
def client_node(name: str):
    """rclpy up with a node for a CLI; SIGINT and SIGTERM raise KeyboardInterrupt (to cancel
    goals) instead of shutting rclpy down, even when the shell started the CLI with SIGINT
    ignored (a background job)."""
    handler = _Signals()
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(name)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _spin_until(node, future, seconds: float, stop_when=None) -> bool:
    """Spin in slices until `future` is done (True), `seconds` pass or stop_when() holds."""
    end = time.monotonic() + seconds
    while not future.done() and time.monotonic() < end:
        rclpy.spin_until_future_complete(node, future, timeout_sec=SLICE_S)
        if stop_when is not None and stop_when():
            break
    return future.done()


def _call(node, srv_type, name: str, request, seconds: float = 2.0):
    client = node.create_client(srv_type, name)
    try:
        if not client.wait_for_service(timeout_sec=min(seconds, 1.0)):
            return None
        future = client.call_async(request)
        return future.result() if _spin_until(node, future, seconds) else None
    finally:
        node.destroy_client(client)


def safe_stop(node, prog: str):
    """Stop the rig without the server that was running it: cancel every goal on the
    experiment runner, then 0 V from the controller directly."""
    cancelled = _call(node, CancelGoal, 'run_experiment/_action/cancel_goal',
                      CancelGoal.Request())          # zero id and stamp: every goal
    stopped = _call(node, Trigger, 'controller/stop', Trigger.Request())
    said = []
    if cancelled is not None:
        said.append(f'{len(cancelled.goals_canceling)} experiment(s) cancelled on the runner')
    said.append('controller at 0 V' if stopped is not None and stopped.success else
                'the controller did not answer (the actuator watchdog holds 0 V)')
    print(f'{prog}: safe stop: {"; ".join(said)}', file=sys.stderr, flush=True)


def run_goal(node, client, goal, prog: str, on_feedback=None, timeout_s: float = 3600.0):
    """(result message or None, cancelled). None: no server, the goal was rejected, the
    server vanished or no result came in time (each said on stderr, the rig stopped
    directly where a goal was running)."""
    server = client._action_name
    try:
        if not client.wait_for_server(timeout_sec=20.0):
            print(f'{prog}: no server answers the {server} action', file=sys.stderr)
            return None, False
        sent = client.send_goal_async(goal, feedback_callback=on_feedback)
        if not _spin_until(node, sent, 10.0) or not sent.result().accepted:
            print(f'{prog}: the {server} goal was not accepted', file=sys.stderr)
            return None, False
    except KeyboardInterrupt:
        print(f'{prog}: interrupted before the goal ran', file=sys.stderr)
        return None, True
    handle = sent.result()
    done = handle.get_result_async()
    missing_since = [None]

    def vanished() -> bool:
        if client.server_is_ready():
            missing_since[0] = None
            return False
        missing_since[0] = missing_since[0] or time.monotonic()
        return time.monotonic() - missing_since[0] > VANISHED_S
    try:
        if not _spin_until(node, done, timeout_s, stop_when=vanished):
            why = (f'the {server} server vanished' if vanished() else
                   f'no result in {timeout_s:g} s')
            print(f'{prog}: {why}', file=sys.stderr, flush=True)
            safe_stop(node, prog)
            return None, False
    except KeyboardInterrupt:
        print(f'{prog}: cancelling', file=sys.stderr, flush=True)
        try:
            cancel = handle.cancel_goal_async()
            _spin_until(node, cancel, 5.0, stop_when=vanished)
            _spin_until(node, done, CANCEL_WAIT_S, stop_when=vanished)
        except KeyboardInterrupt:
            pass                                   # a second signal: stop waiting
        if not done.done():
            safe_stop(node, prog)
            return None, True
        return done.result().result, True
    return done.result().result, False
