"""driver_lifecycle: drive the driver node's lifecycle from a shell (no ros2 CLI needed).

    driver_lifecycle configure activate        # ... deactivate cleanup shutdown

Each transition is requested in turn on <node>/change_state; exit 1 at the first refusal.
"""
import argparse
import sys

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
import rclpy

TRANSITIONS = {'configure': Transition.TRANSITION_CONFIGURE,
               'activate': Transition.TRANSITION_ACTIVATE,
               'deactivate': Transition.TRANSITION_DEACTIVATE,
               'cleanup': Transition.TRANSITION_CLEANUP,
               'shutdown': Transition.TRANSITION_INACTIVE_SHUTDOWN}


def main(argv=None):
    parser = argparse.ArgumentParser(prog='driver_lifecycle', description=__doc__.split('\n')[0])
    parser.add_argument('transitions', nargs='+', choices=sorted(TRANSITIONS))
    parser.add_argument('--node', default='driver', help='node name (default driver)')
    args = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node('driver_lifecycle')
    client = node.create_client(ChangeState, f'{args.node}/change_state')
    try:
        if not client.wait_for_service(timeout_sec=10.0):
            print(f'driver_lifecycle: {args.node}/change_state not available', file=sys.stderr)
            return 1
        for name in args.transitions:
            future = client.call_async(ChangeState.Request(
                transition=Transition(id=TRANSITIONS[name])))
            rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
            if future.result() is None or not future.result().success:
                print(f'driver_lifecycle: {name} refused', file=sys.stderr)
                return 1
            print(f'{args.node}: {name} done')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
