"""Diagnose: calibrate, locate, name, keep only what held-out data support.

1. Split every recording in time into blocks of BLOCK_S seconds: even blocks train, odd
   blocks are held out (every regime the recordings visit is in both halves); the half
   second after each step of the input goes to either in turn (training_masks).
2. Calibrate the nominal model on the training blocks (ipmc_identification.calibration): a
   strip whose parameters merely differ from the initial file's is not a mismatch.
3. Test the held-out residual of each channel, in units of the channel's noise (estimated
   from the recording itself, not from the model): whiteness, correlation with the input,
   regime-wise means, located windows (residual_tests).
4. Fit each augmentation of the library that acts on a recorded channel, its own
   parameters only, on the training blocks; score it on the held-out blocks by the drop of
   the chi-square it gives, less a BIC penalty k ln(N).
5. Calibrate the MAX_REFITS best again with Table 2.2 (refit_with), as the nominal model
   was but starting from its result (the held fit stays where the refit scores worse),
   and rank them again; beyond the first ALWAYS_REFITTED, only while none so far is
   significant and leaves every channel as noise. Keep the best only when its
   score exceeds SCORE_MIN and the held-out residual of each channel it changes becomes
   as noise after (RMS within NOISE_RATIO of the noise), or keeps at most EXCESS_LEFT of
   what it had above the noise. When no leader is kept, the candidates a calibration can
   hide (Augmentation.absorbed) are calibrated with Table 2.2 from the initial parameters
   (where a channel they change is not noise, and their first one, if recorded, is not
   either; those changing more of the failing channels first, until one leaves every
   channel as noise), and all refitted ones ranked again. Otherwise `none`, or
   `unexplained` when the nominal residual is not noise.

The fits run on `workers` processes (ipmc_common.parallel; the recordings and the nominal
result are sent to them, nothing is shared): step 4's are independent and shared out
whole, and so are step 5's first ALWAYS_REFITTED refits (all of them wanted, each in a
worker); the other calibrations run one at a time, each sharing out the evaluations of
its finite-difference Jacobians. A fit takes the same path either way.
"""
from dataclasses import dataclass, field, replace
import math
import time
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import least_squares

from ipmc_common.parallel import Workers
from ipmc_common.progress import Progress
from ipmc_sim.model.errors import ModelError
from ipmc_sim.model.parameters import MaterialParameters

from ..calibration.fit import Calibration, Extension, calibrate, fit_statistics
from ..calibration.predictions import RecordingModel, nrmse
from .ambiguity import WEAK_Z, Comparison, held_blocks, rivals
from .augmentations import LIBRARY, Augmentation
from .discrepancy import discrepancies
from .nominal import NominalRun
from .residual_tests import (
    TRANSIENT_S,
    ChannelTest,
    Segment,
    aftermath_of,
    input_steps,
    test_channel,
)
from .suggestion import Suggestion, suggest

BLOCK_S = 10.0
SCORE_MIN = 25.0           # BIC units: far beyond "very strong" (10)
NOISE_RATIO = 1.3          # held-out residual RMS over noise that still counts as noise
# A plain effect seen at a few hundred noise RMS leaves, after a form of the right physics
# that is not the strip's very own (a rational for an exponential loss), a residual of a
# few noise RMS: explained all the same when at most this part of its excess is left.
EXCESS_LEFT = 0.02
MAX_REFITS = 3             # the best this many (scoring above SCORE_MIN) are refitted...
# ...the first this many always. A refit can overtake the leader (a drying strip's held
# score is often second to an asymmetry's, and a refit raised it five to eight times), so
# two; a later leader could only win by what the first two left, and once one of them
# leaves every channel as noise that is the noise's.
ALWAYS_REFITTED = 2
# The best this many refitted effects have their other significant forms refitted as well,
# those whose held score is at least this share of their effect's best.
SIBLING_EFFECTS = 2
SIBLING_SHARE = 0.5
# Model evaluations per calibration stage. A strip the nominal model fits converges in a
# few hundred; one with an effect the model lacks wanders up to calibrate's 2000 (76 s of a
# 108 s case with an electrolysis current) for a fit the refit redoes anyway.
STAGE_EVALUATIONS = 800
RESTARTS = 6               # more starts of a held fit that ended worse than no effect


def noise_rms(values: np.ndarray, predicted: Optional[np.ndarray] = None) -> float:
    """Noise of a recorded channel: the median absolute second difference (a smooth
    signal's is tiny; white noise's has variance 6 sigma^2), robust to the jumps at voltage
    steps. With `predicted` (the model's run of the same samples), the smaller of that of
    the data and that of the residual: a closed loop on a noisy sensor makes the voltage,
    and so the current, jump from sample to sample; that is response, which the model
    predicts from the logged voltage, and the data's own estimate would count it as noise
    (the demo's chattering bags: 20 mA for a 0.2 mA sensor).

    Never below the reading's quantisation, step / sqrt(12): a laser with 3 um steps and
    1 um of noise reads a settled strip as one value most of the time, so that more than
    half of the second differences are 0 and their median absolute value says nothing;
    against the model's run (which still creeps by nanometres) the residual's then gave
    0.2 nm for a reading whose error is about 1 um, and every channel looked structured."""
    estimate = _second_difference_rms(values)
    if predicted is not None:
        estimate = min(estimate, _second_difference_rms(values - predicted))
    return max(estimate, resolution_rms(values))


