"""Whether a normal experiment is usable, and what a rejected step goes back to: the one
rule that offline (tuning.py) and online (online.py) IFT share (pure).

A normal experiment is unusable when the loop looks unstable (|e| beyond the bound, or the
output saturated most of the time) or, with reject_cost_increase, when its J rose above the
last accepted one. The step that led there is taken back: the last good gains plus half the
step, then a quarter, ... (0.5^retries in a row), the step sizes halving each time; after
max_retries the last good gains stay. Unusable initial gains (no step to take back) end the
session.
"""
from typing import Optional, Tuple

import numpy as np

from .ift import StepSizes
from .loop_record import LoopRecord
from .pid import Gains
from .signals import milli


class TuningStopped(Exception):
    """The session cannot go on (initial gains unusable, IFT refused the data)."""


def why_unusable(settings, normal: LoopRecord, last_good_cost_j: Optional[float]) -> str:
    """'' when the normal experiment can be used, else why not (for the user). `settings`:
    a TuningSettings (bound_m, unit, max_saturated_fraction, reject_cost_increase)."""
    error = normal.error_m
    worst = float(np.max(np.abs(error))) if np.all(np.isfinite(error)) else float('inf')
    if worst > settings.bound_m:
        return (f'|error| reached {milli(worst, settings.unit)} (bound '
                f'{milli(settings.bound_m, settings.unit)})')
    if normal.saturated_fraction > settings.max_saturated_fraction:
        return (f'output saturated {normal.saturated_fraction:.0%} of the time '
                f'(bound {settings.max_saturated_fraction:.0%})')
    cost = settings.criterion(normal)
    if (settings.reject_cost_increase and last_good_cost_j is not None
            and cost > last_good_cost_j):
        return (f'J rose to {cost:.4g} {settings.unit}^2 from {last_good_cost_j:.4g} '
                f'{settings.unit}^2')
    return ''


def retry(last_good: Gains, step, retries: int, step_sizes: StepSizes,
          max_retries: int) -> Optional[Tuple[Gains, StepSizes]]:
    """After the `retries`-th rejection in a row of the step taken from `last_good`: the
    gains to try next (last good + 0.5^retries step, kept >= 0) and the halved step sizes;
    None when max_retries are used up (the last good gains stay)."""
    if retries > max_retries:
        return None
    rho = np.array([last_good.kp, last_good.ki, last_good.kd])
    gains = Gains(*np.maximum(rho + 0.5 ** retries * np.asarray(step, dtype=float), 0.0))
    return gains, step_sizes.scaled(0.5)
