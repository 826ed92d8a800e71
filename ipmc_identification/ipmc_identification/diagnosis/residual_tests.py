"""Is a residual noise, or structure? (pure numpy)

The tests of MATLAB's `resid`, on held-out samples: the residual's autocorrelation (white
noise: every lag inside +-z/sqrt(N)) and its cross-correlation with the input voltage (a
model that used the input well leaves nothing correlated with it), each with a
portmanteau statistic (Ljung-Box) against its chi-square bound; then where: the residual's
mean per operating regime (voltage sign and level, time since the start of operation,
deflection size, current level) with its t statistic, and the time windows where the
residual's RMS stands out from the noise. And where the evidence is brief: the residual in
the TRANSIENT_S after each change of the input voltage, on its own (a beam mode or a
sensor lag rings for a fraction of a second after each step, invisible in the RMS of a
whole recording), its sum of squares in noise units against the chi-square bound of its
sample count at CONFIDENCE.

Residuals come in segments (the held-out blocks of each recording): lags never cross a
segment's end.
"""
from dataclasses import dataclass, field
import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.special import chdtri

MAX_LAG = 20
CONFIDENCE = 0.999          # of the portmanteau tests: a false alarm once in 1000 channels
T_LIMIT = 4.0               # |t| of a regime's mean residual that counts as structure
WINDOW_RMS = 3.0            # a window whose RMS is this many noise RMS is located
TRANSIENT_S = 0.5           # after each input change: where a mode or a lag shows [s]
TRANSIENT_MIN = 3           # samples after a change, at least (a 50 Hz lab's 0.5 s is 25)


@dataclass(frozen=True)
class Segment:
    """One stretch of consecutive held-out samples of one recording."""

    time_s: np.ndarray        # since the recording's start [s]
    residual: np.ndarray      # measured - predicted, in the channel's unit
    input_v: np.ndarray       # the voltage that drove each sample's reading [V]
    regimes: Dict[str, np.ndarray] = field(default_factory=dict)   # regime -> value per sample
    recording: str = ''       # its name, to say where a window lies
    # True on samples within TRANSIENT_S after a step of the input, where the caller knows
    # (a step at the segment's start, from rest, is not in its input); None: from input_v.
    after_change: Optional[np.ndarray] = None


@dataclass
class ChannelTest:
    """Results of the tests on one channel of one recording."""

    samples: int
    rms: float
    autocorrelation: List[float]
    cross_correlation: List[float]       # residual against input, lags 0..MAX_LAG
    bound: float                         # +- of a single lag at the test's confidence
    ljung_box: float
    ljung_box_limit: float
    cross_box: float
    cross_box_limit: float
    regimes: Dict[str, List[dict]]       # regime -> [{bin, samples, mean, t}]
    windows: List[Tuple[str, float, float]]   # (recording, start, end [s]) located
    transient_samples: int = 0           # samples within TRANSIENT_S after an input change
    transient_rms: float = math.nan      # the residual's RMS there [noise units]
    transient_limit: float = math.nan    # its largest RMS as noise, at CONFIDENCE

    @property
    def transient_quiet(self) -> bool:
        """The residual after the input changes is noise (True where there is none)."""
        return bool(not self.transient_samples or self.transient_rms <= self.transient_limit)

    @property
    def white(self) -> bool:
        return self.ljung_box <= self.ljung_box_limit

    @property
    def uncorrelated_with_input(self) -> bool:
        return self.cross_box <= self.cross_box_limit

    @property
    def structured_regimes(self) -> List[str]:
        return [f"{name} {b['bin']}" for name, bins in self.regimes.items() for b in bins
                if abs(b['t']) > T_LIMIT]

    @property
    def passes(self) -> bool:
        return (self.white and self.uncorrelated_with_input and not self.structured_regimes
                and self.transient_quiet)

    def as_dict(self) -> dict:
        clean = (lambda x: None if not math.isfinite(x) else round(float(x), 6))
        return {'samples': self.samples, 'rms': self.rms, 'white': self.white,
                'uncorrelated_with_input': self.uncorrelated_with_input,
                'passes': self.passes, 'ljung_box': clean(self.ljung_box),
                'ljung_box_limit': clean(self.ljung_box_limit),
                'cross_box': clean(self.cross_box), 'cross_box_limit': clean(self.cross_box_limit),
                'bound': clean(self.bound),
                'autocorrelation': [clean(x) for x in self.autocorrelation],
                'cross_correlation': [clean(x) for x in self.cross_correlation],
                'structured_regimes': self.structured_regimes,
                'regimes': self.regimes,
                'windows': window_list(self.windows),
                'transient': {'samples': self.transient_samples,
                              'rms': clean(self.transient_rms),
                              'limit': clean(self.transient_limit),
                              'quiet': self.transient_quiet}}