def resolution_rms(values: np.ndarray) -> float:
    """The RMS error of rounding to the reading's step, step / sqrt(12), the step taken as
    the 5th percentile of the nonzero sample-to-sample changes (a quantised reading's
    smallest change is one step; for an unquantised one this is a few percent of its
    noise, and changes nothing)."""
    y = values[np.isfinite(values)]
    change = np.abs(np.diff(y))
    change = change[change > 0]
    if change.size < 20:
        return 0.0
    return float(np.percentile(change, 5)) / math.sqrt(12.0)


def _second_difference_rms(values: np.ndarray) -> float:
    y = values[np.isfinite(values)]
    if y.size < 5:
        return math.nan
    d2 = np.diff(y, 2)
    sigma = float(np.median(np.abs(d2 - np.median(d2)))) / 0.6745 / math.sqrt(6.0)
    # A quantised, almost constant signal can have a zero MAD: fall back on the RMS of d2.
    return sigma if sigma > 0 else float(np.sqrt(np.mean(d2 ** 2) / 6.0))


def block_mask(time_s: np.ndarray, block_s: float = BLOCK_S) -> np.ndarray:
    """True on training samples (even blocks of the recording's own time)."""
    return (np.floor((time_s - time_s[0]) / block_s).astype(int) % 2) == 0


def input_steps_of(model: RecordingModel) -> np.ndarray:
    """Sample indices where the recording's input steps (index 0 too when it starts at a
    voltage: from rest, the recording starts at the switch)."""
    v = model.input_v[model.grid_index]
    return input_steps(v, abs(v[0]) > 1e-6)


def training_masks(models: Sequence[RecordingModel], block_s: float = BLOCK_S
                   ) -> Dict[str, np.ndarray]:
    """True on each recording's training samples: its even blocks (block_mask), except
    the aftermath of each step of the input, which goes to training and to held-out data
    in turn over the session (the k-th step's held out when k is odd). A lab's steps from
    rest change the input at the start of a recording, in block 0: with blocks alone every
    aftermath would train and none be held out, and a mode or a lag that shows only there
    would be seen by no test. Recordings whose input steps more often than once in
    2 TRANSIENT_S (a closed loop, a sine) keep their blocks."""
    out, k = {}, 0
    for m in models:
        train = block_mask(m.recording.time_s, block_s)
        steps = input_steps_of(m)
        t = m.recording.time_s
        if steps.size and (steps.size == 1 or np.min(np.diff(t[steps])) >= 2 * TRANSIENT_S):
            which = aftermath_of(t, steps)
            inside = which >= 0
            train[inside] = (k + which[inside]) % 2 == 0
            k += steps.size
        out[m.name] = train
    return out


def _masked(model: RecordingModel, keep: np.ndarray) -> RecordingModel:
    return replace(model, measured={c: np.where(keep, y, np.nan)
                                    for c, y in model.measured.items()})


def operating_offsets(models: Sequence[RecordingModel]) -> List[float]:
    """Operating time of the strip at each recording's start [s]: from `started_at` when
    every recording has one, else the recordings back to back in the order given."""
    import datetime
    stamps = [m.recording.info.started_at for m in models]
    if all(stamps):
        when = [datetime.datetime.fromisoformat(s.replace('Z', '+00:00')) for s in stamps]
        first = min(when)
        return [(w - first).total_seconds() for w in when]
    out, total = [], 0.0
    for m in models:
        out.append(total)
        total += float(m.recording.time_s[-1] - m.recording.time_s[0]) + m.sample_period_s
    return out


@dataclass
class Candidate:
    augmentation: Augmentation
    values: np.ndarray
    std_error: np.ndarray
    chi2_train: float
    chi2_heldout: float
    score: float                      # held-out chi-square drop less k ln(N)
    predictions: Dict[str, Dict[str, np.ndarray]] = field(default_factory=dict)
    params: MaterialParameters = None          # Table 2.2 refitted with it (refit_with)
    evaluations: List[int] = field(default_factory=list)   # a refit's, per stage
    # False: its fit with Table 2.2 held ended worse than the nominal model on the training
    # blocks after RESTARTS more starts: the fit failed, which says nothing of the effect.
    converged: bool = True


