"""A held input series seen as runs of constant voltage.

While the voltage is constant every linear block of the model has constant coefficients, so
one exact transition covers a whole run however many samples it holds. The blocks step from
run start to run start (`held_states`), then fill in the samples inside each run in closed
form from the run's start. A 60 s step at 1 kHz is then one run, not 60 000 steps; a signal
that changes every sample costs what a per-sample discretisation costs.
"""
from dataclasses import dataclass
from typing import Callable, Tuple

import numpy as np

from .lti import affine_scan


@dataclass(frozen=True)
class Runs:
    """Runs of equal consecutive samples of a held series with sample period h."""

    voltage: np.ndarray      # (R,) held voltage of every run [V]
    length: np.ndarray       # (R,) number of samples in every run
    duration_s: np.ndarray   # (R,) length of every run [s]
    offset_s: np.ndarray     # (n,) time of each sample since the start of its run [s]
    levels_v: np.ndarray     # (L,) distinct |V| over the runs, ascending [V]
    level_of_run: np.ndarray  # (R,) index into levels_v of every run

    @classmethod
    def of(cls, voltage: np.ndarray, sample_period_s: float) -> 'Runs':
        n = voltage.size
        starts = np.flatnonzero(np.concatenate([[True], voltage[1:] != voltage[:-1]]))
        lengths = np.diff(np.append(starts, n))
        offset = (np.arange(n) - np.repeat(starts, lengths)) * sample_period_s
        held = voltage[starts]
        # Coefficients depend on |V| only: blocks work them out once per distinct level.
        levels, level_of_run = np.unique(np.abs(held), return_inverse=True)
        return cls(held, lengths, lengths * sample_period_s, offset, levels, level_of_run)

    @property
    def one_per_sample(self) -> bool:
        return self.voltage.size == self.offset_s.size

    def per_run(self, per_level: np.ndarray) -> np.ndarray:
        """Values (..., L) given per |V| level along the last axis to (..., R) per run."""
        return np.take(per_level, self.level_of_run, axis=-1)

    def per_sample(self, per_run: np.ndarray) -> np.ndarray:
        """Repeat values (..., R) given per run along the last axis to (..., n) per sample."""
        if self.length.size == 1 and self.offset_s.size > 64:   # a long step: a view, no copy
            return np.broadcast_to(per_run, per_run.shape[:-1] + (self.offset_s.size,))
        return np.repeat(per_run, self.length, axis=-1)


def held_states(step: Callable[[np.ndarray], Tuple[np.ndarray, np.ndarray]],
                fill: Callable[[np.ndarray], np.ndarray], runs: Runs, x0: np.ndarray):
    """States of one linear block from x0 at the first sample.

    step(duration) gives the exact affine map x -> Phi x + g over each whole run;
    fill(x_at_run_starts) gives the state at every sample, in closed form from its run start.
    Returns the states (2, R + 1) at every run start and after the last run, and (2, n + 1)
    at every sample and after the last.
    """
    at_run_starts = affine_scan(*step(runs.duration_s), x0)
    if runs.one_per_sample:
        return at_run_starts, at_run_starts
    at_samples = fill(at_run_starts[:, :-1])
    return at_run_starts, np.concatenate([at_samples, at_run_starts[:, -1:]], axis=1)
