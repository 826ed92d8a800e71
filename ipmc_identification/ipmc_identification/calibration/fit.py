"""The staged least-squares fit of Table 2.2 to recordings, and what the data say about it.

Stages follow the physics (section 2.2): the current depends on the circuit only, so the
circuit is fitted on the currents first; the blocked force on the circuit and the coupling
(not on E: a straight, blocked strip), so the coupling next; the free displacement on all of
them, so E last. A joint fit over every parameter the recordings reach then refines the lot,
each channel weighted by the inverse of its residual RMS after the stages (its noise, when
the model is right: the maximum-likelihood weighting for Gaussian noise of unknown level).

Standard errors come from the Jacobian of the joint fit, cov = s^2 (J^T J)^-1. A coordinate
is unidentifiable when the channels given cannot see it (its Jacobian column is zero) or
cannot tell it from the others (standard error above IDENTIFIABLE_STD: 50% of the value for
a log coordinate, a 50% change of p per volt for a relative slope). Those are fixed at their
initial values and the joint fit is repeated without them: they are reported, never
invented. The errors assume the model right and the noise white; model error makes them
optimistic.
"""
from dataclasses import dataclass, field
import math
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import least_squares

from ipmc_common.progress import Progress
from ipmc_sim.model.coupling import Coupling
from ipmc_sim.model.errors import ConfigError, ModelError
from ipmc_sim.model.parameters import MaterialParameters

from .parametrization import CIRCUIT, COUPLING, STIFFNESS, Parametrization
from .predictions import BlockedForceTable, RecordingModel, nrmse

IDENTIFIABLE_STD = 0.5
# A coordinate whose e-fold change moves the weighted residuals (noise units) by less than
# this is not seen by the recordings.
ZERO_COLUMN = 1e-6
FAILED_RESIDUAL = 1e3       # residual of a parameter set the model cannot simulate
# A fit stops when an iteration lowers its cost by less than this share, or at its budget.
# Kept tight on purpose: with 1e-6 an electrolysis refit whose onset voltage starts at its
# bound stopped on the slow first steps, before the basin (a subtle benchmark case went
# from named to unexplained), although 1e-6 of the cost is a chi-square change below 0.1.
FTOL = 1e-10


@dataclass(frozen=True)
class Extension:
    """More physics fitted with Table 2.2 (diagnose's augmentations): its coordinates x with
    start and bounds, the channels it changes (it joins the first stage that compares one of
    them: fitted with the entries it trades with, before a later stage builds on them), and
    the predictions with it, predict(model, params, x, channels) -> {channel: values at the
    recorded samples}."""

    names: Tuple[str, ...]
    x0: np.ndarray
    low: np.ndarray
    high: np.ndarray
    channels: Tuple[str, ...]
    predict: Callable


@dataclass(frozen=True)
class Stage:
    name: str
    entries: tuple          # material file keys fitted
    channels: tuple         # channels compared


@dataclass
class StageResult:
    name: str
    parameters: List[str]
    channels: List[str]
    cost: float             # half the sum of squared weighted residuals at the end
    evaluations: int
    wall_s: float


@dataclass
class Calibration:
    """What `calibrate` found."""

    params: MaterialParameters
    initial: MaterialParameters              # as given (its own identification sample)
    parametrization: Parametrization
    theta: np.ndarray
    fitted: np.ndarray                       # bool per coordinate: fitted (identifiable)
    std_error: np.ndarray                    # per coordinate (NaN: not fitted)
    correlation: np.ndarray                  # among the fitted coordinates
    unidentifiable: Dict[str, str]           # coordinate -> why
    stages: List[StageResult]
    fit_nrmse: Dict[str, Dict[str, float]]
    holdout_nrmse: Dict[str, Dict[str, float]] = field(default_factory=dict)
    predictions: Dict[str, Dict[str, np.ndarray]] = field(default_factory=dict)
    initial_predictions: Dict[str, Dict[str, np.ndarray]] = field(default_factory=dict)
    wall_s: float = 0.0
    extension_values: Optional[np.ndarray] = None    # x of the Extension, when one was fitted
    extension_names: Tuple[str, ...] = ()

    @property
    def names(self) -> List[str]:
        return self.parametrization.names + list(self.extension_names)