@dataclass
class Diagnosis:
    verdict: str
    mismatch_found: bool
    calibration: Calibration
    noise: Dict[tuple, float]
    nominal: Dict[str, Dict[str, np.ndarray]]
    tests_before: Dict[str, ChannelTest]
    tests_after: Dict[str, ChannelTest]
    candidates: List[Candidate]
    chosen: Candidate = None
    heldout_nrmse_before: Dict[str, float] = field(default_factory=dict)
    heldout_nrmse_after: Dict[str, float] = field(default_factory=dict)
    masks: Dict[str, np.ndarray] = field(default_factory=dict)
    models: List[RecordingModel] = field(default_factory=list)
    runs: List[NominalRun] = field(default_factory=list)
    # When nothing is kept: the leading candidate and its held-out residual tests (why it
    # was not kept: not significant, or a channel it changes not explained).
    closest: Candidate = None
    closest_tests: Dict[str, ChannelTest] = field(default_factory=dict)
    # Every refit, in the order run: the candidate's key, its start ('nominal' or
    # 'initial'), its score with Table 2.2 held and refitted [BIC], its wall time [s] and
    # its model runs per calibration stage.
    refits: List[dict] = field(default_factory=list)
    # Verdict `ambiguous`: the effects that explain the held-out data equally well, the
    # best first (its comparison None), each with its comparison against the best
    # (ambiguity.py), and each one's held-out NRMSE per channel.
    ambiguous: List[Tuple[Candidate, Optional[Comparison]]] = field(default_factory=list)
    ambiguous_nrmse_after: Dict[str, Dict[str, float]] = field(default_factory=dict)
    # A kept effect with another that explains too, told apart by less than WEAK_Z
    # standard errors: weakly decided.
    weak_rivals: List[Tuple[Candidate, Comparison]] = field(default_factory=list)
    # The recording that would decide (suggestion.py), for an ambiguous or weakly decided
    # verdict; None otherwise.
    suggestion: Optional[Suggestion] = None
    # Verdict `unexplained`: per channel the discrepancy term found from the data
    # (discrepancy.py), as_dict; empty otherwise.
    discrepancy: Dict[str, dict] = field(default_factory=dict)


def voltage_that_drove(held_v: np.ndarray, index: np.ndarray, at_once: bool) -> np.ndarray:
    """The voltage [V] that drove each sample's reading, from the voltage held on the grid
    from each grid sample (held_v) at the recording's grid samples (index): the one held
    from the sample itself for a reading that follows it at once (a current read after the
    switch), else the one held up to the sample (0 V before the first: from rest).

    Why not the voltage held from the sample: in closed loop that voltage is worked out
    from the sample's own reading, so it carries the reading's noise, and a right model's
    residual would correlate with it at lag 0."""
    return held_v[index] if at_once else np.concatenate([[0.0], held_v])[index]


def channel_voltage(model: RecordingModel, run: NominalRun, channel: str) -> np.ndarray:
    """voltage_that_drove each sample of `channel` in this recording: a current read
    after the switch follows the voltage held from it, every other reading the one held
    up to it."""
    at_once = channel == 'current_a' and model.recording.info.current_sampled == 'after_switch'
    return voltage_that_drove(run.voltage_v, run.index, at_once)


def _segments(model, run, channel, residual, keep, noise) -> List[Segment]:
    """Held-out stretches of one recording's residual, in noise units, with regimes."""
    t = model.recording.time_s - model.recording.time_s[0]
    v = channel_voltage(model, run, channel)
    regimes = {'voltage_sign': np.sign(v), 'voltage_abs_v': np.abs(v),
               'operating_time_s': run.operating_offset_s + t}
    if 'displacement_m' in run.channels:
        regimes['deflection_abs_m'] = np.abs(run.channels['displacement_m'])
    if 'current_a' in run.channels:
        regimes['current_abs_a'] = np.abs(run.channels['current_a'])
    after = aftermath_of(t, input_steps_of(model)) >= 0     # after every step of the input
    out = []
    edges = np.flatnonzero(np.diff(keep.astype(int)) != 0) + 1
    for chunk in np.split(np.arange(t.size), edges):
        chunk = chunk[keep[chunk] & np.isfinite(residual[chunk])]
        if chunk.size > 2:
            out.append(Segment(t[chunk], residual[chunk] / noise, v[chunk],
                               {k: r[chunk] for k, r in regimes.items()}, model.name,
                               after[chunk]))
    return out


def _tests(models, runs, predictions, keep, noise) -> Dict[str, ChannelTest]:
    out = {}
    for channel in ('current_a', 'displacement_m', 'force_n'):
        segments = []
        for m, run in zip(models, runs):
            if channel in m.measured:
                r = m.measured[channel] - predictions[m.name][channel]
                segments += _segments(m, run, channel, r, keep[m.name],
                                      noise[m.name, channel])
        if segments:
            out[channel] = test_channel(segments, 1.0)
    return out


def _chi2(models, predictions, keep, noise, channels=None) -> float:
    total = 0.0
    for m in models:
        for c, y in m.measured.items():
            if channels is not None and c not in channels:
                continue
            ok = keep[m.name] & np.isfinite(y)
            total += float(np.sum(((y[ok] - predictions[m.name][c][ok]) / noise[m.name, c])
                                  ** 2))
    return total


def _to_x(aug, values):
    return np.array([math.log(v) if lo > 0 else v for v, lo in zip(values, aug.low)])


def _from_x(aug, x):
    return np.array([math.exp(v) if lo > 0 else v for v, lo in zip(x, aug.low)])


def _physical_std(aug, values, std_x) -> np.ndarray:
    """Standard errors of the parameters from those of their coordinates (a log
    coordinate's is the relative error)."""
    return np.array([s * v if lo > 0 else s for s, v, lo in zip(std_x, values, aug.low)])


