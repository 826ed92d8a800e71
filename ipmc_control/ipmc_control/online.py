"""Online IFT (chapter section 2.4.3.1): tuning while the rig does its normal job (pure).

The normal reference r repeats period after period. Every k-th period is not a normal
one: it is the gradient experiment, whose reference is r - y of the last normal period, and
after it the gains take a Gauss-Newton step. The price is that during those periods the
actuator does not follow r: `OnlineReport` measures how far it strays (J against r of every
period) and what that costs over the whole run against the normal periods alone.
A normal period that is unstable or whose J rose takes the step back at half the size,
as the offline session does (tuning.py).
"""
from dataclasses import dataclass, field
from typing import Callable, List

import numpy as np

from .errors import ConfigError
from .ift import IftError, gauss_newton_step
from .pid import Gains, PidConfig
from .reference import Reference
from .tuning import Outcome, Request, TuningSettings, TuningStopped


@dataclass
class Period:
    kind: str                 # 'normal' or 'gradient'
    gains: Gains              # used in this period
    cost_vs_reference: float  # 1/(2N) sum (y - r)^2 against the desired r [m^2]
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


def run_online(settings: TuningSettings, config: PidConfig, run: Callable[[Request], Outcome],
               periods: int, every: int, report: Callable[[Period], None] = None
               ) -> OnlineReport:
    """`periods` periods of the normal reference, every `every`-th a gradient experiment."""
    if not (isinstance(every, int) and 2 <= every <= 10000):
        raise ConfigError(f"'online_every' must be an integer in [2, 10000], got {every!r}")
    if not (isinstance(periods, int) and every <= periods <= 100000):
        raise ConfigError(f"'online_periods' must be an integer in [online_every, 1e5], "
                          f'got {periods!r}')
    s, report = settings, report or (lambda period: None)
    reference = s.normal_reference
    r = reference.sample(s.samples, 1.0 / s.sample_rate_hz)
    gains, steps = s.initial, s.step_sizes
    good = None                          # (gains, J, step) of the last accepted normal period
    last_normal = None                   # ... and its record: what the gradient period needs
    out = OnlineReport(every)
    for p in range(periods):
        # A gradient period needs a normal one run with the gains in force; after a step
        # was taken back, it waits for one.
        if (p + 1) % every == 0 and last_normal is not None and good[0] == gains:
            error = last_normal.measurement_m - last_normal.reference_m
            levels = Reference('levels', hold_s=1.0 / s.sample_rate_hz, levels_m=tuple(-error))
            grad = run(Request('gradient', p, levels, gains, f'online_p{p}_gradient'))
            period = Period('gradient', gains, 0.5 * float(np.mean((grad.measurement_m - r) ** 2)))
            try:
                step = gauss_newton_step(gains, config, error, grad.measurement_m, steps,
                                         s.max_change)
            except IftError as err:
                raise TuningStopped(f'period {p}: {err}') from err
            good = (good[0], good[1], step.step) if good else None
            gains = step.gains
            period.note = f'step to Kp {gains.kp:.0f} Ki {gains.ki:.0f} Kd {gains.kd:.0f}'
        else:
            normal = run(Request('normal', p, reference, gains, f'online_p{p}_normal'))
            error = normal.measurement_m - normal.reference_m
            cost = 0.5 * float(np.mean(error ** 2))
            period = Period('normal', gains, cost)
            worse = good is not None and s.reject_cost_increase and cost > good[1]
            unstable = (np.max(np.abs(error)) > s.bound_m
                        or np.mean(normal.saturated) > s.max_saturated_fraction)
            if (worse or unstable) and good is not None and good[2] is not None:
                steps = steps.scaled(0.5)
                back = np.array([good[0].kp, good[0].ki, good[0].kd]) + 0.5 * good[2]
                gains = Gains(*np.maximum(back, 0.0))
                good = (good[0], good[1], 0.5 * good[2])
                period.note = 'J rose or unstable: back to the last good gains, half the step'
            else:
                good, last_normal = (gains, cost, None), normal
        out.periods.append(period)
        report(period)
    return out
