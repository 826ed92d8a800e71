"""Gain schedule over the target displacement (chapter eqs. 2.21-2.23).

    K(r) = a ln(max(|r|, r_c)) + b     for K in Kp, Ki, Kd,

with r the reference displacement [m] and r_c the cut-off below which the gains are held at
their r_c values (300 um in the chapter: below it the low signal-to-noise ratio made the tuned
gains inconsistent, and Kp, Ki would grow without bound as r -> 0). Gains are floored at 0.
"""
from dataclasses import dataclass
import math

from .checks import check_range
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