def plan(models: Sequence[RecordingModel]) -> Tuple[List[Stage], Dict[str, str]]:
    """The stages the given recordings allow, and why each entry they leave out is left."""
    have = {c for m in models for c in m.channels}
    stages, held = [], {}
    if 'current_a' in have:
        stages.append(Stage('circuit', CIRCUIT, ('current_a',)))
    else:
        held.update({e: 'no current recorded' for e in CIRCUIT})
    if 'force_n' in have:
        stages.append(Stage('coupling', COUPLING, ('force_n',)))
        if 'displacement_m' in have:
            stages.append(Stage('stiffness', STIFFNESS, ('displacement_m',)))
        else:
            held['E_Pa'] = 'no free displacement recorded'
    elif 'displacement_m' in have:
        # Without a force the displacement sees the coupling gain over E only: E stays put.
        stages.append(Stage('coupling', COUPLING, ('displacement_m',)))
        held['E_Pa'] = ('free displacement sees K / E only, so K is fitted for the initial E '
                        '(a blocked-force recording separates them)')
    else:
        held.update({e: 'no blocked force and no free displacement recorded'
                     for e in COUPLING + STIFFNESS})
    return stages, held


class Objective:
    """Weighted residuals of the chosen channels of every recording, as a function of the
    free coordinates (the others held at theta0)."""

    def __init__(self, models, parametrization: Parametrization, theta0, free, channels,
                 weights: Dict[tuple, float], extension: Optional[Extension] = None):
        self.models, self.parametrization = models, parametrization
        self.extension = extension
        self.theta0, self.free = np.array(theta0, float), np.asarray(free, int)
        self.channels = tuple(channels)
        self.weights = weights
        self.tables = {m.name: BlockedForceTable.of(m.recording.info.geometry) for m in models
                       if 'force_n' in m.channels and 'force_n' in self.channels}
        # Every |V| any recording visits, those outside this stage's channels included: a
        # stage fitted on 1-3 V blocked steps can otherwise move C_EM's voltage slopes to
        # where its poles turn complex near 0 V, and the sine and the loop, fitted in the
        # next stages, cannot be simulated any more.
        self.levels_v = np.unique(np.concatenate([np.abs(m.input_v) for m in models]))
        self.evaluations = 0
        self.last = None             # (x, residuals) of the last counted evaluation
        self.size = sum(int(np.isfinite(m.measured[c]).sum()) for m in models
                        for c in self._channels_of(m))

    def _channels_of(self, model):
        return [c for c in model.channels if c in self.channels]

    def theta(self, x) -> np.ndarray:
        theta = self.theta0.copy()
        theta[self.free] = x
        return theta

    def predict(self, model, theta, channels):
        """The channels of one recording at coordinates theta (Table 2.2's, then the
        extension's)."""
        n = len(self.parametrization.names)
        params = self.parametrization.to_params(theta[:n])
        if self.extension is None:
            return model.predict(params, channels, self.tables.get(model.name))
        return self.extension.predict(model, params, theta[n:], channels)

    def __call__(self, x) -> np.ndarray:
        """The residuals at x, counted, and kept as the f0 of the Jacobian taken there."""
        self.evaluations += 1
        f = self.residuals(x)
        self.last = (np.array(x, float), f)
        return f

    def residuals(self, x) -> np.ndarray:
        """The residuals at x (not counted: the Jacobian's points, evaluated elsewhere)."""
        theta = self.theta(x)
        try:
            Coupling(self.parametrization.to_params(theta[:len(self.parametrization.names)])
                     ).modes(self.levels_v)
        except (ModelError, ValueError, FloatingPointError):
            return np.full(self.size, FAILED_RESIDUAL)
        parts = []
        for model in self.models:
            channels = self._channels_of(model)
            if not channels:
                continue
            try:
                predicted = self.predict(model, theta, channels)
            except (ModelError, ValueError, FloatingPointError):
                return np.full(self.size, FAILED_RESIDUAL)
            for c in channels:
                y = model.measured[c]
                ok = np.isfinite(y)
                r = (predicted[c][ok] - y[ok]) * self.weights[model.name, c]
                parts.append(np.where(np.isfinite(r), r, FAILED_RESIDUAL))
        return np.concatenate(parts)


def spread_weights(models) -> Dict[tuple, float]:
    """1 / ||y - mean(y)|| per recording and channel: every channel counts as its NRMSE."""
    out = {}
    for m in models:
        for c, y in m.measured.items():
            ok = y[np.isfinite(y)]
            spread = float(np.linalg.norm(ok - ok.mean()))
            out[m.name, c] = 1.0 / spread if spread > 0 else 1.0
    return out


