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


def call_service(client, request, what: str, timeout_s: float = 10.0, attempts: int = 1):
    """The service's answer, waiting up to timeout_s for each of `attempts` sends of the
    same request. More than one only for a service that answers a repeat as the first:
    a server can send its reply before it has discovered the client's reply reader (the
    first call after the nodes start, on a loaded machine), and the reply is lost."""
    if not client.wait_for_service(timeout_sec=min(timeout_s, 5.0)):
        raise CallFailed(f'{what}: service {client.srv_name} not available')
    for _ in range(attempts):
        future = client.call_async(request)
        if wait_future(future, timeout_s):
            return future.result()
        client.remove_pending_request(future)
    raise CallFailed(f'{what}: no answer from {client.srv_name} in {timeout_s:g} s'
                     + (f' ({attempts} times)' if attempts > 1 else ''))