def _with_table(aug, values):
    """(the coordinates fitted with Table 2.2, x of every parameter) from `values`: the
    overall gain held at 1 where K takes it over, the other gains divided by it."""
    own = [j for j in range(len(aug.parameters)) if j != aug.overall_gain]
    start = np.array(values, float)
    if aug.overall_gain is not None:
        start[list(aug.gains)] /= start[aug.overall_gain]
    return own, _to_x(aug, start)


def _values_at(aug, own, x_all, x) -> np.ndarray:
    full = x_all.copy()
    full[own] = x
    return _from_x(aug, full)


def fit_candidate(aug: Augmentation, models, runs, nominal, train, held, noise) -> Candidate:
    """The augmentation's own parameters fitted on the training blocks, scored held out."""
    targets = [(m, run) for m, run in zip(models, runs)
               if set(aug.channels) & set(m.measured)]
    acted_on = {m.name for m, _ in targets}

    def predictions_at(values):
        out = {}
        for m, run in zip(models, runs):
            out[m.name] = dict(nominal[m.name])
            if m.name in acted_on:
                out[m.name].update({c: v for c, v in aug.apply(run, values).items()
                                    if c in m.measured})
        return out

    def train_residuals(pred):
        # In noise units, over the training samples of the channels it changes.
        parts = []
        for m, _ in targets:
            for c in aug.channels:
                if c in m.measured:
                    y = m.measured[c]
                    ok = train[m.name] & np.isfinite(y)
                    parts.append((y[ok] - pred[m.name][c][ok]) / noise[m.name, c])
        return np.concatenate(parts) if parts else np.zeros(0)

    def residuals(x):
        try:
            pred = predictions_at(_from_x(aug, x))
        except (ModelError, ValueError, FloatingPointError):
            return np.full(n_train, 1e3)
        r = train_residuals(pred)
        return np.where(np.isfinite(r), r, 1e3)

    converged = True
    n_train = int(sum(np.sum(train[m.name] & np.isfinite(m.measured[c]))
                      for m, _ in targets for c in aug.channels if c in m.measured))
    if aug.held_fit:
        x0 = _to_x(aug, aug.initial)
        low, high = _to_x(aug, aug.low), _to_x(aug, aug.high)
        best = None
        # A few starts across each parameter's range: these models are not convex in them.
        starts = [x0] + [low + (high - low) * f for f in (0.25, 0.5, 0.75)]
        # Ending worse than the nominal model, on data it could match, is the fit's
        # failure (a local minimum): more starts, spread over the box, before saying so.
        r_nominal = train_residuals(nominal)
        nominal_cost = 0.5 * float(np.sum(r_nominal[np.isfinite(r_nominal)] ** 2))
        more = np.random.default_rng(0).uniform(size=(RESTARTS, x0.size))
        for k, start in enumerate(starts + [low + (high - low) * f for f in more]):
            if k >= len(starts) and best.cost <= nominal_cost:
                break
            start = np.clip(start, low + 1e-9 * (high - low), high - 1e-9 * (high - low))
            fit = least_squares(residuals, start, bounds=(low, high), method='trf',
                                max_nfev=60)
            if best is None or fit.cost < best.cost:
                best = fit
        converged = bool(best.cost <= nominal_cost * (1.0 + 1e-9))
        values = _from_x(aug, best.x)
        std = _physical_std(aug, values, fit_statistics(best.jac, best.fun)[0])
        predicted, chi2_train = predictions_at(values), float(2 * best.cost)
    else:
        # Not fitted (the fit would only run to no effect): scored at its initial values,
        # which the data did not determine.
        values = np.array(aug.initial, float)
        std = np.full(len(values), np.nan)
        predicted = predictions_at(values)
        chi2_train = _chi2(models, predicted, train, noise, aug.channels)
    k = len(aug.parameters)
    n_held = int(sum(np.sum(held[m.name] & np.isfinite(y)) for m in models
                     for y in m.measured.values()))
    before = _chi2(models, nominal, held, noise)
    after = _chi2(models, predicted, held, noise)
    return Candidate(aug, values, std, chi2_train, after,
                     before - after - k * math.log(max(n_held, 2)), predicted,
                     converged=converged)


def _fit_job(aug: Augmentation, models, params, offsets, train, held, noise) -> Candidate:
    """fit_candidate in a worker: the nominal runs made again there from the calibrated
    parameters (cheaper to simulate than to send)."""
    runs = [NominalRun(m, params, off) for m, off in zip(models, offsets)]
    nominal = {m.name: run.channels for m, run in zip(models, runs)}
    return fit_candidate(aug, models, runs, nominal, train, held, noise)


