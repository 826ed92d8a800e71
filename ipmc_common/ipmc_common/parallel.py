"""Worker processes for fits (pure): whole independent fits or runs (Workers.map: the
diagnosis's candidates, ipmc_control's studies), or the points of one fit's
finite-difference Jacobians (Workers.differences, for ipmc_identification's calibration).

One long fit among a few short ones leaves a core idle when whole fits are shared out
(a diagnose case refitting three candidates on two cores waits 60 s for the longest,
alone); the columns of a Jacobian are always many and alike, so a fit's evaluations are
shared evenly, and the fit ends as it would in one process: the same points, the same
arithmetic."""
from concurrent.futures import ProcessPoolExecutor
import importlib
import multiprocessing
import os
import pickle
import threading
import time
from typing import Callable, Iterator, List, Optional, Sequence

from threadpoolctl import threadpool_limits


def default_workers() -> int:
    """The cores this process may use, or IPMC_WORKERS where that is set (a batch job's
    share of a machine; the tests' runner gives each of its workers one)."""
    given = os.environ.get('IPMC_WORKERS', '')
    if given.isdigit() and int(given) >= 1:
        return int(given)
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:            # not on Linux
        return os.cpu_count() or 1


def _opener_gone(pid: int) -> bool:
    """Whether process `pid` has ended (on Linux a zombie has too: its parent may not reap
    it while it waits on pipes the workers hold)."""
    if os.path.exists('/proc/self/stat'):
        try:
            with open(f'/proc/{pid}/stat') as f:
                return f.read().rsplit(') ', 1)[1][:1] == 'Z'
        except FileNotFoundError:
            return True
    try:                                                # no /proc (macOS): ask the kernel
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        pass
    return False


def _end_with(opener_pid: int, period_s: float = 1.0):
    """Worker initializer: a thread that ends the worker once the process that opened the
    pool has ended. The workers are the forkserver's children, and the forkserver outlives
    a killed opener, so without this a diagnose killed with SIGTERM left its two workers
    computing their fits to the end (minutes, on both cores)."""
    def watch():
        while not _opener_gone(opener_pid):
            time.sleep(period_s)
        os._exit(1)
    threading.Thread(target=watch, name='end-with-opener', daemon=True).start()


def _import(modules) -> None:
    """Import each module; 'module:function' also calls the function (a warm-up)."""
    for name in modules:
        module, _, function = name.partition(':')
        loaded = importlib.import_module(module)
        if function:
            getattr(loaded, function)()


# In a worker: the function of the fit whose differences it takes now, by token. A fit's
# stages run one after another, so one is kept.
_SENT = {}


def _evaluate_sent(token: int, payload: bytes, points: list) -> list:
    function = _SENT.get(token)
    if function is None:
        function = pickle.loads(payload)
        _SENT.clear()
        _SENT[token] = function
    return [function(x) for x in points]


