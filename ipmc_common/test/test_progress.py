"""Progress: one line per stage off a terminal, a line rewritten in place on one, the time
left from the stage's own rate, nothing at all when silent."""
import io

from ipmc_common.progress import Progress


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_off_a_terminal_each_stage_prints_one_line_when_it_ends():
    clock, out = Clock(), io.StringIO()
    progress = Progress('diagnose', out, clock=clock)
    progress.stage('candidates', total=4)
    for k in range(1, 5):
        clock.now += 2.0
        progress.advance(k, f'fit {k}')
    assert out.getvalue() == ''                      # nothing while the stage runs
    progress.stage('refit', total=800, bounded=True)
    clock.now += 1.0
    progress.done()
    lines = out.getvalue().splitlines()
    assert lines == ['diagnose: candidates, 4 of 4, fit 4, done in 8.0 s, elapsed 8 s',
                     'diagnose: refit, 0 of at most 800, done in 1.0 s, elapsed 9 s']


def test_on_a_terminal_the_line_is_rewritten_with_the_time_left():
    clock, out = Clock(), Terminal()
    progress = Progress('calibrate', out, clock=clock)
    inner = progress.within('refit 1 of 2')
    inner.stage('circuit', total=10)
    clock.now += 3.0
    inner.advance(3)            # 1 s per step: 7 steps, 7 s left
    text = out.getvalue()
    assert '\r' in text and '\n' not in text
    assert text.split('\r')[-1].rstrip() == ('calibrate: refit 1 of 2: circuit, 3 of 10, '
                                              'about 7 s left, elapsed 3 s')
    inner.done()
    assert out.getvalue().endswith('\n')


def test_silent_prints_nothing():
    out = Terminal()
    progress = Progress('diagnose', out, enabled=False)
    progress.stage('x', total=2)
    progress.advance(1)
    progress.done()
    assert out.getvalue() == ''
