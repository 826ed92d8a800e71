"""The Jazzy main() of every ipmc node, once: build it, spin it, shut down cleanly.

A node whose parameters are bad raises ConfigError while it is built; that is reported on
stderr and the process exits with 2 before anything runs. Clean-up a node needs on the way
out (0 V, closing a bag) lives in its own destroy_node().
"""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

from ..errors import ConfigError


def destroy_with_waitables(node) -> None:
    """node.destroy_node(), its action clients and servers first. rclpy's destroy_node
    leaves waitables to the garbage collector, and an ActionClient it freed after
    rclpy.shutdown hung a test worker for good inside Fast DDS (rcl_action_client_fini
    waiting on a timer of a participant already gone)."""
    for waitable in list(node.waitables):
        destroy = getattr(waitable, 'destroy', None)
        if destroy is not None:
            destroy()
    node.destroy_node()


def run_node(node_class, name: str, args=None, threads: int = 1, until=None):
    """main() body: `threads` > 1 spins a MultiThreadedExecutor (for blocking callbacks);
    `until(node)` true ends a node that finishes by itself (exit code: node.exit_code)."""
    rclpy.init(args=args)
    try:
        node = node_class()
    except ConfigError as err:
        print(f'[{name}] configuration error: {err}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        raise SystemExit(2) from None
    executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else None
    try:
        if until is not None:
            while rclpy.ok() and not until(node):
                rclpy.spin_once(node, timeout_sec=0.1)
        elif executor is None:
            rclpy.spin(node)
        else:
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A SIGTERM that shuts the context down while spin builds its next wait set makes
        # rclpy raise RCLError ("the given context is not valid") instead of
        # ExternalShutdownException (seen on a loaded machine, rig.sh stopping a driver):
        # the same clean stop. While the context is up it is a real failure.
        if rclpy.ok():
            raise
    finally:
        destroy_with_waitables(node)
        rclpy.try_shutdown()
    if until is not None:
        raise SystemExit(getattr(node, 'exit_code', 0))
