"""Blocking service calls and future waits for action threads (ROS-facing, tiny).

An action's execute callback runs in its own executor thread; it waits on a threading.Event
set by the future's done-callback, so the executor keeps serving the reply meanwhile and
nothing spins (rclpy re-runs pending coroutines in a busy loop, so no async waits here).
"""
import threading


class CallFailed(Exception):
    """A service did not answer, or was not there."""


def wait_future(future, timeout_s: float) -> bool:
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    return done.wait(timeout_s)


def call_service(client, request, what: str, timeout_s: float = 10.0):
    if not client.wait_for_service(timeout_sec=min(timeout_s, 5.0)):
        raise CallFailed(f'{what}: service {client.srv_name} not available')
    future = client.call_async(request)
    if not wait_future(future, timeout_s):
        raise CallFailed(f'{what}: no answer from {client.srv_name} in {timeout_s:g} s')
    return future.result()
