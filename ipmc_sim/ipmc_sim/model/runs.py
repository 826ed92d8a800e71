"""A held input series seen as runs of constant voltage.

While the voltage is constant every linear block of the model has constant coefficients,
so the blocks work out their exact transition over one sample period once per run (and
their element values once per distinct |V|), and kernels.py carries them from sample to
sample. A 60 s step at 1 kHz is then one set of coefficients and 60 000 multiply-adds; a
signal that changes every sample costs one set per sample.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Runs:
    """Runs of equal consecutive samples of a held series with sample period h."""

    voltage: np.ndarray      # (R,) held voltage of every run [V]
    length: np.ndarray       # (R,) number of samples in every run
    duration_s: np.ndarray   # (R,) length of every run [s]
    levels_v: np.ndarray     # (L,) distinct |V| over the runs, ascending [V]
    level_of_run: np.ndarray  # (R,) index into levels_v of every run
    sample_period_s: float   # h [s]

    @classmethod
    def of(cls, voltage: np.ndarray, sample_period_s: float) -> 'Runs':
        n = voltage.size
        starts = np.flatnonzero(np.concatenate([[True], voltage[1:] != voltage[:-1]]))
        lengths = np.diff(np.append(starts, n))
        held = voltage[starts]
        # Coefficients depend on |V| only: blocks work them out once per distinct level.
        levels, level_of_run = np.unique(np.abs(held), return_inverse=True)
        return cls(held, lengths, lengths * sample_period_s, levels, level_of_run,
                   float(sample_period_s))
