"""parallel.Workers: the results of the tasks, in order, whether run in worker processes or
in this one; and no worker left running when the process that opened them is killed."""
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from ipmc_common.parallel import Workers


def test_map_and_imap_give_each_task_s_result_in_order_in_workers_and_alone():
    bases, exponents = [2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0], [1, 2, 3, 4, 5, 6, 7]
    want = [math.pow(b, e) for b, e in zip(bases, exponents)]
    for n in (1, 2):
        with Workers(n) as workers:
            assert (workers.pool is None) == (n == 1)
            assert workers.map(math.pow, bases, exponents) == want
            results = workers.imap(math.pow, bases, exponents)
            assert next(results) == want[0]          # an iterator: results as they come
            assert [want[0]] + list(results) == want


def test_this_process_has_one_blas_thread_while_open_with_workers_or_without():
    # A threaded BLAS rounds differently from one thread: a fit's path would depend on the
    # cores. Restored on leaving.
    import numpy  # noqa: F401  (loads the BLAS that threadpoolctl then sees)
    from threadpoolctl import threadpool_info, threadpool_limits

    def blas_threads():
        return {lib['num_threads'] for lib in threadpool_info() if lib['user_api'] == 'blas'}
    with threadpool_limits(limits=2, user_api='blas'):
        before = blas_threads()
        for n in (1, 2):
            with Workers(n):
                assert blas_threads() == {1}
            assert blas_threads() == before


class Scaled:
    def __init__(self, factor):
        self.factor = factor

    def of(self, x):
        return (self.factor * x, os.getpid())


def test_differences_give_every_point_in_order_this_process_taking_a_share():
    points = [float(k) for k in range(7)]
    with Workers(2) as workers:
        first, second = Scaled(2.0), Scaled(3.0)
        results = workers.differences(first.of, points)
        assert [r[0] for r in results] == [2.0 * x for x in points]
        pids = [r[1] for r in results]
        assert pids[0] == os.getpid() and pids[-1] != os.getpid()   # both took a share
        # One stage's function is pickled once and kept by the workers; the next stage's
        # (another object) replaces it, never confused with it.
        token = workers._payload_of(first.of)[0]
        assert workers._payload_of(first.of)[0] == token
        assert [r[0] for r in workers.differences(second.of, points)] == \
            [3.0 * x for x in points]
        assert workers._payload_of(second.of)[0] != token


SLEEPER = '''
import os, sys, time
from ipmc_common.parallel import Workers

def nap(path):
    with open(path, 'w') as f:
        f.write(str(os.getpid()))
    time.sleep(120.0)

if __name__ == '__main__':
    with Workers(2) as workers:
        workers.map(nap, [sys.argv[1] + '.0', sys.argv[1] + '.1'])
'''


def _alive(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().split(') ')[1][0] != 'Z'          # a zombie has ended
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith('linux'),
                    reason='reads /proc to see the workers end')
def test_workers_end_when_the_process_that_opened_the_pool_is_killed(tmp_path):
    # Each worker sleeps 120 s in its task; the opener is killed with SIGTERM as soon as
    # both are in it. The workers must be gone within seconds, not at the end of the task.
    script = tmp_path / 'sleeper.py'
    script.write_text(SLEEPER)
    stem = tmp_path / 'pid'
    opener = subprocess.Popen([sys.executable, str(script), str(stem)],
                              env={**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)})
    files = [pathlib.Path(f'{stem}.{k}') for k in (0, 1)]
    deadline = time.monotonic() + 60.0
    while not all(f.exists() and f.read_text() for f in files):
        assert time.monotonic() < deadline, 'the workers did not start'
        assert opener.poll() is None, 'the opener ended on its own'
        time.sleep(0.1)
    pids = [int(f.read_text()) for f in files]
    assert all(map(_alive, pids))
    opener.send_signal(signal.SIGTERM)
    opener.wait(timeout=30)
    deadline = time.monotonic() + 15.0
    while any(map(_alive, pids)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(map(_alive, pids)), 'a worker outlived the opener'
