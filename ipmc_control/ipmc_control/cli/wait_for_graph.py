"""wait_for_graph: wait until the named nodes are in the ROS graph (shell scripts use it).

    wait_for_graph plant_sim controller recorder experiment_runner --timeout 20

Exit 0 when all are up, 1 on timeout (the missing ones are printed).
"""
import argparse
import sys
import time

import rclpy


def main(argv=None):
    parser = argparse.ArgumentParser(prog='wait_for_graph', description=__doc__.split('\n')[0])
    parser.add_argument('nodes', nargs='+', help='node names (without namespace)')
    parser.add_argument('--timeout', type=float, default=20.0, help='seconds to wait')
    args = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node('wait_for_graph')
    missing = set(args.nodes)
    deadline = time.monotonic() + args.timeout
    try:
        while missing and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
            missing -= set(node.get_node_names())
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if missing:
        print(f'wait_for_graph: not up after {args.timeout:g} s: {", ".join(sorted(missing))}',
              file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
