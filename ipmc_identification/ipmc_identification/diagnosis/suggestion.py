"""The recording that would decide between explanations the session cannot tell apart.

Every recording a rig can make next (free or blocked; voltage steps of either sign at the
levels the session used, a sine slow and fast, a stair through both signs; now, at the
end of the session, or as long again later) is simulated with each candidate's fitted
model (its Table 2.2 and its effect's parameters). The predicted separation of two
candidates on a plan is the chi-square of the difference of their predictions in the
session's noise units, sum((p_A - p_B) / sigma)^2: were A the strip, B's held-out
chi-square on that recording would be larger by about that much, with a standard error
of about twice its square root (the noise's share of the difference). The plan that
separates the closest pair most is suggested.
"""
from dataclasses import dataclass, field
import math
from typing import Dict, List, Sequence, Tuple

from ipmc_recordings.recording import Recording, RecordingInfo
import numpy as np

from ..calibration.predictions import RecordingModel
from .nominal import NominalRun

PLAN_DURATION_S = 20.0
RATE_MAX_HZ = 200.0       # a plan sampled faster separates no better; it only costs time


@dataclass(frozen=True)
class Plan:
    """One recording a rig can make (the contract's `suggested_recording` fields)."""

    condition: str                     # free | blocked
    voltage: dict                      # {kind: levels, levels_v, hold_s} | {kind: sine, ...}
    start_after_s: float               # operating time from the session's first start [s]
    sample_rate_hz: float

    def voltage_v(self) -> np.ndarray:
        """The input held on the plan's grid [V]."""
        h = 1.0 / self.sample_rate_hz
        v = self.voltage
        if v['kind'] == 'sine':
            t = np.arange(int(round(v['duration_s'] / h))) * h
            return v['amplitude_v'] * np.sin(2 * math.pi * v['frequency_hz'] * t)
        per_level = int(round(v['hold_s'] / h))
        return np.repeat(np.asarray(v['levels_v'], float), per_level)

    def words(self) -> str:
        v = self.voltage
        if v['kind'] == 'sine':
            what = (f"a {v['amplitude_v']:g} V sine at {v['frequency_hz']:g} Hz for "
                    f"{v['duration_s']:g} s")
        else:
            what = ('the voltage levels ' + ', '.join(f'{x:g}' for x in v['levels_v'])
                    + f" V, {v['hold_s']:g} s each, from rest")
        return f'{self.condition} strip, {what}, sampled at {self.sample_rate_hz:g} Hz'


@dataclass
class Suggestion:
    plan: Plan
    # per pair 'A vs B': the predicted chi-square of the difference, and per channel the
    # RMS of the difference [noise units]
    separation: Dict[str, dict] = field(default_factory=dict)
    reason: str = ''

    def as_dict(self) -> dict:
        return {'condition': self.plan.condition, 'sample_rate_hz': self.plan.sample_rate_hz,
                'voltage': dict(self.plan.voltage), 'start_after_s': self.plan.start_after_s,
                'reason': self.reason, 'predicted': self.separation}


def session_end_s(models: Sequence[RecordingModel], offsets: Sequence[float]) -> float:
    return max(off + float(m.recording.time_s[-1] - m.recording.time_s[0])
               for m, off in zip(models, offsets))


def menu(models: Sequence[RecordingModel], offsets: Sequence[float]) -> List[Plan]:
    """Every plan considered: what the session's rig can do, at its largest voltage."""
    # (Rounded: a rate and a time read from a recording's clock carry its jitter.)
    rate = round(min(RATE_MAX_HZ, max(1.0 / m.sample_period_s for m in models)), 3)
    top = min(3.0, max(m.max_voltage_v for m in models))
    levels = sorted({round(x, 3) for x in (top / 3, 2 * top / 3, top)})
    conditions = ['free'] + (['blocked'] if any(m.recording.info.condition == 'blocked'
                                                for m in models) else [])
    hold = PLAN_DURATION_S / 2
    voltages = [{'kind': 'levels', 'levels_v': [s * v, 0.0], 'hold_s': hold}
                for v in levels for s in (1.0, -1.0)]
    voltages += [{'kind': 'levels', 'levels_v': [top, 0.0, -top, 0.0], 'hold_s': hold / 2},
                 {'kind': 'sine', 'amplitude_v': top, 'frequency_hz': 0.1,
                  'duration_s': PLAN_DURATION_S},
                 {'kind': 'sine', 'amplitude_v': top, 'frequency_hz': 2.0,
                  'duration_s': PLAN_DURATION_S}]
    end = round(session_end_s(models, offsets), 1)
    return [Plan(c, v, when, rate) for when in (end, 2.0 * end + PLAN_DURATION_S)
            for c in conditions for v in voltages]