def window_list(windows) -> List[dict]:
    """Located windows for JSON: recording, start_s and end_s (its own time) each."""
    return [{'recording': name, 'start_s': start, 'end_s': end}
            for name, start, end in windows]


def _correlations(segments: Sequence[Segment], max_lag: int):
    """Normalised auto- and cross-correlations pooled over segments, and the pooled count."""
    r = [s.residual - np.mean(np.concatenate([t.residual for t in segments]))
         for s in segments]
    u = [s.input_v - np.mean(np.concatenate([t.input_v for t in segments])) for s in segments]
    n = sum(x.size for x in r)
    var_r = sum(float(x @ x) for x in r) / n
    var_u = sum(float(x @ x) for x in u) / n
    auto, cross = [], []
    for lag in range(1, max_lag + 1):
        auto.append(sum(float(x[lag:] @ x[:-lag]) for x in r if x.size > lag) / (n * var_r)
                    if var_r > 0 else 0.0)
    for lag in range(0, max_lag + 1):
        total = sum(float(x[lag:] @ v[:v.size - lag]) for x, v in zip(r, u) if x.size > lag)
        cross.append(total / (n * math.sqrt(var_r * var_u)) if var_r > 0 and var_u > 0
                     else 0.0)
    return np.array(auto), np.array(cross), n


def _regimes(segments: Sequence[Segment], noise_rms: float) -> Dict[str, List[dict]]:
    """Mean residual per bin of each regime, with t = mean / (noise / sqrt(n))."""
    out = {}
    names = sorted(set().union(*(s.regimes for s in segments)))
    residual = np.concatenate([s.residual for s in segments])
    for name in names:
        values = np.concatenate([s.regimes.get(name, np.full(s.residual.size, np.nan))
                                 for s in segments])
        ok = np.isfinite(values)
        if ok.sum() < 30:
            continue
        if name == 'voltage_sign':
            edges, labels = [-np.inf, -1e-9, 1e-9, np.inf], ['negative', 'zero', 'positive']
        else:
            q = np.quantile(values[ok], [1 / 3, 2 / 3])
            edges = [-np.inf, q[0], q[1], np.inf]
            labels = [f'<= {q[0]:.3g}', f'{q[0]:.3g} to {q[1]:.3g}', f'> {q[1]:.3g}']
        bins = []
        for lo, hi, label in zip(edges[:-1], edges[1:], labels):
            inside = ok & (values > lo) & (values <= hi)
            k = int(inside.sum())
            if k < 10:
                continue
            mean = float(residual[inside].mean())
            bins.append({'bin': label, 'samples': k, 'mean': mean,
                         't': mean / (noise_rms / math.sqrt(k)) if noise_rms > 0 else 0.0})
        out[name] = bins
    return out


def _windows(segments: Sequence[Segment], noise_rms: float, window_s: float):
    """(recording, start, end) of windows whose residual RMS exceeds WINDOW_RMS noise RMS,
    merged within a recording."""
    found = []
    for s in segments:
        if s.time_s.size < 2 or noise_rms <= 0:
            continue
        period = float(np.median(np.diff(s.time_s)))
        width = max(5, int(round(window_s / period)))
        if s.residual.size < width:
            continue
        power = np.convolve(s.residual ** 2, np.ones(width) / width, mode='valid')
        loud = np.flatnonzero(np.sqrt(power) > WINDOW_RMS * noise_rms)
        for i in loud:
            start, end = float(s.time_s[i]), float(s.time_s[i + width - 1])
            if found and found[-1][0] == s.recording and start <= found[-1][2] + period:
                found[-1] = (s.recording, found[-1][1], max(found[-1][2], end))
            else:
                found.append((s.recording, start, end))
    return found


