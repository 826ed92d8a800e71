"""Online IFT (chapter section 2.4.3.1): tuning while the rig does its normal job (pure).

The normal reference r repeats period after period. Every k-th period is not a normal
one: it is the gradient experiment, whose reference is r - y of the last normal period, and
after it the gains take a Gauss-Newton step. The price is that during those periods the
actuator does not follow r: `OnlineReport` measures how far it strays (J against r of every
period) and what that costs over the whole run against the normal periods alone.
A normal period that is unusable (unstable, or its J rose) takes the step back by the rule
the offline session uses (acceptance.py); a gradient period waits for a normal period run
with the gains in force.
"""
from dataclasses import dataclass, field
from typing import Callable, List

import numpy as np

from ipmc_common.checks import check_integer

from .acceptance import TuningStopped, retry, why_unusable
from .cost import tracking_cost
from .ift import IftError, gauss_newton_step
from .loop_record import LoopRecord
from .pid import PidConfig
from .reference import Reference
from .tuning import Request, TuningSettings


@dataclass
class Period:
    kind: str                 # 'normal' or 'gradient'
    gains: object             # Gains used in this period
    cost_vs_reference: float  # J of eq. 2.15 against the desired r [m^2]
    note: str = ''


@dataclass
class OnlineReport:
    every: int
    periods: List[Period] = field(default_factory=list)

    def mean_cost(self, kind=None) -> float:
        costs = [p.cost_vs_reference for p in self.periods if kind in (None, p.kind)]
        return float(np.mean(costs)) if costs else float('nan')

    @property
    def deviation_percent(self) -> float:
        """How much worse the whole run tracked r than its normal periods did [%]."""
        return 100.0 * (self.mean_cost() / self.mean_cost('normal') - 1.0)


def run_online(settings: TuningSettings, config: PidConfig, run: Callable[[Request], LoopRecord],
               periods: int, every: int, report: Callable[[Period], None] = None
               ) -> OnlineReport:
    """`periods` periods of the normal reference, every `every`-th a gradient experiment."""
    check_integer('online_every', every, 2, 10000)
    check_integer('online_periods', periods, every, 100000)
    s, report = settings, report or (lambda period: None)
    reference = s.normal_reference
    r = reference.sample(s.samples, 1.0 / s.sample_rate_hz)
    gains, steps = s.initial, s.step_sizes
    good = None          # (gains, J) of the last accepted normal period
    step = None          # the step taken from good's gains, until a normal period judges it
    retries = 0
    last_normal = None   # the last accepted normal period: what a gradient period replays
    out = OnlineReport(every)
    for p in range(periods):
        if (p + 1) % every == 0 and last_normal is not None and good[0] == gains:
            e = last_normal.error_m
            levels = Reference('levels', hold_s=1.0 / s.sample_rate_hz, levels_m=tuple(e))
            grad = run(Request('gradient', p, levels, gains, f'online_p{p}_gradient'))
            period = Period('gradient', gains, tracking_cost(r - grad.measurement_m))
            try:
                taken = gauss_newton_step(gains, config, e, grad.measurement_m, steps,
                                          s.max_change, None, s.effort_weight,
                                          last_normal.output_v, grad.output_v)
            except IftError as err:
                raise TuningStopped(f'period {p}: {err}') from err
            gains, step, retries = taken.gains, taken.step, 0
            period.note = f'step to Kp {gains.kp:.0f} Ki {gains.ki:.0f} Kd {gains.kd:.0f}'
        else:
            normal = run(Request('normal', p, reference, gains, f'online_p{p}_normal'))
            period = Period('normal', gains, s.criterion(normal))
            why = why_unusable(s, normal, good[1] if good else None)
            if why and good is None:
                raise TuningStopped(f'the initial gains are unstable: {why}')
            if why and step is not None:
                retries += 1
                again = retry(good[0], step, retries, steps, s.max_retries)
                gains, steps = again if again else (good[0], steps)
                step = step if again else None
                period.note = (f'{why}: back to the last good gains, '
                               + (f'{0.5 ** retries:g} of the step' if again else 'step dropped'))
            elif not why:
                good, step, last_normal = (gains, s.criterion(normal)), None, normal
        out.periods.append(period)
        report(period)
    return out
