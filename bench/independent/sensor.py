"""The laser between the strip and the CSV: its signal path (a transport delay, a lag, an
averaging window), beyond-library faults (zero creep, play in the mount), then its noise and
resolution. Everything here acts on the displacement reading only."""
import numpy as np

from .effects import SensorPath
from .mechanics import first_order


def delayed(y: np.ndarray, dt: float, delay_s: float) -> np.ndarray:
    """y(t - d) on a uniform grid, linear between points; before the recording the strip
    was where it is at its start."""
    t = np.arange(y.size) * dt
    return np.interp(t - delay_s, t, y, left=y[0])


def averaged(y: np.ndarray, dt: float, window_s: float) -> np.ndarray:
    """The mean of y over the last `window_s` (y held at y[0] before the start)."""
    t = np.arange(y.size) * dt
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * dt)])
    back = t - window_s
    before = np.where(back < 0, back * y[0], 0.0)      # the constant y[0] before t = 0
    cum_back = np.interp(np.maximum(back, 0.0), t, cum) + before
    return (cum - cum_back) / window_s


def played(y: np.ndarray, play_m: float, start_m: float) -> np.ndarray:
    """A backlash (play) of +-b between the strip's motion and the laser's reading."""
    out = np.empty_like(y)
    r = start_m
    for k, v in enumerate(y):
        if v - r > play_m:
            r = v - play_m
        elif r - v > play_m:
            r = v + play_m
        out[k] = r
    return out


def sensor_signal(y: np.ndarray, dt: float, path: SensorPath, play_state):
    """The reading before noise on the fine grid, and the mount's state at the end."""
    if path is None:
        return y, play_state
    out = y
    if path.delay_s > 0:
        out = delayed(out, dt, path.delay_s)
    if path.lag_s > 0:
        out = first_order(out, dt, path.lag_s, out[0])
    if path.average_s > 0:
        out = averaged(out, dt, path.average_s)
    if path.play_m > 0:
        start = out[0] if play_state is None else play_state
        out = played(out, path.play_m, start)
        play_state = float(out[-1])
    return out, play_state


def zero_offset_m(path: SensorPath, session_t_s: np.ndarray) -> np.ndarray:
    """The laser's zero creeping with the session's wall time (a warming head)."""
    if path is None or (path.creep_amplitude_m == 0 and path.creep_rate_m_per_s == 0):
        return np.zeros_like(session_t_s)
    return (path.creep_amplitude_m * (1.0 - np.exp(-session_t_s / path.creep_tau_s))
            + path.creep_rate_m_per_s * session_t_s)


def measured(x: np.ndarray, rng: np.random.Generator, noise_std: float,
             resolution: float) -> np.ndarray:
    """White Gaussian noise, then quantisation to the instrument's step (0: none)."""
    out = x + rng.normal(0.0, noise_std, x.shape) if noise_std > 0 else np.array(x, float)
    if resolution > 0:
        out = np.round(out / resolution) * resolution
    return out