@dataclass(frozen=True)
class _AugmentedPrediction:
    """Extension.predict of an augmentation: the nominal run, then the augmentation on it
    (a class, not a closure: calibrate sends it to the processes that difference it)."""

    aug: Augmentation
    own: np.ndarray
    x_all: np.ndarray
    offsets: Dict[str, float]

    def __call__(self, model, params, x, channels):
        run = NominalRun(model, params, self.offsets[model.name])
        # The channels it does not change first, from the nominal run: a run worked out
        # for them serves the augmentation too (a Faradaic branch reads the nominal
        # current, which a whole run has). Applied only where it changes a channel asked
        # for (a drying strip's is the nominal current in the circuit stage), and the
        # nominal run again only for a channel it left as it was (a current limit never
        # reached).
        nominal = run.predicted([c for c in channels if c not in self.aug.channels])
        changed = self.aug.apply(run, _values_at(self.aug, self.own, self.x_all, x)) \
            if len(nominal) < len(channels) else {}
        nominal.update(run.predicted([c for c in channels
                                      if c not in nominal and c not in changed]))
        return {c: changed[c] if c in changed else nominal[c] for c in channels}


def _refit_job(candidate: Candidate, start, models, offsets, train, held, noise):
    """(refit_with in a worker, its wall time [s]): its Jacobians differenced there."""
    t0 = time.perf_counter()
    r = refit_with(candidate, start, models, offsets, train, held, noise)
    return r, time.perf_counter() - t0


def extension_of(aug: Augmentation, start, offsets: Dict[str, float]) -> Extension:
    """The augmentation as more physics for calibrate: its own coordinates (logs of the
    positive ones), the overall gain held at 1 where K takes it over, joining the first
    stage that compares one of its channels."""
    own, x_all = _with_table(aug, start)
    low, high = _to_x(aug, aug.low)[own], _to_x(aug, aug.high)[own]
    x0 = np.clip(x_all[own], low + 1e-6 * (high - low), high - 1e-6 * (high - low))
    return Extension(tuple(aug.parameters[j] for j in own), x0, low, high, aug.channels,
                     _AugmentedPrediction(aug, own, x_all, dict(offsets)))


def refit_with(candidate: Candidate, start: MaterialParameters, models, offsets, train,
               held, noise, differences=None, progress: Progress = None) -> Candidate:
    """The model with the candidate calibrated on the training blocks like the nominal one
    (its parameters join the stage of its channel, then the joint fit), from `start`: the
    nominal calibration absorbed part of the effect (a lower K for a strip that dries, a
    larger a for a current that splits water), so held fixed it cannot be undone. `start`
    is the nominal result (its stages are then short) or, for a candidate the nominal
    entries absorbed whole, the initial parameters. `differences`, `progress`:
    calibrate's."""
    aug = candidate.augmentation
    by_name = dict(zip([m.name for m in models], offsets))
    extension = extension_of(aug, candidate.values, by_name)
    cal = calibrate([_masked(m, train[m.name]) for m in models], start,
                    max_evaluations=STAGE_EVALUATIONS, extension=extension,
                    differences=differences, progress=progress)
    own, x_all = _with_table(aug, candidate.values)
    values = _values_at(aug, own, x_all, cal.extension_values)
    std_x = np.zeros(len(aug.parameters))          # the held overall gain: exact
    std_x[own] = np.nan_to_num(cal.std_error[len(cal.parametrization.names):], nan=np.inf)
    std = _physical_std(aug, values, std_x)
    predicted = {m.name: extension.predict(m, cal.params, cal.extension_values, m.channels)
                 for m in models}
    return replace(candidate, values=values, std_error=std, predictions=predicted,
                   chi2_heldout=_chi2(models, predicted, held, noise), params=cal.params,
                   evaluations=[s.evaluations for s in cal.stages])


