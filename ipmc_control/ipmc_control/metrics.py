"""Step-response figures of a recorded run, per set-point change (pure).

For each change of the reference from r0 to r1 at t0 (until the next change):
  overshoot [%]  = 100 max(0, max over the segment of (y - r1) sign(r1 - r0)) / |r1 - r0|;
  settling [s]   = time from t0 until y stays within the band around r1 for the rest of the
                   segment (band = max(band_fraction |r1 - r0|, band_min_m)); NaN if never.
"""
from dataclasses import dataclass
from typing import List

import numpy as np


@dataclass(frozen=True)
class StepFigures:
    time_s: float
    from_m: float
    to_m: float
    overshoot_percent: float
    settling_s: float


def step_figures(t_s, reference_m, measurement_m, band_fraction: float = 0.05,
                 band_min_m: float = 10e-6) -> List[StepFigures]:
    t, r, y = (np.asarray(a, dtype=float) for a in (t_s, reference_m, measurement_m))
    changes = list(np.flatnonzero(np.diff(r) != 0.0) + 1)
    if r.size and r[0] != 0.0:
        changes = [0] + changes                 # a step from rest at t = 0
    figures = []
    for n, start in enumerate(changes):
        end = changes[n + 1] if n + 1 < len(changes) else r.size
        r0 = r[start - 1] if start > 0 else 0.0
        r1, size = r[start], abs(r[start] - (r[start - 1] if start > 0 else 0.0))
        seg_t, seg_y = t[start:end], y[start:end]
        direction = np.sign(r1 - r0)
        overshoot = 100.0 * max(0.0, float(np.max((seg_y - r1) * direction))) / size
        band = max(band_fraction * size, band_min_m)
        outside = np.flatnonzero(np.abs(seg_y - r1) > band)
        if outside.size == 0:
            settling = 0.0
        elif outside[-1] + 1 < seg_t.size:
            settling = float(seg_t[outside[-1] + 1] - t[start])
        else:
            settling = float('nan')
        figures.append(StepFigures(float(t[start]), float(r0), float(r1), overshoot, settling))
    return figures
