"""The Jazzy main() of every ipmc node, once: build it, spin it, shut down cleanly.

A node whose parameters are bad raises ConfigError while it is built; that is reported on
stderr and the process exits with 2 before anything runs. Clean-up a node needs on the way
out (0 V, closing a bag) lives in its own destroy_node().
"""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

from ..errors import ConfigError


def run_node(node_class, name: str, args=None, threads: int = 1):
    """main() body: `threads` > 1 spins a MultiThreadedExecutor (for blocking callbacks)."""
    rclpy.init(args=args)
    try:
        node = node_class()
    except ConfigError as err:
        print(f'[{name}] configuration error: {err}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        raise SystemExit(2) from None
    executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else None
    try:
        if executor is None:
            rclpy.spin(node)
        else:
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