def diagnose(models: Sequence[RecordingModel], initial: MaterialParameters,
             block_s: float = BLOCK_S, library=LIBRARY, workers: int = None,
             progress: Progress = None) -> Diagnosis:
    """`workers`: processes for the fits (default: the cores available). They start by
    forkserver and import the caller's main module: a script calling diagnose with more
    than one needs the usual `if __name__ == '__main__':` guard. `progress` (optional):
    told each stage (the nominal calibration's, the candidates n of m, each refit's
    calibration stages)."""
    progress = progress or Progress.silent()
    models = list(models)
    train = training_masks(models, block_s)
    held = {m.name: ~train[m.name] for m in models}
    with Workers(workers, preload=(__name__, 'ipmc_sim.model.kernels:load_all')) as pool:
        cal = calibrate([_masked(m, train[m.name]) for m in models], initial,
                        max_evaluations=STAGE_EVALUATIONS, differences=pool.differences,
                        progress=progress.within('nominal calibration'))
        offsets = operating_offsets(models)
        runs = [NominalRun(m, cal.params, off) for m, off in zip(models, offsets)]
        nominal = {m.name: run.channels for m, run in zip(models, runs)}
        noise = {(m.name, c): noise_rms(y, nominal[m.name][c]) for m in models
                 for c, y in m.measured.items()}
        tests_before = _tests(models, runs, nominal, held, noise)
        have = {c for m in models for c in m.measured}
        # What each form changes is worked out through the model on these recordings, not
        # taken from its declaration (a form may reach a channel its signature omits).
        augmentations = [replace(a, channels=channels_changed(a, runs) or a.channels)
                         for a in library.values()
                         if a.shows_in is None or any(map(a.shows_in, models))]
        augmentations = [a for a in augmentations if set(a.channels) & have]
        progress.stage('candidates fitted', total=len(augmentations))
        candidates = []
        for fit in pool.imap(_fit_job, augmentations,
                             *[[x] * len(augmentations)
                               for x in (models, cal.params, offsets, train, held, noise)]):
            candidates.append(fit)
            progress.advance(detail=fit.augmentation.key)
        progress.done()
        candidates.sort(key=lambda c: -c.score)
        # The leaders (the MAX_REFITS best with Table 2.2 held) are calibrated with Table
        # 2.2, then ranked again: the nominal calibration may have absorbed part of an
        # effect, and held fixed it favours whichever candidate best mimics what is left
        # (a laser delay looks like a slow beam mode once the coupling has taken the lag).
        # One per effect: two forms of one effect refitted side by side (both electrode
        # strain variants lead a strain-like loss alike) would leave the effect that the
        # protocol confounds with it unfitted, and the verdict sure of the wrong one.
        leaders = one_per_effect([c for c in candidates if c.score > SCORE_MIN])[:MAX_REFITS]
        diagnosis = Diagnosis('none', False, cal, noise, nominal, tests_before, {},
                              candidates, masks=train, models=models, runs=runs)
        for c in ('current_a', 'displacement_m', 'force_n'):
            if c in have:
                diagnosis.heldout_nrmse_before[c] = _channel_nrmse(models, nominal, held, c)
        before = _chi2(models, nominal, held, noise)
        n_held = int(sum(np.sum(held[m.name] & np.isfinite(y)) for m in models
                         for y in m.measured.values()))

        def refitted_from(start, chosen, enough=lambda refits: False, together=0):
            # The first `together` of `chosen` (all of them wanted) at once, each in a
            # worker of its own; then one at a time, each sharing its Jacobians'
            # evaluations over the workers (one refit can take five times another's, and
            # shared out whole they would leave a core idle while the longest ends alone).
            # Either way a refit takes the same path (one BLAS thread everywhere).
            refits = []
            round_ = 'refit' if start is cal.params else 'second round'
            together = min(together, len(chosen)) if pool.workers > 1 else 0
            if together > 1:
                progress.stage(f'{round_} 1-{together} of at most {len(chosen)} at once',
                               total=together)
                for c, (r, wall) in zip(chosen, pool.imap(
                        _refit_job, chosen[:together],
                        *[[x] * together for x in (start, models, offsets, train, held,
                                                   noise)])):
                    refits.append(scored(c, r, start, wall))
                    progress.advance(detail=c.augmentation.key)
                progress.done()
            for k, c in enumerate(chosen[len(refits):], len(refits) + 1):
                if enough(refits):
                    break
                t0 = time.perf_counter()
                r = refit_with(c, start, models, offsets, train, held, noise,
                               pool.differences, progress.within(
                                   f'{round_} {k} of at most {len(chosen)} '
                                   f'{c.augmentation.key}'))
                refits.append(scored(c, r, start, time.perf_counter() - t0))
            return refits

        def scored(c, r, start, wall_s):
            r.score = before - r.chi2_heldout - len(r.augmentation.parameters) * math.log(
                n_held)
            diagnosis.refits.append({
                'key': c.augmentation.key, 'start': 'nominal' if start is cal.params
                else 'initial', 'held_score': c.score, 'score': r.score,
                'wall_s': wall_s, 'evaluations': r.evaluations})
            return r

        def only_noise_left(fits):
            # The best scoring of `fits` is significant and leaves every channel as noise:
            # a later refit could then win only by what the noise holds.
            best = max(fits, key=lambda c: c.score)
            return best.score > SCORE_MIN and all(
                is_noise(t)
                for t in _tests(models, runs, best.predictions, held, noise).values())
        refitted = better_of(leaders, refitted_from(
            cal.params, leaders, lambda refits: len(refits) >= ALWAYS_REFITTED
            and only_noise_left(better_of(leaders, refits)), together=ALWAYS_REFITTED))
        # The other forms of the two best effects are refitted too: a form's held fit
        # can lead its effect and still be the wrong one, the calibration having taken
        # part of the true one (a laser's 0.1 s lag held to 18 ms once the coupling slowed
        # for it, so the transport delay led the effect, and lost to a beam mode).
        siblings = other_forms(refitted, candidates)
        if siblings:
            refitted += better_of(siblings, refitted_from(cal.params, siblings,
                                                          together=len(siblings)))
        if not _choose(diagnosis, refitted, candidates):
            # None of the leaders explains it: the candidates a calibration can hide (the
            # nominal entries took part or all of their effect, so their held fits score
            # little or nothing, and a refit from there can stay in that valley) are
            # calibrated with Table 2.2 from where nothing was taken, the initial file.
            # The round stops at the first refit that leaves every channel as noise.
            again = refitted_from(initial, hidden_candidates(candidates, tests_before),
                                  lambda refits: bool(refits) and only_noise_left(refits))
            _choose(diagnosis, _best_per_key(refitted + again), candidates)
    if diagnosis.ambiguous:
        contenders = [c for c, _ in diagnosis.ambiguous]
    elif diagnosis.weak_rivals:
        contenders = [diagnosis.chosen] + [c for c, _ in diagnosis.weak_rivals]
    else:
        contenders = []
    if contenders:
        progress.stage('the recording that would decide')
        diagnosis.suggestion = suggest(contenders, models, offsets, cal.params, noise)
        progress.done()
    if not diagnosis.mismatch_found and not all(map(is_noise, tests_before.values())):
        diagnosis.verdict, diagnosis.mismatch_found = 'unexplained', True
        diagnosis.discrepancy = discrepancies(models, runs, nominal, train, held, noise,
                                              channel_voltage)
    if diagnosis.chosen is None:
        diagnosis.tests_after = tests_before
        diagnosis.heldout_nrmse_after = dict(diagnosis.heldout_nrmse_before)
    return diagnosis