def input_steps(input_v: np.ndarray, starts_with_step: bool = False) -> np.ndarray:
    """Sample indices where the input voltage steps (index 0 too with `starts_with_step`:
    a recording from rest that starts at the switch)."""
    steps = np.flatnonzero(np.abs(np.diff(input_v)) > 1e-6) + 1
    return np.r_[0, steps] if starts_with_step else steps


def aftermath_of(time_s: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Per sample, the ordinal (0, 1, ...) of the step whose aftermath it lies in (the
    latest: TRANSIENT_S of samples after it, at least TRANSIENT_MIN), -1 outside every
    one."""
    n = time_s.size
    out = np.full(n, -1)
    if not steps.size or n < 2:
        return out
    width = max(TRANSIENT_MIN, int(round(TRANSIENT_S / float(np.median(np.diff(time_s))))))
    latest = np.full(n, -1)
    latest[steps] = np.arange(steps.size)
    latest = np.maximum.accumulate(latest)
    since = np.arange(n) - steps[np.maximum(latest, 0)]
    inside = (latest >= 0) & (since < width)
    out[inside] = latest[inside]
    return out


def after_changes(segments: Sequence[Segment]) -> np.ndarray:
    """The residual [noise units if the segments are] within TRANSIENT_S (at least
    TRANSIENT_MIN samples) after each change of the input voltage, pooled."""
    parts = []
    for s in segments:
        inside = (s.after_change if s.after_change is not None
                  else aftermath_of(s.time_s, input_steps(s.input_v)) >= 0)
        parts.append(s.residual[inside])
    return np.concatenate(parts) if parts else np.zeros(0)


def transient_test(segments: Sequence[Segment], noise_rms: float) -> Tuple[int, float, float]:
    """(samples after an input change, their residual's RMS and its bound as noise, both
    in noise units): the bound sqrt(chi2_n(CONFIDENCE) / n)."""
    r = after_changes(segments)
    r = r[np.isfinite(r)]
    if not r.size or noise_rms <= 0:
        return 0, math.nan, math.nan
    return (int(r.size), float(np.sqrt(np.mean(r ** 2)) / noise_rms),
            float(math.sqrt(chdtri(r.size, 1.0 - CONFIDENCE) / r.size)))


def test_channel(segments: Sequence[Segment], noise_rms: float, max_lag: int = MAX_LAG,
                 window_s: float = 2.0) -> ChannelTest:
    """Every test on the held-out residual of one channel. `noise_rms`: what the residual
    would be were the model right (the training residual's RMS) [channel unit]."""
    auto, cross, n = _correlations(segments, max_lag)
    z = float(np.sqrt(chdtri(1, 1.0 - CONFIDENCE)))
    ljung = float(n * (n + 2) * np.sum(auto ** 2 / (n - np.arange(1, max_lag + 1))))
    cross_box = float(n * np.sum(cross ** 2))
    limit_auto = float(chdtri(max_lag, 1.0 - CONFIDENCE))
    limit_cross = float(chdtri(max_lag + 1, 1.0 - CONFIDENCE))
    residual = np.concatenate([s.residual for s in segments])
    return ChannelTest(samples=n, rms=float(np.sqrt(np.mean(residual ** 2))),
                       autocorrelation=list(map(float, auto)),
                       cross_correlation=list(map(float, cross)), bound=z / math.sqrt(n),
                       ljung_box=ljung, ljung_box_limit=limit_auto, cross_box=cross_box,
                       cross_box_limit=limit_cross, regimes=_regimes(segments, noise_rms),
                       windows=_windows(segments, noise_rms, window_s),
                       **dict(zip(('transient_samples', 'transient_rms', 'transient_limit'),
                                  transient_test(segments, noise_rms))))