def forward_differences(objective: Objective, x, bounds, evaluate_all) -> np.ndarray:
    """The Jacobian of `objective` at x by forward differences taken as scipy's '2-point'
    takes them (step sqrt(eps) max(1, |x|), of the sign of x, turned back where it would
    leave the bounds), its points evaluated by `evaluate_all(function, points)`, a map-like
    that may run them in other processes (parallel.Workers.differences)."""
    x = np.asarray(x, float)
    low, high = bounds
    if objective.last is not None and np.array_equal(objective.last[0], x):
        f0 = objective.last[1]
    else:
        f0 = objective(x)
    h = math.sqrt(np.finfo(float).eps) * np.where(x >= 0, 1.0, -1.0) * np.maximum(1.0, np.abs(x))
    to_low, to_high = x - low, high - x
    outside = (x + h < low) | (x + h > high)
    fits = np.abs(h) <= np.maximum(to_low, to_high)
    h = np.where(outside & fits, -h, h)
    h = np.where(~fits, np.where(to_high >= to_low, to_high, -to_low), h)
    points = []
    for j in range(x.size):
        point = x.copy()
        point[j] = x[j] + h[j]
        points.append(point)
    columns = list(evaluate_all(objective.residuals, points))
    objective.evaluations += len(points)
    # Row by row, then transposed, as scipy lays it out: the same memory order gives the
    # trust-region solve the same rounding, so the fit takes the same path as without
    # `differences`.
    J_transposed = np.empty((x.size, f0.size))
    for j, f in enumerate(columns):
        J_transposed[j] = (f - f0) / ((x[j] + h[j]) - x[j])
    return J_transposed.T


def _evaluate_here(function, points) -> list:
    return [function(x) for x in points]


def _solve(objective: Objective, x0, bounds, max_evaluations, differences=None,
           progress: Progress = None):
    """least_squares within a budget of model evaluations: scipy's max_nfev leaves out the
    len(x0) evaluations of each finite-difference Jacobian, so it is set per iteration.
    `differences` (optional): the map-like forward_differences evaluates the Jacobians'
    points with (other processes); without it they are evaluated here. `progress`
    (optional) hears the evaluations so far after each (the objective itself is sent to
    other processes, and a progress line is not)."""
    low, high = bounds
    iterations = max(3, max_evaluations // (len(x0) + 1))
    report = (progress or Progress.silent()).advance

    def residuals(x):
        f = objective(x)
        report(objective.evaluations)
        return f
    # The differences are taken here, not by scipy, in one process as on several: the
    # fit then takes the same path whatever the cores (scipy's '2-point' budgets its
    # evaluations otherwise, and a fit on one core ended elsewhere than on two).
    evaluate_all = differences or _evaluate_here

    def jac(x):
        J = forward_differences(objective, x, (low, high), evaluate_all)
        report(objective.evaluations)
        return J
    return least_squares(residuals, x0, jac=jac, bounds=(low, high), method='trf',
                         x_scale=1.0, max_nfev=iterations, xtol=1e-10, ftol=FTOL, gtol=1e-10)


def fit_statistics(J: np.ndarray, residual: np.ndarray):
    """Standard errors and correlations from the Jacobian at the optimum.

    The columns are scaled to unit length first: channels weighted by their noise can make
    one column 1e6 times another (a noise-free current against a laser), and an inverse
    that cut small singular values relative to the largest would drop exactly the weakly
    determined combinations whose variance matters."""
    n, p = J.shape
    s2 = float(residual @ residual) / max(n - p, 1)
    norms = np.linalg.norm(J, axis=0)
    scale = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 0.0)
    _, sv, vt = np.linalg.svd(J * scale, full_matrices=False)
    with np.errstate(divide='ignore'):
        inv_sv2 = np.where(sv > 1e-12 * sv.max(initial=0.0), 1.0 / sv ** 2, np.inf)
    cov_scaled = (vt.T * np.where(np.isfinite(inv_sv2), inv_sv2, 0.0)) @ vt
    # A direction the data cannot see at all: infinite variance for every coordinate in it.
    blind = np.isinf(inv_sv2)
    std = np.sqrt(np.clip(np.diag(cov_scaled), 0.0, None)) * scale * math.sqrt(s2)
    if blind.any():
        std[np.any(np.abs(vt[blind]) > 1e-6, axis=0)] = np.inf
    cov = cov_scaled * np.outer(scale, scale) * s2
    with np.errstate(invalid='ignore', divide='ignore'):
        corr = cov / np.outer(std, std)
    return std, np.nan_to_num(np.clip(corr, -1.0, 1.0))


def _simulates(models, params) -> bool:
    try:
        for m in models:
            m.predict(params)
    except ModelError:
        return False
    return True


