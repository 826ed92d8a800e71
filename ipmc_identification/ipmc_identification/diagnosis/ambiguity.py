"""When two explanations fit the held-out data equally well (pure).

The best candidate A and another B, each fitted on the training blocks, are compared on
the held-out blocks by the difference of their BIC scores,

    Delta = chi2_B - chi2_A + (k_B - k_A) ln N,

chi2 the held-out residual's in noise units summed over every channel, k the number of
parameters, N the held-out samples. What the noise lets that comparison tell apart: the
held-out blocks (BLOCK_S seconds each, or the half second after a step, longer than the
residual's memory) are independent stretches of the recordings, so with d_b the
chi-square difference of block b (n_b samples, B blocks) Delta's variance is the sum over
the blocks of (d_b - n_b dbar)^2, dbar = sum d_b / sum n_b the difference per sample, times
B / (B - 1): a paired comparison of two non-nested models on held-out data (Vuong's test,
with blocks of unequal length as the independent units). B is as good an explanation as
A when it explains the residual itself (significant, every channel it changes explained)
and

    Delta <= AMBIGUITY_Z * SE.

A and B must be different effects: two forms of one effect (variants) fitting alike is no
ambiguity in the verdict.
"""
from dataclasses import dataclass
import math
from typing import Dict, List, Sequence

import numpy as np

# 2 standard errors: a one-sided 2.3% chance of calling ambiguous two explanations the
# data do tell apart by that much, were Delta normal.
AMBIGUITY_Z = 2.0
# Told apart, but by less than this: weakly decided (diagnose then also suggests the
# recording that would settle it).
WEAK_Z = 4.0


def held_blocks(models, held: Dict[str, np.ndarray]) -> List[tuple]:
    """(recording name, sample indices) of every contiguous held-out stretch."""
    out = []
    for m in models:
        mask = held[m.name]
        edges = np.flatnonzero(np.diff(mask.astype(int)) != 0) + 1
        for chunk in np.split(np.arange(mask.size), edges):
            if chunk.size and mask[chunk[0]]:
                out.append((m.name, chunk))
    return out


def block_chi2(models, predictions, blocks, noise) -> np.ndarray:
    """Chi-square of the residual in noise units, per held-out block, over every channel."""
    by_name = {m.name: m for m in models}
    out = np.zeros(len(blocks))
    for b, (name, index) in enumerate(blocks):
        m = by_name[name]
        for c, y in m.measured.items():
            r = (y[index] - predictions[name][c][index]) / noise[name, c]
            out[b] += float(np.sum(r[np.isfinite(r)] ** 2))
    return out


def block_sizes(models, blocks) -> np.ndarray:
    """Compared values per held-out block (samples times the channels measured there)."""
    by_name = {m.name: m for m in models}
    return np.array([sum(int(np.sum(np.isfinite(y[index])))
                         for y in by_name[name].measured.values())
                     for name, index in blocks], float)


@dataclass(frozen=True)
class Comparison:
    """Another candidate against the best, on the held-out blocks."""

    delta: float           # the best's BIC score less this one's
    std_error: float       # of delta, from the spread of the per-block differences
    blocks: int

    @property
    def z(self) -> float:
        """Delta in standard errors."""
        if self.std_error > 0:
            return self.delta / self.std_error
        return math.copysign(math.inf, self.delta) if self.delta else 0.0

    @property
    def told_apart(self) -> bool:
        return self.delta > AMBIGUITY_Z * self.std_error


def compare(best_chi2: np.ndarray, other_chi2: np.ndarray, best_k: int, other_k: int,
            log_n: float, sizes: np.ndarray = None) -> Comparison:
    """`best_chi2`, `other_chi2`: block_chi2 of the two candidates' predictions; `sizes`:
    the blocks' values compared (block_sizes; None: all alike)."""
    d = other_chi2 - best_chi2
    delta = float(np.sum(d)) + (other_k - best_k) * log_n
    b = d.size
    if b < 2:
        return Comparison(delta, math.inf, b)
    n = np.ones(b) if sizes is None else np.asarray(sizes, float)
    spread = d - n * (np.sum(d) / np.sum(n))
    return Comparison(delta, float(math.sqrt(np.sum(spread ** 2) * b / (b - 1))), b)


def rivals(best, others: Sequence, explains, models, blocks, noise, log_n) -> List[tuple]:
    """(candidate, Comparison) of each of `others` naming another effect than `best` and
    explaining the residual itself (`explains(candidate)`), best scoring first; one per
    effect (its best scoring form that explains). Those not told_apart make the verdict
    ambiguous."""
    best_chi2 = block_chi2(models, best.predictions, blocks, noise)
    sizes = block_sizes(models, blocks)
    out, seen = [], {best.augmentation.name}
    for c in sorted(others, key=lambda c: -c.score):
        name = c.augmentation.name
        if name in seen or not c.predictions or not explains(c):
            continue
        seen.add(name)
        out.append((c, compare(best_chi2, block_chi2(models, c.predictions, blocks, noise),
                               len(best.augmentation.parameters),
                               len(c.augmentation.parameters), log_n, sizes)))
    return out