class Workers:
    """A process pool, or this process alone for one worker. forkserver: a fork of a process
    that already runs BLAS threads can deadlock.

    The workers run with one BLAS thread each (the variables are read when numpy loads,
    so they are set before the pool starts them and put back after). Left to itself each
    worker's OpenBLAS starts a thread per core, and with a worker per core the small
    matrices of these fits spend more time handing work between threads than computing:
    a benchmark case (sensor_delay, plain) took 73 s that way and 45 s with one thread.
    This process keeps one BLAS thread too while the pool is open: between its own calls
    (a fit's trust-region step) OpenBLAS's threads spin waiting for more, on the cores
    the workers are differencing on (a refit with its Jacobians shared out took 50 s so,
    34 s with one thread: the asymmetry case, plain, seed 0, alone)."""

    BLAS_THREADS = ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS')

    def __init__(self, workers: Optional[int] = None, preload: Sequence[str] = ()):
        """`preload`: modules the workers import as soon as they start (while this
        process sets its work up), not on their first task: importing the fits' modules
        takes seconds (scipy.optimize, numba); 'module:function' also calls the function
        (ipmc_sim.model.kernels:load_all loads the compiled kernels)."""
        self.workers = max(1, int(default_workers() if workers is None else workers))
        self.preload = tuple(preload)
        self.pool = None
        self.saved = {}
        self.blas_limit = None
        self._sent = None          # (owner, function, token, payload) last sent
        self._tokens = 0
        self._warming = []         # the preload tasks

    def __enter__(self):
        # One BLAS thread here too, with workers or without: a threaded SVD rounds
        # otherwise, and a fit's path (how many model runs, where it ends) would depend
        # on the cores (a diagnosis on one core took 155 runs where two took 237, and
        # scored otherwise); on these small matrices it is not faster either.
        self.blas_limit = threadpool_limits(limits=1, user_api='blas')
        if self.workers > 1:
            self.saved = {k: os.environ.get(k) for k in self.BLAS_THREADS}
            os.environ.update({k: '1' for k in self.BLAS_THREADS})
            self.pool = ProcessPoolExecutor(self.workers,
                                            mp_context=multiprocessing.get_context('forkserver'),
                                            initializer=_end_with, initargs=(os.getpid(),))
            if self.preload:
                # One task per worker, each starting its process (the pool starts them as
                # tasks come); nothing waits for them.
                self._warming = [self.pool.submit(_import, self.preload)
                                 for _ in range(self.workers)]
        return self

    def __exit__(self, *exc):
        if self.blas_limit is not None:
            self.blas_limit.restore_original_limits()
            self.blas_limit = None
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)
            self.pool = None
        for k, v in self.saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v

    def map(self, function: Callable, *columns) -> list:
        """[function(*args) for args in zip(*columns)], one call per task."""
        return list(self.imap(function, *columns))

    def imap(self, function: Callable, *columns) -> Iterator:
        """The same results, in order, each as soon as it and those before it are done
        (for progress reports)."""
        if self.pool is None or len(columns[0]) <= 1:
            return (function(*args) for args in zip(*columns))
        return self.pool.map(function, *columns)

    @property
    def differences(self) -> Optional[Callable]:
        """A map-like for a fit's finite differences (calibrate(differences=...)), or None
        in one process. The function carries the recordings (megabytes): it is pickled
        once and unpickled once per worker, and called again by the workers from their
        copy while it is the same object (a bound method of the same owner). So it must
        not change between calls, as a fit stage's objective does not; a new stage's is
        a new object, and is sent anew."""
        return None if self.pool is None else self._map_in_shares

    def _map_in_shares(self, function: Callable, points) -> List:
        # This process takes the first share itself (it would only wait), the workers the
        # others. The function is pickled once per fit stage and unpickled once per
        # worker (its token says whether the worker has it): sent and unpickled with every
        # Jacobian, a stage fitting the currents of nine recordings took twice as long on
        # two processes as on one.
        points = list(points)
        shares = min(self.workers, len(points))
        # Until the workers have started and imported what they preload (seconds), this
        # process takes the points alone rather than wait for them.
        if shares <= 1 or not all(f.done() for f in self._warming):
            return [function(x) for x in points]
        token, payload = self._payload_of(function)
        bounds = [round(k * len(points) / shares) for k in range(shares + 1)]
        futures = [self.pool.submit(_evaluate_sent, token, payload, points[a:b])
                   for a, b in zip(bounds[1:], bounds[2:])]
        mine = [function(x) for x in points[:bounds[1]]]
        return mine + [f for future in futures for f in future.result()]

    def _payload_of(self, function: Callable):
        """(token, pickled function), made once per function: a bound method's owner is
        the same object for every Jacobian of a stage (and held here, so that its id is
        not reused while the token stands)."""
        owner = getattr(function, '__self__', function)
        what = getattr(function, '__func__', None)
        if self._sent is None or self._sent[0] is not owner or self._sent[1] is not what:
            self._tokens += 1
            self._sent = (owner, what, self._tokens, pickle.dumps(function))
        return self._sent[2], self._sent[3]