def calibrate(models: Sequence[RecordingModel], initial: MaterialParameters,
              holdout: Sequence[RecordingModel] = (), max_evaluations: int = 2000,
              extension: Optional[Extension] = None, differences=None,
              progress: Progress = None) -> Calibration:
    """Fit Table 2.2 (and the extension's coordinates, with the stage of its channel) to
    `models`; predict `holdout` with the result. `differences` (optional): a map-like for
    the finite-difference Jacobians' points (parallel.Workers.differences; the recordings
    and the extension are then sent to other processes, so they must pickle). `progress`
    (optional): told each stage and its model runs so far, of at most max_evaluations."""
    start = time.perf_counter()
    progress = progress or Progress.silent()
    if not models:
        raise ValueError('calibrate needs at least one recording to fit')
    for m in list(models) + list(holdout):
        try:
            m.predict(initial)
        except ModelError as err:
            raise ConfigError(f"recording '{m.name}': the initial parameters cannot simulate "
                              f'it: {err}') from err
    max_v = max(m.max_voltage_v for m in models)
    par = Parametrization.around(initial, max_v)
    theta = par.clipped(par.to_theta(par.base))
    low_all, high_all = par.bounds()
    n_table = theta.size
    names = list(par.names)
    if extension is not None:
        names += list(extension.names)
        theta = np.concatenate([theta, extension.x0])
        low_all = np.concatenate([low_all, extension.low])
        high_all = np.concatenate([high_all, extension.high])
    theta_initial = theta.copy()
    weights = spread_weights(models)
    stages = []
    reached = []
    planned, held = plan(models)
    joined = False
    for stage in planned:
        free = par.indices(stage.entries)
        if extension is not None and not joined and \
                set(extension.channels) & set(stage.channels):
            free, joined = free + list(range(n_table, theta.size)), True
        reached += free
        t0 = time.perf_counter()
        progress.stage(stage.name, total=max_evaluations, bounded=True)
        objective = Objective(models, par, theta, free, stage.channels, weights, extension)
        fit = _solve(objective, theta[free], (low_all[free], high_all[free]), max_evaluations,
                     differences, progress)
        theta = objective.theta(fit.x)
        stages.append(StageResult(stage.name, [names[i] for i in free],
                                  list(stage.channels), float(fit.cost),
                                  objective.evaluations, time.perf_counter() - t0))
    if extension is not None and not joined:      # its channel has no stage: the joint
        reached += list(range(n_table, theta.size))

    # Joint refinement, each channel weighted by its residual after the stages.
    channels = sorted({c for m in models for c in m.channels})
    try:
        joint_weights = _residual_weights(models, theta, channels,
                                          Objective(models, par, theta, [], channels, weights,
                                                    extension))
    except ModelError:          # the stages ended where the exact model fails: keep theirs
        joint_weights = weights
    free = sorted(set(reached))
    unidentifiable: Dict[int, str] = {i: held.get(par.entry_of(i), 'not reached')
                                      if i < n_table else 'its channel was not recorded'
                                      for i in range(len(theta)) if i not in free}
    std_free, corr, stats_of = np.array([]), np.zeros((0, 0)), []
    kept_fitted = set()          # set aside, but held at the fitted value (see below)
    J, converged = None, False   # of the last joint fit, columns `columns`
    for _ in range(len(theta)):
        if not free:
            break
        if J is None:
            t0 = time.perf_counter()
            progress.stage('joint', total=max_evaluations, bounded=True)
            objective = Objective(models, par, theta, free, channels, joint_weights,
                                  extension)
            fit = _solve(objective, theta[free], (low_all[free], high_all[free]),
                         max_evaluations, differences, progress)
            theta = objective.theta(fit.x)
            stages.append(StageResult('joint', [names[i] for i in free], channels,
                                      float(fit.cost), objective.evaluations,
                                      time.perf_counter() - t0))
            J, residual, columns = fit.jac, fit.fun, list(free)
            converged = fit.status > 0       # 0: it ran out of evaluations
        else:
            # Those set aside last were held where they were and the fit had converged:
            # the others' optimum has not moved, and a fit with them held has the
            # statistics of J's other columns.
            J, columns = J[:, [columns.index(i) for i in free]], list(free)
        norms = np.linalg.norm(J, axis=0)
        unseen = [free[j] for j in np.flatnonzero(norms <= ZERO_COLUMN)]
        std_free, corr = fit_statistics(J, residual)
        stats_of = list(free)
        if unseen:
            for i in unseen:
                unidentifiable[i] = 'the recordings do not depend on it'
        else:
            worst = int(np.argmax(std_free))
            if std_free[worst] <= IDENTIFIABLE_STD:
                break
            partner = _strongest_partner(corr, worst, free, names)
            unidentifiable[free[worst]] = (
                f'standard error {std_free[worst]:.2g} in its coordinate'
                + (f' (correlated with {partner})' if partner else ''))
            unseen = [free[worst]]
        for i in unseen:
            if i >= n_table:
                # An extension's coordinate stays where the fit put it: its start is the
                # library's guess, not a measured entry (a drying time constant run to the
                # linear-loss limit would otherwise be put back at 3000 s and the joint fit
                # done again from there).
                kept_fitted.add(i)
                unidentifiable[i] += ' (held at its fitted value)'
                continue
            fitted_value, theta[i] = theta[i], theta_initial[i]
            if not _simulates(models, par.to_params(theta[:n_table])):
                # Back at its initial value beside the others' fitted ones the strip cannot
                # be simulated (C_EM's poles turn complex): it keeps its fitted value.
                theta[i] = fitted_value
                kept_fitted.add(i)
                unidentifiable[i] += ' (held at its fitted value: the initial one cannot ' \
                    'be simulated with the others)'
            else:
                J = None             # a coordinate moved: fit the others again
        if not converged:
            J = None                 # the fit ran out of evaluations: go on from here
        free = [i for i in free if i not in unseen]
    progress.done()
    if free and free != stats_of:
        # The loop ran out with the last coordinates set aside after their statistics:
        # keep the statistics of those still fitted.
        keep = [stats_of.index(i) for i in free]
        std_free, corr = std_free[keep], corr[np.ix_(keep, keep)]
    elif not free:
        corr = np.zeros((0, 0))
    std = np.full(theta.size, np.nan)
    fitted = np.zeros(theta.size, bool)
    if free:
        std[free] = std_free
        fitted[free] = True
    moved = fitted.copy()
    moved[list(kept_fitted)] = True
    params = par.holding(par.to_params(theta[:n_table]), moved[:n_table])
    result = Calibration(params, initial, par, theta, fitted, std, corr,
                         {names[i]: why for i, why in sorted(unidentifiable.items())},
                         stages, {})
    if extension is not None:
        result.extension_values = theta[n_table:].copy()
        result.extension_names = tuple(extension.names)

    def predict(m):
        if extension is None:
            return m.predict(params)
        return extension.predict(m, params, result.extension_values, m.channels)
    for m in models:
        result.predictions[m.name] = predict(m)
        result.initial_predictions[m.name] = m.predict(initial)
        result.fit_nrmse[m.name] = {c: nrmse(m.measured[c], result.predictions[m.name][c])
                                    for c in m.channels}
    for m in holdout:
        result.predictions[m.name] = predict(m)
        result.initial_predictions[m.name] = m.predict(initial)
        result.holdout_nrmse[m.name] = {c: nrmse(m.measured[c], result.predictions[m.name][c])
                                        for c in m.channels}
    result.wall_s = time.perf_counter() - start
    return result


