"""Progress of long work, on stderr (pure): the stage, how far it is, the time it has taken
and an estimate of the time it has left.

On a terminal one line is rewritten in place as the work advances (at most every
REFRESH_S); elsewhere (a log, CI, a pipe) each stage prints one line when it ends, so a
log reads as a list of what was done and how long it took. Never on stdout, which scripts
read for results; `Progress.silent()` (a CLI's --quiet) prints nothing.

    progress = Progress('diagnose')
    progress.stage('candidates', total=11)
    for k, fit in enumerate(fits, 1):
        progress.advance(k, fit.key)
    progress.done()

The estimate of the time left is the stage's own rate so far (elapsed / done * (total -
done)); a stage whose total is an upper bound (a fit's evaluation budget) says `at most`.
"""
import sys
import time
from typing import Optional, TextIO

REFRESH_S = 0.5


class Progress:
    """Progress lines of one job, stage after stage."""

    def __init__(self, job: str, stream: Optional[TextIO] = None, enabled: bool = True,
                 clock=time.monotonic):
        self.job = job
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.clock = clock
        self.started = clock()
        self.name: Optional[str] = None
        self.total: Optional[int] = None
        self.bounded = False
        self.stage_started = self.started
        self.count = 0
        self.detail = ''
        self.shown_at = -REFRESH_S
        self.live = enabled and bool(getattr(self.stream, 'isatty', lambda: False)())
        self.prefix = ''

    @classmethod
    def silent(cls) -> 'Progress':
        """One that prints nothing (--quiet, and the default of the pure functions)."""
        return cls('', enabled=False)

    def within(self, prefix: str) -> 'Progress':
        """The same job's lines, each stage name led by `prefix` (a refit's calibration
        stages: 'refit 2 of 3 sensor_delay: circuit')."""
        child = Progress(self.job, self.stream, self.enabled, self.clock)
        child.started, child.live, child.prefix = self.started, self.live, prefix + ': '
        return child

    def stage(self, name: str, total: Optional[int] = None, bounded: bool = False):
        """Start a stage (ending the one before) of `total` steps (None: unknown);
        `bounded`: the total is an upper bound, not a count."""
        self.done()
        self.name, self.total, self.bounded = self.prefix + name, total, bounded
        self.stage_started, self.count, self.detail = self.clock(), 0, ''
        self._show(force=True)

    def advance(self, count: Optional[int] = None, detail: str = ''):
        """`count` steps of the stage done (default: one more), `detail` what was last."""
        self.count = self.count + 1 if count is None else count
        self.detail = detail
        self._show()

    def done(self):
        """End the stage: on a terminal the line is closed, elsewhere it is printed."""
        if self.name is None or not self.enabled:
            self.name = None
            return
        if self.live:
            self._show(force=True)
            self.stream.write('\n')
        else:
            self.stream.write(self._line(final=True) + '\n')
        self.stream.flush()
        self.name = None

    def _show(self, force: bool = False):
        if not (self.enabled and self.live and self.name is not None):
            return
        now = self.clock()
        if not force and now - self.shown_at < REFRESH_S:
            return
        self.shown_at = now
        self.stream.write('\r' + self._line().ljust(79)[:160])
        self.stream.flush()

    def _line(self, final: bool = False) -> str:
        now = self.clock()
        in_stage = now - self.stage_started
        parts = [f'{self.job}: {self.name}']
        if self.total:
            parts.append(f'{self.count} of {"at most " if self.bounded else ""}{self.total}')
        elif self.count:
            parts.append(f'{self.count}')
        if self.detail:
            parts.append(self.detail)
        if final:
            parts.append(f'done in {in_stage:.1f} s')
        elif self.total and self.count:
            left = in_stage / self.count * max(self.total - self.count, 0)
            parts.append(f'about {"at most " if self.bounded else ""}{left:.0f} s left')
        parts.append(f'elapsed {now - self.started:.0f} s')
        return ', '.join(parts)
