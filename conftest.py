"""Shared by every test directory: with pytest-xdist (ros2_ws/test.sh runs one worker per
core), each worker's DDS participants stay on a ROS domain of their own, so two workers'
graphs (same node and topic names) never see each other. The domain is set before any test
module imports rclpy; subprocesses the tests start inherit it. And each worker's fits run
in its own process (IPMC_WORKERS=1, parallel.default_workers): a diagnosis on two worker
processes beside another test worker put four busy processes on two cores, and the graph
tests' deadlines (a bad config refused within 25 s) were missed; one BLAS thread each, for
the same reason (set before numpy loads). A test that is about worker processes asks for
them by number."""
import os


def pytest_configure(config):
    worker = os.environ.get('PYTEST_XDIST_WORKER')      # 'gw0', 'gw1', ... under xdist
    if worker:
        base = int(os.environ.get('ROS_DOMAIN_ID', '100'))
        os.environ['ROS_DOMAIN_ID'] = str(base + int(worker.removeprefix('gw')))
        os.environ.setdefault('IPMC_WORKERS', '1')
        for threads in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
            os.environ.setdefault(threads, '1')