def _residual_weights(models, theta, channels, objective: Objective) -> Dict[tuple, float]:
    """1 / RMS residual per recording and channel at theta (floored at 1e-9 of the spread,
    so that a perfect channel cannot take all the weight)."""
    out = {}
    for m in models:
        predicted = objective.predict(m, theta, [c for c in m.channels if c in channels])
        for c, p in predicted.items():
            y = m.measured[c]
            ok = np.isfinite(y)
            rms = float(np.sqrt(np.mean((p[ok] - y[ok]) ** 2)))
            spread = float(np.std(y[ok]))
            out[m.name, c] = 1.0 / max(rms, 1e-9 * spread, 1e-300)
    return out


def _strongest_partner(corr, j, free, names) -> Optional[str]:
    row = np.abs(corr[j]).copy()
    row[j] = 0.0
    if not row.size or row.max() < 0.9:
        return None
    return names[free[int(np.argmax(row))]]


def relative_errors(found: MaterialParameters, truth: MaterialParameters, names,
                    voltages=(1.0, 2.0, 3.0)) -> Dict[str, float]:
    """|found / truth - 1| of the given material file keys (lines at each voltage)."""
    from .parametrization import values_at
    a, b = values_at(found, voltages), values_at(truth, voltages)
    return {k: abs(a[k] / b[k] - 1.0) for k in a
            if k.split('@')[0] in names and math.isfinite(a[k] / b[k])}
