"""How a lab records a session of one strip: the recordings in the order made, and the order
they are handed to `diagnose`.

lab_usual       steps from rest, free and blocked, ascending voltages, one negative step
ascending_only  ascending positive voltages only (free and blocked interleaved, so voltage
                and operating time rise together)
late_negative   the one negative step only at the end
no_blocked      free recordings only (with a pulse train for fast changes)
long_session    twice as long: more and longer recordings
out_of_order    lab_usual, handed over in another order (started_at still true)
"""
from dataclasses import dataclass
import math

import numpy as np

from .session import RecordingPlan

PROTOCOLS = ('lab_usual', 'ascending_only', 'late_negative', 'no_blocked', 'long_session',
             'out_of_order')
MAX_SAMPLES = 4000          # per recording ("a few thousand")


@dataclass(frozen=True)
class Timing:
    """Step timing of a session at its sample rate: rest before, on, off [s]."""

    rest_s: float
    on_s: float
    off_s: float

    @classmethod
    def draw(cls, rng: np.random.Generator, rate_hz: float, longer: float = 1.0):
        budget = MAX_SAMPLES / rate_hz               # the longest recording allowed [s]
        rest = 1.0 if budget > 12 else 0.5
        span = min(budget - rest, 30.0 * longer)
        on = float(rng.uniform(0.4, 0.55)) * span
        off = span - on
        return cls(rest, round(on, 3), round(off, 3))


def _step(name, condition, rate, level, timing, gap_s, **kw):
    return RecordingPlan(name, condition, rate,
                         [[0.0, timing.rest_s], [level, timing.on_s], [0.0, timing.off_s]],
                         gap_before_s=gap_s, description=f'{level:+.2f} V step, {condition}',
                         **kw)


def _pulses(name, rate, level, timing, gap_s, **kw):
    """A pulse train: fast voltage changes, 1/8 of the recording on, 1/8 off, four times."""
    span = timing.on_s + timing.off_s
    piece = span / 8.0
    segments = [[0.0, timing.rest_s]] + [[level if i % 2 == 0 else 0.0, piece]
                                         for i in range(8)]
    return RecordingPlan(name, 'free', rate, segments, gap_before_s=gap_s,
                         description=f'{level:+.2f} V pulse train, free', **kw)


def _levels(v_max: float):
    """Ascending levels at thirds of the session's top voltage (1, 2, 3 V for 3 V)."""
    return [round(v_max * k / 3.0, 3) for k in (1, 2, 3)]


def session_plans(protocol: str, rng: np.random.Generator, rate_hz: float, v_max: float,
                  gap_min_s: float, log_voltage: bool, current_sampled: str):
    """(the recordings in the order made, the names in the order to give diagnose)."""
    if protocol not in PROTOCOLS:
        raise ValueError(f'unknown protocol {protocol!r}; known: {PROTOCOLS}')
    longer = 1.5 if protocol == 'long_session' else 1.0
    timing = Timing.draw(rng, rate_hz, longer)
    kw = {'log_voltage': log_voltage, 'current_sampled': current_sampled}
    v1, v2, v3 = _levels(v_max)
    neg = -v2 if rng.uniform() < 0.6 else -v3

    def gap():
        return float(max(gap_min_s, rng.uniform(100.0, 200.0)))

    def step(name, condition, level):
        return _step(name, condition, rate_hz, level, timing, gap(), **kw)

    free = [step(f'free_{i + 1}', 'free', v) for i, v in enumerate((v1, v2, v3))]
    blocked = [step(f'blocked_{i + 1}', 'blocked', v) for i, v in enumerate((v1, v2, v3))]
    negative = step('free_negative', 'free', neg)
    if protocol in ('lab_usual', 'out_of_order'):
        if protocol == 'out_of_order' or rng.uniform() < 0.5:
            plans = free + [negative] + blocked
        else:
            plans = blocked + [free[0], negative, free[1], free[2]]
    elif protocol == 'ascending_only':
        plans = [p for pair in zip(free, blocked) for p in pair]
    elif protocol == 'late_negative':
        plans = free + blocked[1:] + [negative]
    elif protocol == 'no_blocked':
        plans = free + [negative, _pulses('free_pulses', rate_hz, v2, timing, gap(), **kw)]
    else:   # long_session
        again = [step('free_3_again', 'free', v3), step('blocked_3_again', 'blocked', v3),
                 step('free_negative_2', 'free', -v3), step('free_2_again', 'free', v2),
                 _pulses('free_pulses', rate_hz, v2, timing, gap(), **kw)]
        plans = free + [negative] + blocked + again
    names = [p.name for p in plans]
    order = list(names)
    if protocol == 'out_of_order':
        while order == names:
            order = [names[i] for i in rng.permutation(len(names))]
    return plans, order


def gap_for(strip_slowest_s: float) -> float:
    """The shortest wait between recordings a careful lab keeps: nine of the strip's
    slowest time constants at 0 V, so each recording starts from rest to within ~1e-4 of
    the last one's response (five left ~0.5 %, most of a noise width on a large strip, and
    a `none` case would carry an effect of its own: what the strip remembers)."""
    return 9.0 * strip_slowest_s if math.isfinite(strip_slowest_s) else 540.0
