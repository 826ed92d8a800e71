"""Figures of one recorded experiment (pure): what `analyze` reports.

Closed loop (a LoopRecord, the controller's samples, e = r - y):
  J              eq. 2.15, sum(e^2) / 2N [m^2];
  per set-point change (metrics.step_figures): overshoot [%], settling time into the band
                 [s], and steady-state error = mean e over the last STEADY_FRACTION of the
                 time until the next change [m];
  per reference segment: RMS of e [m]. A segment is the time between two set-point changes;
                 for a sine reference (from the bag's description) one period;
  control effort: RMS and peak |u| [V], and total variation sum |u_k+1 - u_k| [V] (large
                 when the output chatters).
Any recording with voltage and current:
  electrical energy E = sum over samples of V_k (I_k + I_k+1)/2 (t_k+1 - t_k) [J], V_k the
                 voltage held from t_k on; `energy_in_j` sums only intervals where the strip
                 took energy. At 10 Hz the current spike right after a voltage step falls
                 between samples: E is a lower bound there.
Open loop: the closed-loop fields are None.
"""
from dataclasses import asdict, dataclass
import math
from typing import List, Optional

from ipmc_recordings.recording import Recording
import numpy as np

from .loop_record import LoopRecord
from .metrics import step_figures

STEADY_FRACTION = 0.1
CHATTER_JUMP_V = 1.0
CHATTER_WINDOW = 5
CONTINUOUS_FRACTION = 0.2     # a reference changing on more samples than this is continuous


@dataclass(frozen=True)
class StepAnalysis:
    time_s: float                 # of the set-point change, since the start [s]
    from_m: float
    to_m: float
    overshoot_percent: float
    settling_s: float             # NaN: did not settle before the next change
    steady_state_error_m: float


@dataclass(frozen=True)
class SegmentAnalysis:
    start_s: float
    end_s: float
    reference_m: float            # mean reference over the segment [m]
    rms_error_m: float


@dataclass(frozen=True)
class ExperimentAnalysis:
    id: str
    samples: int
    duration_s: float
    cost_j: Optional[float]                  # [m^2]
    steps: List[StepAnalysis]
    segments: List[SegmentAnalysis]
    voltage_rms_v: float
    voltage_peak_v: float
    voltage_variation_v: float
    energy_j: Optional[float]                # net electrical energy into the strip [J]
    energy_in_j: Optional[float]
    mean_power_w: Optional[float]
    # Chatter of a closed loop (None in open loop): the fraction of samples at which the
    # voltage jumps by more than CHATTER_JUMP_V, and the RMS of the displacement about its
    # centred CHATTER_WINDOW-sample moving mean (sample-to-sample oscillation) [m].
    voltage_jump_fraction: Optional[float] = None
    oscillation_rms_m: Optional[float] = None

    def as_dict(self) -> dict:
        """JSON-ready: NaN and inf become None."""
        def clean(value):
            if isinstance(value, float) and not math.isfinite(value):
                return None
            if isinstance(value, list):
                return [clean(v) for v in value]
            if isinstance(value, dict):
                return {k: clean(v) for k, v in value.items()}
            return value
        return clean(asdict(self))


def _segments(time_s, reference_m, period_s: Optional[float]) -> List[tuple]:
    """(start, end) sample index ranges of the reference's segments."""
    n = len(reference_m)
    if period_s:
        edges = list(np.searchsorted(time_s - time_s[0],
                                     np.arange(0.0, time_s[-1] - time_s[0] + period_s,
                                               period_s)))
    else:
        changes = np.flatnonzero(np.diff(reference_m) != 0.0) + 1
        if changes.size > CONTINUOUS_FRACTION * n:
            changes = np.array([], int)            # continuous and of unknown period: whole
        edges = [0] + list(changes)
    edges = sorted(set(int(e) for e in edges if e < n) | {0})
    return [(a, b) for a, b in zip(edges, edges[1:] + [n]) if b > a]


