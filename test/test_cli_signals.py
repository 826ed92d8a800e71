"""A CLI's goal under SIGTERM (ipmc_control.cli.actions), against a real action server in
this process: the signal must cancel the goal at whatever moment it comes, and the
cancelled goal's result must still come back."""
import itertools
import os
import signal
import threading
import time

import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.executors import MultiThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from ipmc_common.ros.node import destroy_with_waitables
from ipmc_control.cli.actions import client_node, run_goal
from ipmc_interfaces.action import RunExperiment

# One action name per server: a client and server re-created in one process under the
# names of the ones just destroyed fail to discover each other about 1 time in 10 (4 of 40
# in a loop; 0 of 40 with fresh names, 0 of 30 in fresh processes, as the CLIs run).
ACTION_NAMES = (f'cli_signal_test_{n}' for n in itertools.count())
GOAL_S = 4.0           # a goal nobody cancels runs this long [s]


class Server:
    """A RunExperiment server on its own context: feedback every 2 ms until cancelled;
    `ends` lists how each goal ended ('canceled' or 'ran out')."""

    def __init__(self, accept_delay_s=0.0, signal_on_goal=False):
        self.accept_delay_s = accept_delay_s
        self.signal_on_goal = signal_on_goal
        self.ends = []
        self.action = next(ACTION_NAMES)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('cli_signal_test_server', context=self.context)
        ActionServer(self.node, RunExperiment, self.action, self.execute,
                     goal_callback=self.on_goal, cancel_callback=lambda _: CancelResponse.ACCEPT)
        self.executor = MultiThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def on_goal(self, _):
        if self.signal_on_goal:       # the client is this process: it hears it meanwhile
            os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(self.accept_delay_s)
        return GoalResponse.ACCEPT

    def execute(self, handle):
        end = time.monotonic() + GOAL_S
        while time.monotonic() < end:
            if handle.is_cancel_requested:
                handle.canceled()
                self.ends.append('canceled')
                return RunExperiment.Result(message='canceled')
            handle.publish_feedback(RunExperiment.Feedback(samples_done=1, samples_total=2))
            time.sleep(0.002)
        handle.succeed()
        self.ends.append('ran out')
        return RunExperiment.Result(message='ran out')

    def close(self):
        self.executor.shutdown()
        destroy_with_waitables(self.node)
        rclpy.try_shutdown(context=self.context)
        self.thread.join(5.0)


@pytest.fixture
def handlers_kept():
    """client_node takes SIGINT and SIGTERM: give pytest its own back afterwards."""
    kept = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for sig, handler in kept.items():
        signal.signal(sig, handler)


def send_goal(server, on_feedback=None):
    """run_goal against `server`; (result, cancelled) and the server's goal ends."""
    with client_node('cli_signal_test_client') as node:
        client = ActionClient(node, RunExperiment, server.action)
        assert client.wait_for_server(timeout_sec=20.0)
        result, cancelled = run_goal(node, client, RunExperiment.Goal(), 'signal_test',
                                     on_feedback, timeout_s=30.0)
    deadline = time.monotonic() + GOAL_S + 2.0
    while not server.ends and time.monotonic() < deadline:
        time.sleep(0.05)
    return result, cancelled, server.ends


def test_a_signal_while_the_goal_is_being_accepted_cancels_it(handlers_kept):
    server = Server(accept_delay_s=0.6, signal_on_goal=True)
    try:
        result, cancelled, ends = send_goal(server)
    finally:
        server.close()
    assert cancelled
    assert ends == ['canceled'], 'an accepted goal was left running: ' + repr(ends)
    assert result is not None and result.message == 'canceled'


def test_a_signal_during_a_feedback_callback_still_brings_the_result(handlers_kept):
    """A signal handled while rclpy's executor runs the client's callback (here: sent from
    it) must not break the executor: the cancelled goal's result comes back."""
    server = Server()
    calls = [0]

    def on_feedback(_):
        calls[0] += 1
        if calls[0] == 20:
            os.kill(os.getpid(), signal.SIGTERM)
    try:
        result, cancelled, ends = send_goal(server, on_feedback)
    finally:
        server.close()
    assert cancelled and ends == ['canceled']
    assert result is not None and result.message == 'canceled'