def channels_changed(aug: Augmentation, runs: Sequence[NominalRun]) -> Tuple[str, ...]:
    """The recorded channels the form changes on these runs, through the model: applied at
    its initial values and at both ends of its range (a current limit at its initial 1 A
    changes nothing a small strip draws), each channel it returns compared with the nominal
    run's; in the library's channel order."""
    probes = [np.array(aug.initial, float), np.array(aug.low, float),
              np.array(aug.high, float)]
    changed = set()
    for run in runs:
        for values in probes:
            try:
                out = aug.apply(run, values)
            except (ModelError, ValueError, FloatingPointError):
                continue
            for c, v in out.items():
                nominal = run.channels.get(c)
                if nominal is not None and not np.allclose(v, nominal, rtol=1e-9, atol=0.0,
                                                           equal_nan=True):
                    changed.add(c)
    return tuple(c for c in ('current_a', 'displacement_m', 'force_n') if c in changed)


def other_forms(refitted: Sequence[Candidate], candidates: Sequence[Candidate],
                effects: int = SIBLING_EFFECTS) -> List[Candidate]:
    """The candidates of the `effects` best-scoring refitted effects (significant) that were
    not refitted themselves and scored, with Table 2.2 held, at least SIBLING_SHARE of
    their effect's best held score: close enough that the refit may reverse the two, in
    the order of `candidates`."""
    best = sorted((c for c in refitted if c.score > SCORE_MIN), key=lambda c: -c.score)
    names = [c.augmentation.name for c in one_per_effect(best)][:effects]
    done = {c.augmentation.key for c in refitted}
    leading = {}
    for c in candidates:
        leading[c.augmentation.name] = max(leading.get(c.augmentation.name, -math.inf),
                                           c.score)
    return [c for c in candidates if c.augmentation.name in names
            and c.augmentation.key not in done and c.score > SCORE_MIN
            and c.score >= SIBLING_SHARE * leading[c.augmentation.name]]


def one_per_effect(candidates: Sequence[Candidate]) -> List[Candidate]:
    """The first of `candidates` of each effect name, in their order."""
    seen, out = set(), []
    for c in candidates:
        if c.augmentation.name not in seen:
            seen.add(c.augmentation.name)
            out.append(c)
    return out


def hidden_candidates(candidates: Sequence[Candidate],
                      tests_before: Dict[str, ChannelTest]) -> List[Candidate]:
    """The second round's candidates, at the library's initial values, in the order it
    calibrates them: those a calibration can hide (Augmentation.absorbed) that change a
    channel whose nominal residual is not noise, and not one whose first channel was
    recorded and is noise. Their held scores say little (what the calibration took, it took
    whole: a dead band's is the lowest of all), so those that change more of the failing
    channels go first; among equals, one whose residual shows first in a failing channel
    (a dead band's in the current: cracked electrodes change the current too, by the free
    section's share, but show first in the response); then in the order of `candidates`.
    (What a form's first step would explain of the residual left does not order them: the
    calibration took that direction, and the dead band's projection is 0 where it is the
    truth.)"""
    failing = {c for c, t in tests_before.items() if not is_noise(t)}
    passing = set(tests_before) - failing
    hidden = [replace(c, values=np.array(c.augmentation.initial, float))
              for c in candidates if c.augmentation.absorbed
              and set(c.augmentation.channels) & failing
              and c.augmentation.shows_first_in not in passing]
    return sorted(hidden, key=lambda c: (-len(set(c.augmentation.channels) & failing),
                                         c.augmentation.shows_first_in not in failing))


def _best_per_key(refits: List[Candidate]) -> List[Candidate]:
    """One refit per library member: the better scoring of its two starts."""
    best = {}
    for r in refits:
        key = r.augmentation.key
        if key not in best or r.score > best[key].score:
            best[key] = r
    return list(best.values())


