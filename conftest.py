"""Shared by every test directory.

The fixtures every package's tests use: Table 2.2 (`params`), the chapter's identification
sample as a plant (`plant`), and the chapter's numbers (`chapter`, from
../shared/reference/chapter-numbers.yaml beside the repository; skipped where it is not).
They import the packages when first used, not here: pytest_configure below must set the
environment before numpy loads.

With pytest-xdist (ros2_ws/test.sh runs one worker per core), each worker's DDS
participants stay on a ROS domain of their own, so two workers' graphs (same node and topic
names) never see each other. The domain is set before any test module imports rclpy;
subprocesses the tests start inherit it. And each worker's fits run in its own process
(IPMC_WORKERS=1, parallel.default_workers): a diagnosis on two worker processes beside
another test worker put four busy processes on two cores, and the graph tests' deadlines
(a bad config refused within 25 s) were missed; one BLAS thread each, for the same reason.
A test that is about worker processes asks for them by number.
"""
import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parent
CONFIG = REPO / 'config'
CHAPTER_NUMBERS = REPO.parent / 'shared' / 'reference' / 'chapter-numbers.yaml'


def pytest_configure(config):
    config.addinivalue_line('markers', 'long: takes minutes; run first (see below)')
    worker = os.environ.get('PYTEST_XDIST_WORKER')      # 'gw0', 'gw1', ... under xdist
    if worker:
        base = int(os.environ.get('ROS_DOMAIN_ID', '100'))
        os.environ['ROS_DOMAIN_ID'] = str(base + int(worker.removeprefix('gw')))
        os.environ.setdefault('IPMC_WORKERS', '1')
        for threads in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
            os.environ.setdefault(threads, '1')


@pytest.fixture(scope='session')
def params():
    from ipmc_sim.model.parameters import load_parameters
    return load_parameters(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml')


@pytest.fixture(scope='session')
def plant(params):
    from ipmc_sim.model.plant import Plant
    return Plant(params.identification_geometry, params)


@pytest.fixture(scope='session')
def chapter():
    if not CHAPTER_NUMBERS.exists():
        pytest.skip(f'chapter numbers not found at {CHAPTER_NUMBERS}')
    import yaml
    return yaml.safe_load(CHAPTER_NUMBERS.read_text())


def pytest_collection_modifyitems(config, items):
    """The tests marked `long` (diagnoses that run minutes) first, in their order, then the
    rest as collected: started last, the longest ran alone on one worker for minutes while
    the other had nothing left (a fresh run on 2026-12-25 ended so)."""
    items.sort(key=lambda item: item.get_closest_marker('long') is None)
