"""Signals passed between model components over one interval of held input.

A component driven by a held input voltage produces, on each interval [t_k, t_k + h_k] (a
run of constant voltage, see runs.py), an output of the form

    y_k(s) = constant[k] + sum_j amplitude[j, k] * exp(rate[j, k] * s),   0 <= s <= h_k.

Passing this form on (rather than one value per sample) lets the next linear component be
discretised exactly, so results do not depend on the output rate.
"""
from dataclasses import dataclass

import numpy as np


def exprel(x: np.ndarray) -> np.ndarray:
    """(exp(x) - 1) / x, 1 at x = 0; accurate for every x because expm1 is (and several
    times faster than scipy.special.exprel)."""
    x = np.asarray(x, dtype=float)
    return np.divide(np.expm1(x), x, out=np.ones_like(x), where=x != 0.0)


@dataclass(frozen=True)
class ExponentialSegments:
    """One exponential sum per interval; shapes (n,), (J, n), (J, n); units of y."""

    constant: np.ndarray
    amplitude: np.ndarray
    rate: np.ndarray

    def scaled(self, factor: float) -> 'ExponentialSegments':
        return ExponentialSegments(self.constant * factor, self.amplitude * factor, self.rate)

    def integral(self, h) -> np.ndarray:
        """Integral over every interval of length h [s] (scalar or one per interval) [units
        of y times s], exact."""
        return h * (self.constant + (self.amplitude * exprel(self.rate * h)).sum(axis=0))

    def at_end(self, h) -> np.ndarray:
        """y at the end of every interval of length h [s] (scalar or one per interval), just
        before the next input takes over."""
        return self.constant + (self.amplitude * np.exp(self.rate * h)).sum(axis=0)
