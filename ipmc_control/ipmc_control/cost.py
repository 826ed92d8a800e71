"""The IFT design criterion, eq. 2.15, in one place (pure).

    J = 1/(2N) sum_t e_t^2 [m^2],   e = r - y the control error over the N samples.

`tracking_cost` is the definition; `RunningCost` is the same sum kept sample by sample (the
recorder's J so far). Everything that reports a J calls one of the two.
"""
import numpy as np


def tracking_cost(error_m) -> float:
    """J of eq. 2.15 over the samples of `error_m` (r - y) [m^2]."""
    e = np.asarray(error_m, dtype=float)
    if e.ndim != 1 or e.size == 0:
        raise ValueError(f'the error must be a non-empty series, got shape {e.shape}')
    return float(np.sum(e * e) / (2 * e.size))


class RunningCost:
    """J of eq. 2.15 over the errors added so far (NaN before the first)."""

    def __init__(self):
        self.sum_of_squares = 0.0
        self.count = 0

    def add(self, error_m: float):
        self.sum_of_squares += error_m * error_m
        self.count += 1

    @property
    def value(self) -> float:
        return self.sum_of_squares / (2 * self.count) if self.count else float('nan')