def _sine_period(metadata: dict) -> Optional[float]:
    reference = metadata.get('reference') if isinstance(metadata, dict) else None
    if isinstance(reference, dict) and reference.get('kind') == 'sine':
        f = float(reference.get('frequency_hz') or 0.0)
        return 1.0 / f if f > 0 else None
    return None


def closed_loop_figures(loop: LoopRecord, metadata: dict = None):
    """(J, steps, segments) of the controller's samples."""
    e, t = loop.error_m, loop.time_s
    steps = []
    if _sine_period(metadata or {}) is None:
        figures = step_figures(t, loop.reference_m, loop.measurement_m)
        starts = [int(np.searchsorted(t, f.time_s)) for f in figures] + [len(loop)]
        for f, start, end in zip(figures, starts, starts[1:]):
            tail = e[end - max(1, int(round(STEADY_FRACTION * (end - start)))):end]
            steps.append(StepAnalysis(f.time_s, f.from_m, f.to_m, f.overshoot_percent,
                                      f.settling_s, float(np.nanmean(tail))))
    segments = [SegmentAnalysis(float(t[a]), float(t[b - 1]), float(np.mean(loop.reference_m[a:b])),
                                float(np.sqrt(np.nanmean(e[a:b] ** 2))))
                for a, b in _segments(t, loop.reference_m, _sine_period(metadata or {}))]
    return loop.cost_j, steps, segments


def electrical_energy(recording: Recording):
    """(net energy [J], energy in [J], mean power [W]); Nones without voltage or current."""
    v, i, t = recording.input_voltage_v, recording.current_a, recording.time_s
    if len(recording) < 2:
        return None, None, None
    power = v[:-1] * 0.5 * (i[:-1] + i[1:])
    dt = np.diff(t)
    ok = np.isfinite(power)
    if not ok.any():
        return None, None, None
    work = power[ok] * dt[ok]
    return float(np.sum(work)), float(np.sum(work[work > 0])), float(np.sum(work) /
                                                                      np.sum(dt[ok]))


def chatter(loop: LoopRecord):
    """(fraction of voltage jumps above CHATTER_JUMP_V, RMS of the displacement about its
    centred moving mean [m]) of a closed loop's samples."""
    u, y = loop.output_v, loop.measurement_m
    du = np.abs(np.diff(u))
    du = du[np.isfinite(du)]
    jumps = float(np.mean(du > CHATTER_JUMP_V)) if du.size else math.nan
    w = CHATTER_WINDOW
    if y.size < w:
        return jumps, math.nan
    mean = np.convolve(y, np.ones(w) / w, mode='valid')      # centred on y[w//2 : -w//2]
    wiggle = y[w // 2: y.size - w // 2] - mean
    wiggle = wiggle[np.isfinite(wiggle)]
    return jumps, float(np.sqrt(np.mean(wiggle ** 2))) if wiggle.size else math.nan


def analyze_experiment(id_: str, recording: Recording, loop: Optional[LoopRecord],
                       metadata: dict = None) -> ExperimentAnalysis:
    cost, steps, segments = (closed_loop_figures(loop, metadata) if loop is not None
                             else (None, [], []))
    u = loop.output_v if loop is not None else recording.input_voltage_v
    u = u[np.isfinite(u)]
    energy, energy_in, power = electrical_energy(recording)
    jumps, wiggle = chatter(loop) if loop is not None else (None, None)
    t = recording.time_s
    return ExperimentAnalysis(
        id=id_, samples=len(recording), duration_s=float(t[-1] - t[0]) if len(t) else 0.0,
        cost_j=cost, steps=steps, segments=segments,
        voltage_rms_v=float(np.sqrt(np.mean(u ** 2))) if u.size else math.nan,
        voltage_peak_v=float(np.max(np.abs(u))) if u.size else math.nan,
        voltage_variation_v=float(np.sum(np.abs(np.diff(u)))) if u.size else math.nan,
        energy_j=energy, energy_in_j=energy_in, mean_power_w=power,
        voltage_jump_fraction=jumps, oscillation_rms_m=wiggle)