def _choose(diagnosis: Diagnosis, refitted: List[Candidate], candidates) -> bool:
    """Rank the refitted candidates first (then the others, by their held scores) and keep
    the best when it is significant and explains the residual of every channel it changes;
    `ambiguous` instead when another effect explains the held-out data as well
    (ambiguity.py)."""
    refitted = sorted(refitted, key=lambda c: -c.score)
    keys = {c.augmentation.key for c in refitted}
    diagnosis.candidates = refitted + [c for c in candidates if c.augmentation.key not in keys]
    held = {m.name: ~diagnosis.masks[m.name] for m in diagnosis.models}

    def tests_of(candidate):
        return _tests(diagnosis.models, diagnosis.runs, candidate.predictions, held,
                      diagnosis.noise)

    def explains(candidate, tests_after=None):
        tests_after = tests_after if tests_after is not None else tests_of(candidate)
        return candidate.score > SCORE_MIN and all(
            channel_explained(diagnosis.tests_before[c], tests_after[c])
            for c in candidate.augmentation.channels if c in tests_after)

    for first in refitted[:1]:
        # The effect is named by its best scoring form that explains every channel it
        # changes: a fuller form (drying that lowers the current as well) can score best
        # and still leave a channel's transient unexplained that a plainer one does not
        # claim. Each form's tests are worked out once.
        forms = ((c, tests_of(c)) for c in refitted
                 if c.augmentation.name == first.augmentation.name)
        tested = []
        for best, tests_after in forms:
            tested.append(tests_after)
            if explains(best, tests_after):
                break
        else:
            diagnosis.closest, diagnosis.closest_tests = first, tested[0]
            return False
        diagnosis.closest, diagnosis.closest_tests = None, {}
        n_held = sum(int(np.sum(held[m.name] & np.isfinite(y))) for m in diagnosis.models
                     for y in m.measured.values())
        others = rivals(best, diagnosis.candidates[1:], explains, diagnosis.models,
                        held_blocks(diagnosis.models, held), diagnosis.noise,
                        math.log(max(n_held, 2)))
        equal = [(c, cmp) for c, cmp in others if not cmp.told_apart]
        diagnosis.weak_rivals = [(c, cmp) for c, cmp in others
                                 if cmp.told_apart and cmp.z < WEAK_Z]
        diagnosis.mismatch_found = True
        if equal:
            diagnosis.verdict = 'ambiguous'
            diagnosis.ambiguous = [(best, None)] + equal
            for c, _ in diagnosis.ambiguous:
                diagnosis.ambiguous_nrmse_after[c.augmentation.key] = {
                    ch: _channel_nrmse(diagnosis.models, c.predictions, held, ch)
                    for ch in diagnosis.heldout_nrmse_before}
            return True
        diagnosis.verdict, diagnosis.chosen, diagnosis.tests_after = \
            best.augmentation.name, best, tests_after
        for c in diagnosis.heldout_nrmse_before:
            diagnosis.heldout_nrmse_after[c] = _channel_nrmse(
                diagnosis.models, best.predictions, held, c)
        return True
    return False


def why_not_kept(diagnosis: Diagnosis) -> Dict[str, object]:
    """Why the closest candidate was not kept: its score against SCORE_MIN, and per channel
    it changes the held-out RMS [noise units] before and after and whether that counts as
    explained (_explained)."""
    best = diagnosis.closest
    channels = {}
    for c in best.augmentation.channels:
        if c in diagnosis.closest_tests and c in diagnosis.tests_before:
            before, after = diagnosis.tests_before[c], diagnosis.closest_tests[c]
            channels[c] = {'rms_before': before.rms, 'rms_after': after.rms,
                           'passes_after': after.passes,
                           'explained': channel_explained(before, after)}
    return {'significant': best.score > SCORE_MIN, 'score_min': SCORE_MIN,
            'noise_ratio': NOISE_RATIO, 'excess_left': EXCESS_LEFT, 'channels': channels}


def better_of(held_fits, refits):
    """Per leader, its refit, or its fit with Table 2.2 held where the refit scores worse
    held out (both scores against the same nominal model): a refit starts from the good
    held fit but can wander off (a drying rate run to its bound), and should not hide the
    name the held fit had found."""
    return [r if r.score >= h.score else h for h, r in zip(held_fits, refits)]


def is_noise(test: ChannelTest) -> bool:
    """A channel's held-out residual is noise: its RMS within NOISE_RATIO of the noise, and
    the residual after the input changes quiet (residual_tests.transient_test) or within
    NOISE_RATIO as well. (Where the input changes often, the windows after the changes are
    most of the residual, and the bound of chance on a thousand samples, 1.07, would hold
    them to less than the whole residual is held to: a null session with pulses was called
    unexplained at 1.14.)"""
    return test.rms <= NOISE_RATIO and (test.transient_quiet
                                        or test.transient_rms <= NOISE_RATIO)


def channel_explained(before: ChannelTest, after: ChannelTest) -> bool:
    """A candidate explains a channel's residual: over the whole held-out data and in the
    windows after the input changes alike (_explained of each RMS)."""
    transient = after.transient_quiet or _explained(before.transient_rms, after.transient_rms)
    return _explained(before.rms, after.rms) and transient


def _explained(rms_before: float, rms_after: float) -> bool:
    """The residual of a channel (RMS in noise units) is noise after, or nearly all of
    what it had beyond the noise is gone."""
    return rms_after <= NOISE_RATIO or rms_after - 1.0 <= EXCESS_LEFT * (rms_before - 1.0)


def _channel_nrmse(models, predictions, keep, channel) -> float:
    ys, ps = [], []
    for m in models:
        if channel in m.measured:
            ok = keep[m.name]
            ys.append(m.measured[channel][ok])
            ps.append(predictions[m.name][channel][ok])
    return nrmse(np.concatenate(ys), np.concatenate(ps)) if ys else math.nan
