"""Gain schedule over the target displacement (chapter eqs. 2.21-2.23).

    K(r) = a ln(max(|r|, r_c)) + b     for K in Kp, Ki, Kd,

with r the reference displacement [m] and r_c the cut-off below which the gains are held at
their r_c values (300 um in the chapter: below it the low signal-to-noise ratio made the tuned
gains inconsistent, and Kp, Ki would grow without bound as r -> 0). Gains are floored at 0.
"""
from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from ipmc_common.checks import check_range

from .pid import Gains

# Eqs. 2.21-2.23, r in metres.
CHAPTER_COEFFICIENTS = {'kp': (-839.7, -3757.6), 'ki': (-808.0, -3560.2), 'kd': (84.73, 1038.1)}


@dataclass(frozen=True)
class LogGainSchedule:
    kp: tuple = CHAPTER_COEFFICIENTS['kp']   # (a [V/m], b [V/m])
    ki: tuple = CHAPTER_COEFFICIENTS['ki']   # (a, b) [V/(m s)]
    kd: tuple = CHAPTER_COEFFICIENTS['kd']   # (a, b) [V s/m]
    cutoff_m: float = 3e-4

    def __post_init__(self):
        check_range('cutoff_m', self.cutoff_m, 0.0, 0.1, 'm', low_open=True)
        for name in ('kp', 'ki', 'kd'):
            a, b = getattr(self, name)
            check_range(f'{name}_a', a, -1e6, 1e6, 'gain units')
            check_range(f'{name}_b', b, -1e7, 1e7, 'gain units')

    def gains(self, reference_m: float) -> Gains:
        x = math.log(max(abs(reference_m), self.cutoff_m))
        return Gains(*(max(0.0, a * x + b) for a, b in (self.kp, self.ki, self.kd)))


# How the line K = a ln(r) + b is drawn through the tuned gains: least squares (the
# chapter's), or Theil-Sen (the median of the slopes between every two targets, the
# intercept the median of K - a ln(r)), which one target tuned at low signal-to-noise
# ratio far off the others (a sweep on a noisy rig has them) does not drag.
FIT_METHODS = ('least_squares', 'theil_sen')


@dataclass(frozen=True)
class ScheduleFit:
    """A fit of K = a ln(r) + b to tuned gains, with its quality per gain."""

    schedule: LogGainSchedule
    r_squared: dict        # coefficient of determination per gain (1: perfect)
    rms: dict              # root-mean-square residual per gain [its unit]
    targets_m: tuple       # the targets that entered the fit
    method: str = 'least_squares'


def _line(x: np.ndarray, k: np.ndarray, method: str):
    if method == 'least_squares':
        a, b = np.polyfit(x, k, 1)
        return float(a), float(b)
    i, j = np.triu_indices(x.size, 1)
    distinct = x[j] != x[i]
    a = float(np.median((k[j] - k[i])[distinct] / (x[j] - x[i])[distinct]))
    return a, float(np.median(k - a * x))


def fit_log_schedule(targets_m: Sequence[float], gains: Sequence[Gains],
                     cutoff_m: float = 3e-4, method: str = 'least_squares') -> ScheduleFit:
    """Fit eqs. 2.21-2.23 to the gains tuned at `targets_m` [m], using the targets at or
    above the cut-off (below it the schedule holds its cut-off values, so they do not
    enter the fit, as in the chapter), by `method` (FIT_METHODS)."""
    if len(targets_m) != len(gains):
        raise ValueError('one set of gains per target')
    if method not in FIT_METHODS:
        raise ValueError(f"schedule_fit must be one of {', '.join(FIT_METHODS)}, got "
                         f'{method!r}')
    used = [(abs(r), g) for r, g in zip(targets_m, gains) if abs(r) >= cutoff_m * (1 - 1e-9)]
    if len(used) < 2:
        raise ValueError(f'a fit needs at least two targets at or above the cut-off '
                         f'{cutoff_m:g} m, got {len(used)}')
    x = np.log([r for r, _ in used])
    coefficients, r_squared, rms = {}, {}, {}
    for name in ('kp', 'ki', 'kd'):
        k = np.array([getattr(g, name) for _, g in used])
        a, b = _line(x, k, method)
        residual = k - (a * x + b)
        spread = float(np.sum((k - k.mean()) ** 2))
        coefficients[name] = (a, b)
        r_squared[name] = 1.0 - float(np.sum(residual ** 2)) / spread if spread else 1.0
        rms[name] = float(np.sqrt(np.mean(residual ** 2)))
    return ScheduleFit(LogGainSchedule(**coefficients, cutoff_m=cutoff_m), r_squared, rms,
                       tuple(r for r, _ in used), method)


def schedule_from_parameters(params) -> LogGainSchedule:
    """The schedule of a controller's parameters (schedule_kp_a, ...; schedule_parameters'
    inverse)."""
    return LogGainSchedule(**{name: (params[f'schedule_{name}_a'], params[f'schedule_{name}_b'])
                              for name in ('kp', 'ki', 'kd')},
                           cutoff_m=params['schedule_cutoff_m'])


def schedule_parameters(schedule: LogGainSchedule) -> dict:
    """The controller node's parameters for this schedule (schedule_kp_a, ...)."""
    params = {'schedule_cutoff_m': schedule.cutoff_m}
    for name in ('kp', 'ki', 'kd'):
        a, b = getattr(schedule, name)
        params[f'schedule_{name}_a'], params[f'schedule_{name}_b'] = a, b
    return params
