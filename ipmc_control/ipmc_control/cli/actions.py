"""Send one action goal from a CLI and wait for its result; Ctrl-C cancels it (ROS-facing).

The CLIs init rclpy with SignalHandlerOptions.NO, so Ctrl-C arrives here as
KeyboardInterrupt: the goal is cancelled (the runner stops the controller: 0 V) and the
result of the cancelled goal is still collected.
"""
import contextlib
import sys

import rclpy
from rclpy.signals import SignalHandlerOptions


@contextlib.contextmanager
def client_node(name: str):
    """rclpy up with a node for a CLI; Ctrl-C stays a KeyboardInterrupt (to cancel goals)
    instead of shutting rclpy down."""
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(name)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def run_goal(node, client, goal, prog: str, on_feedback=None, timeout_s: float = 3600.0):
    """(result message or None, cancelled): None when no server answers, the goal is
    rejected or no result comes in time; cancelled after a Ctrl-C."""
    if not client.wait_for_server(timeout_sec=20.0):
        print(f'{prog}: no server answers the action', file=sys.stderr)
        return None, False
    sent = client.send_goal_async(goal, feedback_callback=on_feedback)
    rclpy.spin_until_future_complete(node, sent, timeout_sec=10.0)
    handle = sent.result()
    if handle is None or not handle.accepted:
        print(f'{prog}: goal rejected', file=sys.stderr)
        return None, False
    done = handle.get_result_async()
    cancelled = False
    try:
        rclpy.spin_until_future_complete(node, done, timeout_sec=timeout_s)
    except KeyboardInterrupt:
        print(f'{prog}: cancelling', file=sys.stderr)
        cancel = handle.cancel_goal_async()
        rclpy.spin_until_future_complete(node, cancel, timeout_sec=10.0)
        rclpy.spin_until_future_complete(node, done, timeout_sec=60.0)
        cancelled = True
    if done.result() is None:
        print(f'{prog}: no result in time', file=sys.stderr)
        return None, cancelled
    return done.result().result, cancelled
