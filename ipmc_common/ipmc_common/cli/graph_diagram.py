"""graph_diagram: draw the running node graph as Mermaid, from what the nodes declare.

    graph_diagram plant_sim controller recorder experiment_runner ift_supervisor \
        [--update README.md] [--timeout 30]

Waits until the named nodes are up, asks the ROS graph for each one's publishers,
subscriptions, services, clients and actions, and prints a Mermaid flowchart (or, with
--update FILE, rewrites the ```mermaid block between the lines `<!-- graph:begin -->` and
`<!-- graph:end -->` of FILE). Exit 1 when a node is missing, 2 on bad markers.
"""
import argparse
import pathlib
import sys
import time

import rclpy
from rclpy.action.graph import (
    get_action_client_names_and_types_by_node,
    get_action_server_names_and_types_by_node,
)

from ..graph_diagram import NodeView, infrastructure, mermaid, replace_block

BEGIN, END = '<!-- graph:begin -->', '<!-- graph:end -->'


def look(node, names, timeout_s: float):
    """{name: NodeView} of the named nodes, once all are in the graph and settled."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
        present = {n: ns for n, ns in node.get_node_names_and_namespaces()}
        if all(n in present for n in names):
            break
    else:
        return None
    time.sleep(1.0)                   # discovery of every endpoint takes a moment longer
    rclpy.spin_once(node, timeout_sec=0.1)
    present = {n: ns for n, ns in node.get_node_names_and_namespaces()}
    wanted = [n for n in present if any(n == w or n.startswith(w + '_') for w in names)]
    view = {}
    for name in wanted:
        ns = present[name]

        def names_of(pairs):
            return {n for n, _ in pairs if not infrastructure(n)}
        view[name] = NodeView(
            publishes=names_of(node.get_publisher_names_and_types_by_node(name, ns)),
            subscribes=names_of(node.get_subscriber_names_and_types_by_node(name, ns)),
            serves={n for n, _ in node.get_service_names_and_types_by_node(name, ns)},
            calls=names_of(node.get_client_names_and_types_by_node(name, ns)),
            action_servers={n for n, _ in get_action_server_names_and_types_by_node(
                node, name, ns)},
            action_clients={n for n, _ in get_action_client_names_and_types_by_node(
                node, name, ns)})
    return view


def main(argv=None):
    parser = argparse.ArgumentParser(prog='graph_diagram', description=__doc__.split('\n')[0])
    parser.add_argument('nodes', nargs='+', help='node names (without namespace)')
    parser.add_argument('--update', help='file whose marked mermaid block to rewrite')
    parser.add_argument('--timeout', type=float, default=30.0, help='seconds to wait')
    args = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node('graph_diagram')
    try:
        view = look(node, args.nodes, args.timeout)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if view is None:
        print(f'graph_diagram: not all of {", ".join(args.nodes)} came up in '
              f'{args.timeout:g} s', file=sys.stderr)
        return 1
    block = '```mermaid\n' + mermaid(view) + '```\n'
    if not args.update:
        print(block, end='')
        return 0
    path = pathlib.Path(args.update)
    try:
        path.write_text(replace_block(path.read_text(), block, BEGIN, END))
    except ValueError as err:
        print(f'graph_diagram: {path}: {err}', file=sys.stderr)
        return 2
    print(f'graph_diagram: updated the graph in {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
