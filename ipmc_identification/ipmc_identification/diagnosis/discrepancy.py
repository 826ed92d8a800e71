"""A discrepancy term found from the data, for a residual no form of the library explains.

Per channel the held-out residual of the nominal model is what the library left; a term
is looked for among candidates built from the measured and simulated signals (the model's
prediction of the channel y, |y| y, the voltage V that drove the sample, |V|, sign V, the
measured current, the operating time t, t y, the direction of the model's motion sign(dy),
the model's change over the last few samples, a constant), by forward selection: on the
training blocks each step adds the term that lowers the residual's chi-square most
(least squares over the terms chosen, the residual in noise units), and it is kept while
it lowers the held-out chi-square by more than ln N (the BIC's price of a coefficient),
at most MAX_TERMS. The terms are named in words ("a static compression of the
displacement reading, growing with its size"). The verdict stays `unexplained`: a term is
a description of the residual, not physics.
"""
from dataclasses import dataclass, field
import math
from typing import Callable, Dict, List

import numpy as np

MAX_TERMS = 3
DELAY_SAMPLES = 3          # the model's change over this many samples: a lag's signature

WHAT = {'current_a': 'current', 'displacement_m': 'displacement reading',
        'force_n': 'blocked force'}


@dataclass(frozen=True)
class Term:
    name: str
    words: Callable[[str, float], str]     # (what the channel is, coefficient) -> words
    column: Callable[[dict], np.ndarray]    # the term's values from the signals


def _grows(positive: str, negative: str):
    """Words by the coefficient's sign, '{what}' the channel."""
    return lambda what, k: (positive if k > 0 else negative).format(what=what)


TERMS = (
    Term('y', _grows('a gain above the model\'s on the {what}',
                     'a gain below the model\'s on the {what}'), lambda s: s['y']),
    Term('y_abs_y', _grows('a static expansion of the {what}, growing with its size',
                           'a static compression of the {what}, growing with its size'),
         lambda s: s['y'] * np.abs(s['y'])),
    Term('constant', lambda what, k: f'an offset of the {what}', lambda s: np.ones_like(s['y'])),
    Term('time', lambda what, k: f'an additive drift of the {what}, unrelated to the voltage',
         lambda s: s['t']),
    Term('time_y', _grows('a gain on the {what} rising with operating time',
                          'a gain on the {what} falling with operating time'),
         lambda s: s['t'] * s['y']),
    Term('voltage', lambda what, k: f'a part of the {what} following the voltage',
         lambda s: s['v']),
    Term('voltage_abs', lambda what, k: f'a part of the {what} growing with |V|, '
         'of one sign whatever the voltage\'s', lambda s: np.abs(s['v'])),
    Term('voltage_sign', lambda what, k: f'an offset of the {what} flipping with the '
         'voltage\'s sign', lambda s: np.sign(s['v'])),
    Term('current', lambda what, k: f'a part of the {what} following the measured current',
         lambda s: s['i']),
    Term('motion_sign', lambda what, k: f'an offset of the {what} flipping with the '
         'direction of motion (play, hysteresis, friction)', lambda s: s['motion']),
    Term('lag', lambda what, k: f'a lag of the {what} (its change over the last '
         f'{DELAY_SAMPLES} samples)', lambda s: s['lagged']),
)


@dataclass
class ChannelDiscrepancy:
    channel: str
    terms: List[dict] = field(default_factory=list)   # name, coefficient, words (in order)
    heldout_rms_before: float = math.nan               # [noise units]
    heldout_rms_after: float = math.nan

    @property
    def words(self) -> str:
        return '; '.join(t['words'] for t in self.terms)

    def as_dict(self) -> dict:
        return {'terms': self.terms, 'words': self.words,
                'heldout_rms_before': self.heldout_rms_before,
                'heldout_rms_after': self.heldout_rms_after}


