"""The model, studies and tools stay free of ROS so they can be reused offline."""
import ast
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
PURE = sorted((REPO / 'ipmc_sim' / 'ipmc_sim' / 'model').glob('*.py')) + [
    REPO / 'ipmc_sim' / 'ipmc_sim' / name
    for name in ('inputs.py', 'studies.py', 'experiment.py', 'report.py', 'rig.py')] + [
    REPO / 'ipmc_control' / 'ipmc_control' / f'{name}.py'
    for name in ("pid", "schedule", "reference", "cost", "checks", "errors", "experiment_file",
                 "rest", "ift", "tuning", "tuning_file", "online", "closed_loop", "metrics",
                 "chapter", "cli/rig_study")]
# Offline data tools: free of the ROS runtime, but they read and write bags.
BAG_TOOLS = [REPO / 'ipmc_control' / 'ipmc_control' / f'{name}.py' for name in ('bags', 'plots')]


def imported_modules(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


@pytest.mark.parametrize('path', PURE, ids=lambda p: p.name)
def test_pure_module_does_not_import_ros(path):
    ros = [m for m in imported_modules(path)
           if m.split('.')[0] in {'rclpy', 'ipmc_interfaces', 'std_msgs', 'rosbags', 'mcap'}]
    assert ros == []


@pytest.mark.parametrize('path', BAG_TOOLS, ids=lambda p: p.name)
def test_bag_tools_do_not_import_the_ros_runtime(path):
    assert [m for m in imported_modules(path) if m.split('.')[0] in {'rclpy', 'ipmc_interfaces'}] == []


def test_model_modules_read_no_clock():
    for path in (REPO / 'ipmc_sim' / 'ipmc_sim' / 'model').glob('*.py'):
        assert 'time' not in set(m.split('.')[0] for m in imported_modules(path)), path.name
