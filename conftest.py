"""Shared by every test directory: with pytest-xdist (ros2_ws/test.sh runs one worker per
core), each worker's DDS participants stay on a ROS domain of their own, so two workers'
graphs (same node and topic names) never see each other. The domain is set before any test
module imports rclpy; subprocesses the tests start inherit it."""
import os


def pytest_configure(config):
    worker = os.environ.get('PYTEST_XDIST_WORKER')      # 'gw0', 'gw1', ... under xdist
    if worker:
        base = int(os.environ.get('ROS_DOMAIN_ID', '100'))
        os.environ['ROS_DOMAIN_ID'] = str(base + int(worker.removeprefix('gw')))