def signals_of(y_model, voltage, current, time_s) -> Dict[str, np.ndarray]:
    """The signals the terms are built from, on one recording's samples."""
    y = np.asarray(y_model, float)
    dy = np.diff(y, prepend=y[0])
    lagged = y - np.concatenate([np.full(DELAY_SAMPLES, y[0]), y[:-DELAY_SAMPLES]]) \
        if y.size > DELAY_SAMPLES else np.zeros_like(y)
    return {'y': y, 'v': np.asarray(voltage, float),
            'i': np.nan_to_num(np.asarray(current, float)), 't': np.asarray(time_s, float),
            'motion': np.sign(dy), 'lagged': lagged}


def find_term(residual, signals, train, held, noise, what: str = 'channel'
              ) -> ChannelDiscrepancy:
    """Forward selection of TERMS for one channel: `residual` [the channel's unit],
    `signals` (signals_of, concatenated over the recordings), `train` / `held` masks,
    `noise` per sample [the channel's unit]; `what` the channel is, in words."""
    r = residual / noise
    ok = np.isfinite(r)
    train, held = train & ok, held & ok
    columns = np.column_stack([t.column(signals) for t in TERMS]) / noise[:, None]
    scale = np.sqrt(np.mean(columns[train] ** 2, axis=0))
    usable = [j for j in range(len(TERMS)) if scale[j] > 0 and np.isfinite(scale[j])]
    chosen: List[int] = []
    coef = np.zeros(0)
    chi2_held = float(np.sum(r[held] ** 2))
    before = math.sqrt(chi2_held / max(int(held.sum()), 1))
    price = math.log(max(int(held.sum()), 2))
    for _ in range(MAX_TERMS):
        best = None
        for j in usable:
            if j in chosen:
                continue
            cols = chosen + [j]
            k, *_ = np.linalg.lstsq(columns[train][:, cols], r[train], rcond=None)
            chi2_train = float(np.sum((r[train] - columns[train][:, cols] @ k) ** 2))
            if best is None or chi2_train < best[0]:
                best = (chi2_train, j, k)
        if best is None:
            break
        _, j, k = best
        cols = chosen + [j]
        after = float(np.sum((r[held] - columns[held][:, cols] @ k) ** 2))
        if chi2_held - after <= price:
            break
        chosen, coef, chi2_held = cols, k, after
    out = ChannelDiscrepancy('', heldout_rms_before=before,
                             heldout_rms_after=math.sqrt(chi2_held / max(int(held.sum()), 1)))
    for j, k in zip(chosen, coef):
        out.terms.append({'name': TERMS[j].name, 'coefficient': float(k),
                          'words': TERMS[j].words(what, float(k))})
    return out


def discrepancies(models, runs, nominal, train, held, noise, voltage_of) -> Dict[str, dict]:
    """Per channel whose nominal residual the library left: the term found (as_dict).
    `voltage_of(model, run, channel)`: the voltage that drove each sample
    (diagnose.channel_voltage)."""
    out = {}
    for channel, what in WHAT.items():
        parts = [(m, run) for m, run in zip(models, runs) if channel in m.measured]
        if not parts:
            continue
        residual, sig, tr, he, sd = [], [], [], [], []
        for m, run in parts:
            y = m.measured[channel]
            residual.append(y - nominal[m.name][channel])
            t = run.operating_offset_s + m.recording.time_s - m.recording.time_s[0]
            sig.append(signals_of(nominal[m.name][channel], voltage_of(m, run, channel),
                                  m.measured.get('current_a', np.zeros_like(y)), t))
            tr.append(train[m.name])
            he.append(held[m.name])
            sd.append(np.full(y.size, noise[m.name, channel]))
        signals = {k: np.concatenate([s[k] for s in sig]) for k in sig[0]}
        found = find_term(np.concatenate(residual), signals, np.concatenate(tr),
                          np.concatenate(he), np.concatenate(sd), what)
        found.channel = channel
        out[channel] = found.as_dict()
    return out
