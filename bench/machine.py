"""How busy the machine is, for the benches.

A bench refuses to start on a busy machine (1-minute load average above MAX_IDLE_LOAD;
`--allow-busy` or IPMC_BENCH_ALLOW_BUSY=1 times anyway, with a warning). While it runs, the
load average counts the bench's own processes too, so each timed phase also measures what
the processes outside the bench's process tree took (their CPU ticks in /proc, over the
phase's wall time; processes born and gone within the phase are not seen). Every timing
line ends with both; a phase in which other processes took more than MAX_OTHER_CORES is
flagged BUSY.
"""
import os
import sys
import time

MAX_IDLE_LOAD = 0.5     # 1-minute load average above which the machine counts as busy
MAX_OTHER_CORES = 0.2   # CPU (in cores) other processes may take during a timed phase
_TICK_S = 1.0 / os.sysconf('SC_CLK_TCK')


def _processes():
    """{pid: (parent pid, CPU ticks used so far)} of every process."""
    out = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat') as f:
                text = f.read()
        except OSError:
            continue                                # gone meanwhile
        fields = text[text.rindex(')') + 2:].split()
        out[int(entry)] = (int(fields[1]), int(fields[11]) + int(fields[12]))
    return out


def _descendants(processes, root: int):
    children = {}
    for pid, (parent, _) in processes.items():
        children.setdefault(parent, []).append(pid)
    tree, todo = set(), [root]
    while todo:
        pid = todo.pop()
        tree.add(pid)
        todo.extend(children.get(pid, ()))
    return tree


class Phase:
    """`with Phase() as phase: ...` then `phase.report()`: load average and the CPU the
    rest of the machine took meanwhile."""

    def __enter__(self):
        self.start_s, self.before = time.monotonic(), _processes()
        return self

    def __exit__(self, *exc):
        wall = max(time.monotonic() - self.start_s, 1e-9)
        after = _processes()
        ours = _descendants(self.before, os.getpid()) | _descendants(after, os.getpid())
        ticks = sum(after[pid][1] - self.before[pid][1] for pid in after
                    if pid in self.before and pid not in ours)
        self.other_cores = ticks * _TICK_S / wall
        return False

    def report(self) -> str:
        one, five, fifteen = os.getloadavg()
        flag = ' BUSY: figures unreliable' if self.other_cores > MAX_OTHER_CORES else ''
        return (f'load {one:.2f} {five:.2f} {fifteen:.2f}, other processes '
                f'{self.other_cores:.2f} cores{flag}')


def load_report() -> str:
    one, five, fifteen = os.getloadavg()
    return f'load {one:.2f} {five:.2f} {fifteen:.2f}'


def require_idle():
    """Exit when the 1-minute load average says other work is running, unless allowed."""
    one = os.getloadavg()[0]
    allowed = '--allow-busy' in sys.argv or os.environ.get('IPMC_BENCH_ALLOW_BUSY') == '1'
    if '--allow-busy' in sys.argv:
        sys.argv.remove('--allow-busy')
    if one > MAX_IDLE_LOAD:
        message = (f'the machine is busy (load average {one:.2f} > {MAX_IDLE_LOAD}): stop '
                   'other work first, or time anyway with --allow-busy')
        if not allowed:
            sys.exit(f'bench: {message}')
        print(f'bench: WARNING: {message}', file=sys.stderr)
    print(f'bench: starting on an idle machine ({load_report()})', flush=True)
