"""How busy the machine is, for the benches: every timing is printed beside the load
average, and a bench refuses to time a busy machine (other processes' load, not the code,
would set the figures). `--allow-busy` on a bench's command line (or IPMC_BENCH_ALLOW_BUSY=1)
times anyway, with a warning on every line."""
import os
import sys

MAX_IDLE_LOAD = 0.5     # 1-minute load average above which the machine counts as busy


def load_averages():
    return os.getloadavg()


def load_report() -> str:
    one, five, fifteen = load_averages()
    busy = ' BUSY: figures unreliable' if one > MAX_IDLE_LOAD else ''
    return f'load {one:.2f} {five:.2f} {fifteen:.2f}{busy}'


def require_idle():
    """Exit when the 1-minute load average says other work is running, unless allowed."""
    one = load_averages()[0]
    allowed = '--allow-busy' in sys.argv or os.environ.get('IPMC_BENCH_ALLOW_BUSY') == '1'
    if one > MAX_IDLE_LOAD:
        message = (f'the machine is busy (load average {one:.2f} > {MAX_IDLE_LOAD}): stop '
                   'other work first, or time anyway with --allow-busy')
        if not allowed:
            sys.exit(f'bench: {message}')
        print(f'bench: WARNING: {message}', file=sys.stderr)
    if '--allow-busy' in sys.argv:
        sys.argv.remove('--allow-busy')
