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
    start: np.ndarray        # (R,) index of every run's first sample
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
        return cls(held, lengths, lengths * sample_period_s, starts, levels, level_of_run,
                   float(sample_period_s))

    @property
    def samples(self) -> int:
        return int(self.start[-1] + self.length[-1])

    def per_run(self, per_level: np.ndarray) -> np.ndarray:
        """Values (..., L) given per |V| level along the last axis to (..., R) per run."""
        return np.take(per_level, self.level_of_run, axis=-1)

    def per_sample(self, per_run: np.ndarray) -> np.ndarray:
        """Repeat values (..., R) given per run along the last axis to (..., n) per sample."""
        if self.length.size == 1 and self.length[0] > 64:   # a long step: a view, no copy
            return np.broadcast_to(per_run, per_run.shape[:-1] + (int(self.length[0]),))
        return np.repeat(per_run, self.length, axis=-1)

    def at_starts(self, states: np.ndarray) -> np.ndarray:
        """States (..., n + 1) at every sample and after the last to (..., R + 1) at every
        run's start and after the last run."""
        return states[..., np.append(self.start, self.samples)]
