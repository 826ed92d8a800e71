"""The node graph as a Mermaid flowchart, from what the running nodes declare (pure).

`GraphView` holds, per node, the topics it publishes and subscribes, the services it serves
and calls, and the actions it serves and sends; `mermaid(view)` draws it: nodes as boxes,
topics as rounded boxes between them, services and actions as labelled arrows from caller
to server (a call of another node's parameter service included). Every action is also sent
by the job CLIs (run_experiment and compare send run_experiment, tune and sweep send tune),
drawn as one box.
The ROS infrastructure every node has (rosout, parameter events, type descriptions) is left
out, and a helper node named `<node>_<role>` is drawn as part of `<node>` (the
supervisor's runner client).
"""
from dataclasses import dataclass, field
from typing import Dict, Set

INFRASTRUCTURE_TOPICS = {'/rosout', '/parameter_events'}
INFRASTRUCTURE_SERVICE_ENDINGS = ('/get_type_description',)
CLIENTS = 'job CLIs'


@dataclass
class NodeView:
    publishes: Set[str] = field(default_factory=set)
    subscribes: Set[str] = field(default_factory=set)
    serves: Set[str] = field(default_factory=set)
    calls: Set[str] = field(default_factory=set)
    action_servers: Set[str] = field(default_factory=set)
    action_clients: Set[str] = field(default_factory=set)


GraphView = Dict[str, NodeView]


def infrastructure(name: str) -> bool:
    return (name in INFRASTRUCTURE_TOPICS or name.endswith(INFRASTRUCTURE_SERVICE_ENDINGS)
            or '/_action/' in name)


def fold_helpers(view: GraphView) -> GraphView:
    """Attach the entities of a node `<other>_<role>` to `<other>`."""
    folded = {}
    for name in sorted(view, key=len):
        owner = next((o for o in folded if name.startswith(o + '_')), None)
        target = folded.setdefault(owner or name, NodeView())
        for part in ('publishes', 'subscribes', 'serves', 'calls', 'action_servers',
                     'action_clients'):
            getattr(target, part).update(getattr(view[name], part))
    return folded


def _id(kind: str, name: str) -> str:
    return kind + '_' + ''.join(c if c.isalnum() else '_' for c in name.strip('/'))


def mermaid(view: GraphView) -> str:
    """A Mermaid `flowchart LR` of the view, in a stable order (sorted names)."""
    view = fold_helpers(view)
    lines = ['flowchart LR']
    for node in sorted(view):
        lines.append(f'    {_id("node", node)}["{node}"]')
    topics = sorted({t for v in view.values() for t in v.publishes | v.subscribes})
    for topic in topics:
        lines.append(f'    {_id("topic", topic)}(["{topic}"])')
    for node in sorted(view):
        v = view[node]
        for topic in sorted(v.publishes):
            lines.append(f'    {_id("node", node)} --> {_id("topic", topic)}')
        for topic in sorted(v.subscribes):
            lines.append(f'    {_id("topic", topic)} --> {_id("node", node)}')
    servers = {s: n for n, v in view.items() for s in v.serves}
    action_servers = {a: n for n, v in view.items() for a in v.action_servers}
    if action_servers:
        lines.append(f'    {_id("node", CLIENTS)}[/"{CLIENTS}"/]')
        for action in sorted(action_servers):
            lines.append(f'    {_id("node", CLIENTS)} == "{action} (action)" ==> '
                         f'{_id("node", action_servers[action])}')
    for node in sorted(view):
        v = view[node]
        for service in sorted(v.calls):
            if service in servers and servers[service] != node:
                lines.append(f'    {_id("node", node)} -. "{service} (service)" .-> '
                             f'{_id("node", servers[service])}')
        for action in sorted(v.action_clients):
            if action in action_servers and action_servers[action] != node:
                lines.append(f'    {_id("node", node)} == "{action} (action)" ==> '
                             f'{_id("node", action_servers[action])}')
    return '\n'.join(lines) + '\n'


def replace_block(text: str, block: str, begin: str, end: str) -> str:
    """`text` with what lies between the marker lines `begin` and `end` replaced."""
    head, sep, rest = text.partition(begin)
    if not sep or end not in rest:
        raise ValueError(f'markers {begin!r} ... {end!r} not found')
    return head + begin + '\n' + block + end + rest.split(end, 1)[1]
