"""The IFT design criterion (chapter eq. 2.15)."""
import numpy as np


def tracking_cost(measurement_m, reference_m) -> float:
    """J = 1/(2N) sum_t (y_t - r_t)^2 [m^2] over the N samples."""
    y, r = np.asarray(measurement_m, dtype=float), np.asarray(reference_m, dtype=float)
    if y.shape != r.shape or y.size == 0:
        raise ValueError(f'measurement and reference must be non-empty and of one shape, '
                         f'got {y.shape} and {r.shape}')
    return float(np.sum((y - r) ** 2) / (2 * y.size))
