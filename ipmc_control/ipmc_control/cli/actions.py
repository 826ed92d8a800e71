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

from ipmc_common.ros.node import destroy_with_waitables

SLICE_S = 0.02           # spin slices: the longest a signal waits to be seen [s]
VANISHED_S = 0.5         # a server missing from the graph this long is gone [s]
REPEAT_S = 2.0           # a second signal within this of the first is the same one [s]
CANCEL_WAIT_S = 15.0     # how long a cancelled goal's result is waited for [s]


class _Signals:
    """SIGINT and SIGTERM, noted for the CLI's loop to act on (a repeat within REPEAT_S
    ignored). The handler only notes: an exception raised from it would surface at whatever
    line of rclpy's executor runs at that moment, and an executor interrupted between taking
    a message and handing it on loses it (a cancelled goal's result never arrives)."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.first, self.pending = None, False

    def __call__(self, signum, frame):
        now = time.monotonic()
        if self.first is not None and now - self.first < REPEAT_S:
            return
        self.first, self.pending = now, True

    def take(self) -> bool:
        """Whether a signal came since the last take."""
        came, self.pending = self.pending, False
        return came


SIGNALS = _Signals()


@contextlib.contextmanager
def client_node(name: str):
    """rclpy up with a node for a CLI; SIGINT and SIGTERM are noted in SIGNALS (run_goal
    cancels its goal on one) instead of shutting rclpy down, even when the shell started the
    CLI with SIGINT ignored (a background job)."""
    SIGNALS.reset()
    signal.signal(signal.SIGINT, SIGNALS)
    signal.signal(signal.SIGTERM, SIGNALS)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(name)
    try:
        yield node
    finally:
        destroy_with_waitables(node)        # the goal's ActionClient with it
        rclpy.try_shutdown()


def _spin_until(node, future, seconds: float, stop_when=None, on_signal=False) -> bool:
    """Spin in slices until `future` is done (True), `seconds` pass, stop_when() holds or,
    with on_signal, a signal is pending."""
    end = time.monotonic() + seconds
    while not future.done() and time.monotonic() < end:
        if on_signal and SIGNALS.pending:
            break
        rclpy.spin_until_future_complete(node, future, timeout_sec=SLICE_S)
        if stop_when is not None and stop_when():
            break
    return future.done()


def _wait_for(ready, seconds: float, on_signal=False) -> bool:
    """Poll ready() (a graph query: no spinning needed) until it holds, `seconds` pass or,
    with on_signal, a signal is pending."""
    end = time.monotonic() + seconds
    while not ready() and time.monotonic() < end and not (on_signal and SIGNALS.pending):
        time.sleep(SLICE_S)
    return ready()


def _call(node, srv_type, name: str, request, seconds: float = 2.0):
    client = node.create_client(srv_type, name)
    try:
        if not _wait_for(client.service_is_ready, min(seconds, 1.0)):
            return None
        future = client.call_async(request)
        return future.result() if _spin_until(node, future, seconds) else None
    finally:
        node.destroy_client(client)


def call_once(node, srv_type, name: str, request, seconds: float = 2.0):
    """The service's answer, or None when it is not there or does not answer in time (a
    CLI's direct calls: a reset, a recorder's start, a sequencer's arming)."""
    return _call(node, srv_type, name, request, seconds)


def spin_for(node, seconds: float):
    """Spin the node for `seconds` (its subscriptions' callbacks run)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=min(SLICE_S, max(0.0, end - time.monotonic())))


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
    directly where a goal was running). A signal before the goal is sent keeps it unsent; one
    while it is being accepted, or later, cancels it."""
    server = client._action_name
    found = _wait_for(client.server_is_ready, 20.0, on_signal=True)
    if SIGNALS.take():
        print(f'{prog}: interrupted before the goal was sent', file=sys.stderr)
        return None, True
    if not found:
        print(f'{prog}: no server answers the {server} action', file=sys.stderr)
        return None, False
    sent = client.send_goal_async(goal, feedback_callback=on_feedback)
    # Not cut short by a signal: a goal the server accepts meanwhile must be cancelled.
    if not _spin_until(node, sent, 10.0) or not sent.result().accepted:
        print(f'{prog}: the {server} goal was not accepted', file=sys.stderr)
        return None, SIGNALS.take()
    handle = sent.result()
    done = handle.get_result_async()
    missing_since = [None]

    def vanished() -> bool:
        if client.server_is_ready():
            missing_since[0] = None
            return False
        missing_since[0] = missing_since[0] or time.monotonic()
        return time.monotonic() - missing_since[0] > VANISHED_S
    _spin_until(node, done, timeout_s, stop_when=vanished, on_signal=True)
    interrupted = SIGNALS.take()
    if interrupted and not done.done():
        print(f'{prog}: cancelling', file=sys.stderr, flush=True)
        cancel = handle.cancel_goal_async()
        # A second signal (after REPEAT_S) stops waiting.
        _spin_until(node, cancel, 5.0, stop_when=vanished, on_signal=True)
        _spin_until(node, done, CANCEL_WAIT_S, stop_when=vanished, on_signal=True)
        SIGNALS.take()
        if not done.done():
            safe_stop(node, prog)
            return None, True
        return done.result().result, True
    if not done.done():
        why = (f'the {server} server vanished' if vanished() else
               f'no result in {timeout_s:g} s')
        print(f'{prog}: {why}', file=sys.stderr, flush=True)
        safe_stop(node, prog)
        return None, False
    return done.result().result, interrupted
