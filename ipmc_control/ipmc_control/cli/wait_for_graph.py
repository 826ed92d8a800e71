"""wait_for_graph: wait until the named nodes are in the ROS graph, or make sure they are
not (shell scripts use it).

    wait_for_graph plant_sim controller recorder experiment_runner --timeout 20
    wait_for_graph --absent plant_sim controller --timeout 1

Exit 0 when all are up (with --absent: when none shows up within the timeout, the time
discovery needs to see a graph already running on the domain), 1 otherwise, the nodes in
question printed.
"""
import argparse
import sys
import time

import rclpy


def main(argv=None):
    parser = argparse.ArgumentParser(prog='wait_for_graph', description=__doc__.split('\n')[0])
    parser.add_argument('nodes', nargs='+', help='node names (without namespace)')
    parser.add_argument('--timeout', type=float, default=20.0, help='seconds to wait')
    parser.add_argument('--absent', action='store_true',
                        help='succeed only if none of the nodes appears within the timeout')
    args = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node('wait_for_graph')
    wanted = set(args.nodes)
    seen = set()
    deadline = time.monotonic() + args.timeout
    try:
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
            seen = wanted & set(node.get_node_names())
            if seen == wanted or (args.absent and seen):
                break
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if args.absent:
        if seen:
            print(f'wait_for_graph: already running on this ROS domain: '
                  f'{", ".join(sorted(seen))}', file=sys.stderr)
            return 1
        return 0
    if seen != wanted:
        print(f'wait_for_graph: not up after {args.timeout:g} s: '
              f'{", ".join(sorted(wanted - seen))}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