def template_for(models: Sequence[RecordingModel], condition: str) -> RecordingModel:
    """A recording of the session to take the strip's setup from (geometry, laser,
    medium, current sampling): one of the same condition, else any."""
    same = [m for m in models if m.recording.info.condition == condition]
    free = [m for m in models if m.recording.info.laser_position_m]
    return (same or free or list(models))[0]


def plan_model(plan: Plan, template: RecordingModel) -> RecordingModel:
    """The plan as a recording of the session's strip (its channels zero: only the model's
    predictions of them are wanted)."""
    v = plan.voltage_v()
    n = v.size
    t = np.arange(n) / plan.sample_rate_hz
    zeros, nan = np.zeros(n), np.full(n, np.nan)
    info = template.recording.info
    free = plan.condition == 'free'
    recording = Recording(t, v, v, zeros, zeros if free else nan, nan if free else zeros,
                          nan, nan, RecordingInfo(
                              condition=plan.condition, medium=info.medium,
                              sample_rate_hz=plan.sample_rate_hz, geometry=info.geometry,
                              laser_position_m=info.laser_position_m,
                              current_sampled=info.current_sampled))
    return RecordingModel.of('suggested', recording)


def predict(candidate, model: RecordingModel, params, offset_s: float) -> Dict[str, np.ndarray]:
    """A candidate's prediction of every channel of `model` (its own Table 2.2 where it
    was refitted, else `params`)."""
    run = NominalRun(model, candidate.params or params, offset_s)
    out = dict(run.channels)
    out.update({c: v for c, v in candidate.augmentation.apply(run, candidate.values).items()
                if c in model.measured})
    return out


def channel_noise(noise: Dict[Tuple[str, str], float]) -> Dict[str, float]:
    """One noise level per channel: the median over the session's recordings."""
    by_channel: Dict[str, list] = {}
    for (_, c), v in noise.items():
        if math.isfinite(v) and v > 0:
            by_channel.setdefault(c, []).append(v)
    return {c: float(np.median(v)) for c, v in by_channel.items()}


def separation(a: dict, b: dict, noise: Dict[str, float]) -> dict:
    rms, chi2 = {}, 0.0
    for c in a:
        if c in b and c in noise:
            d = (a[c] - b[c]) / noise[c]
            d = d[np.isfinite(d)]
            rms[c] = float(np.sqrt(np.mean(d ** 2))) if d.size else 0.0
            chi2 += float(np.sum(d ** 2))
    return {'chi2_difference': chi2, 'rms_difference_noise': rms}


def suggest(candidates: Sequence, models: Sequence[RecordingModel], offsets: Sequence[float],
            params, noise: Dict[Tuple[str, str], float]) -> Suggestion:
    """The plan of `menu` whose smallest predicted separation of two `candidates` is the
    largest."""
    sigma = channel_noise(noise)
    plans = menu(models, offsets)
    best, best_value = None, -1.0
    for plan in plans:
        model = plan_model(plan, template_for(models, plan.condition))
        predictions = [predict(c, model, params, plan.start_after_s) for c in candidates]
        pairs = {}
        for i in range(len(candidates)):
            for j in range(i + 1, len(candidates)):
                pairs[f'{candidates[i].augmentation.key} vs {candidates[j].augmentation.key}'] \
                    = separation(predictions[i], predictions[j], sigma)
        value = min(p['chi2_difference'] for p in pairs.values())
        if value > best_value:
            best, best_value = Suggestion(plan, pairs), value
    names = ' and '.join(c.augmentation.key for c in candidates)
    best.reason = (f'separates {names} by a predicted chi-square of at least '
                   f'{best_value:.3g} (noise units; its standard error about '
                   f'{2 * math.sqrt(max(best_value, 0.0)):.3g}), the most of '
                   f'{len(plans)} recordings considered')
    return best
