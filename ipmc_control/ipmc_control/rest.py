"""Is a real rig at rest? (pure; the experiment runner asks before every experiment)."""
import math


def at_rest(readings, window_s: float, tolerance_m: float) -> bool:
    """readings: (time [s], displacement [m]) over at least 90% of window_s; at rest when
    the mean of the first half and of the second half differ by at most tolerance_m."""
    values = [(t, y) for t, y in readings if math.isfinite(y)]
    if len(values) < 4 or values[-1][0] - values[0][0] < 0.9 * window_s:
        return False
    half = len(values) // 2
    first = sum(y for _, y in values[:half]) / half
    second = sum(y for _, y in values[half:]) / (len(values) - half)
    return abs(second - first) <= tolerance_m
