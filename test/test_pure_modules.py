"""The model, the control maths, the studies and the tools stay free of ROS, so they can be
unit tested and reused offline (a notebook, a script on a laptop without ROS).

Every module of the packages is pure unless it is listed below as ROS-facing (nodes, the
CLIs that talk to nodes, the message adapters). Imports are followed transitively through
the project's own modules, relative ones included, wherever they sit (inside a function
too): a pure module must not reach ROS through a helper.
"""
import ast
import pathlib
import re

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ('ipmc_common', 'ipmc_recordings', 'ipmc_sim', 'ipmc_identification', 'ipmc_driver',
            'ipmc_control')

# Modules that talk to ROS, by path under REPO.
ROS_FACING = {
    'ipmc_common/ipmc_common/ros/__init__.py', 'ipmc_common/ipmc_common/ros/node.py',
    'ipmc_common/ipmc_common/ros/params.py', 'ipmc_common/ipmc_common/ros/qos.py',
    'ipmc_common/ipmc_common/ros/messages.py', 'ipmc_common/ipmc_common/cli/graph_diagram.py',
    'ipmc_recordings/ipmc_recordings/cli/import_csv.py',
    'ipmc_recordings/ipmc_recordings/replay_node.py',
    'ipmc_sim/ipmc_sim/nodes/plant_node.py',
    'ipmc_driver/ipmc_driver/driver_node.py', 'ipmc_driver/ipmc_driver/driver_lifecycle.py',
    'ipmc_control/ipmc_control/controller_node.py',
    'ipmc_control/ipmc_control/recorder_node.py',
    'ipmc_control/ipmc_control/experiment_runner_node.py',
    'ipmc_control/ipmc_control/ift_supervisor_node.py',
    'ipmc_control/ipmc_control/stepper_sequencer_node.py',
    'ipmc_control/ipmc_control/ros_calls.py',
    'ipmc_control/ipmc_control/cli/actions.py',
    'ipmc_control/ipmc_control/cli/run_experiment.py',
    'ipmc_control/ipmc_control/cli/run_stepper.py',
    'ipmc_control/ipmc_control/cli/tune.py',
    'ipmc_control/ipmc_control/cli/sweep.py',
    'ipmc_control/ipmc_control/cli/compare.py',
    'ipmc_control/ipmc_control/cli/wait_for_graph.py',
}
# The one layer that reads and writes bags (with rosbags and mcap, not the ROS runtime).
# Pure modules may use it: a bag is data.
BAG_TOOLS = {'ipmc_recordings/ipmc_recordings/bags.py',
             'ipmc_recordings/ipmc_recordings/bag_recording.py'}

ROS_NAMES = re.compile(r'^(rclpy|rcl_.*|rcutils|rmw.*|rosidl.*|rpyutils|ament_.*|launch.*|'
                       r'builtin_interfaces|rosgraph_msgs|tf2.*|message_filters|'
                       r'ipmc_interfaces|.*_msgs|.*_srvs|.*_interfaces)$')
BAG_NAMES = re.compile(r'^(rosbags|mcap|mcap_ros2)$')


def module_file(name: str):
    """The repo file of an ipmc module name, or None for anything else."""
    parts = name.split('.')
    if parts[0] not in PACKAGES:
        return None
    base = REPO / parts[0] / pathlib.Path(*parts)
    for candidate in (base.with_suffix('.py'), base / '__init__.py'):
        if candidate.exists():
            return candidate
    return None


def imports_of(path: pathlib.Path):
    """Absolute module names imported by `path`, relative imports resolved."""
    package = path.relative_to(REPO).parts[1:-1]        # e.g. ('ipmc_control', 'cli')
    if path.name == '__init__.py':
        package = package                               # its own package
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(package[:len(package) - node.level + 1])
                module = '.'.join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            yield module
            for alias in node.names:                    # `from . import inputs`
                yield f'{module}.{alias.name}'


def reachable(path: pathlib.Path, stop_at=()):
    """(file, imported name) for every import reachable from `path` through ipmc modules,
    not entering the modules in `stop_at` (paths relative to REPO)."""
    seen, todo = set(), [path]
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        for name in imports_of(current):
            target = module_file(name)
            if target is not None:
                if str(target.relative_to(REPO)) not in stop_at:
                    todo.append(target)
            elif name.split('.')[0] not in PACKAGES:
                yield current, name


def package_modules():
    for pkg in PACKAGES:
        yield from sorted((REPO / pkg / pkg).rglob('*.py'))


PURE = [p for p in package_modules()
        if str(p.relative_to(REPO)) not in ROS_FACING | BAG_TOOLS]


def relative(path):
    return str(path.relative_to(REPO))


def test_the_lists_name_existing_modules():
    assert all((REPO / p).exists() for p in ROS_FACING | BAG_TOOLS)


@pytest.mark.parametrize('path', PURE, ids=relative)
def test_pure_module_reaches_no_ros(path):
    found = sorted({f'{relative(f)} imports {name}' for f, name in reachable(path, BAG_TOOLS)
                    if ROS_NAMES.match(name.split('.')[0]) or BAG_NAMES.match(name.split('.')[0])})
    assert found == []


@pytest.mark.parametrize('path', sorted(REPO / p for p in BAG_TOOLS), ids=relative)
def test_bag_tools_reach_no_ros_runtime(path):
    found = sorted({f'{relative(f)} imports {name}' for f, name in reachable(path)
                    if ROS_NAMES.match(name.split('.')[0])})
    assert found == []


def test_the_check_sees_a_ros_import_through_a_relative_helper(tmp_path, monkeypatch):
    # A pure-looking module whose helper, imported relatively, imports rclpy inside a
    # function: the walk must report it.
    pkg = tmp_path / 'ipmc_control' / 'ipmc_control'
    pkg.mkdir(parents=True)
    (pkg / 'helper.py').write_text('def f():\n    import rclpy.node\n')
    (pkg / 'looks_pure.py').write_text('from .helper import f\n')
    monkeypatch.setattr(__import__(__name__), 'REPO', tmp_path)
    found = [name for _, name in reachable(pkg / 'looks_pure.py')]
    assert 'rclpy.node' in found


def test_model_modules_read_no_clock():
    for path in (REPO / 'ipmc_sim' / 'ipmc_sim' / 'model').glob('*.py'):
        assert 'time' not in {name.split('.')[0] for name in imports_of(path)}, path.name
