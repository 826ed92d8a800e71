"""Iterative Feedback Tuning of the discrete PID (chapter section 2.4.3.2), pure maths.

One iteration uses two experiments with the same controller C(rho):
  1. normal:   reference r,          output y1,  control error e = r - y1;
  2. gradient: reference e = r - y1, output y2 = T e      (T = CG / (1 + CG)).
Then dy/drho_i = (1/C) (dC/drho_i) y2 (eq. 2.20), the gradient of J (eq. 2.16, written with
the chapter's y~ = y1 - r = -e), the Gauss-Newton matrix R (eq. 2.18) and the step
rho - gamma R^-1 dJ/drho (eq. 2.17).

The controller is the one `pid.Pid` runs with derivative_on='error' (the 1-DOF loop that
eq. 2.20 assumes), written in the delay operator q^-1 with F = (tau + T) - tau q^-1:
  C = Kp + Ki T q^-1 / (1 - q^-1) + Kd (1 - q^-1) / F = N / D,   D = (1 - q^-1) F,
  N = Kp D + Ki T q^-1 F + Kd (1 - q^-1)^2,
so (1/C) dC/drho is M / N with M = D, T q^-1 F, (1 - q^-1)^2 for Kp, Ki, Kd: one stable
filter per parameter when the controller's zeros (the roots of N) lie inside the unit circle.
All of this is exact only for a linear loop; saturation and the plant's voltage-dependent
parameters bias it (docs/ift-note.md).
"""
from dataclasses import dataclass

import numpy as np

from .cost import tracking_cost
from .errors import ConfigError
from .pid import Gains, PidConfig

PARAMETERS = ('kp', 'ki', 'kd')


class IftError(ValueError):
    """The data or the controller do not allow an IFT step."""


@dataclass(frozen=True)
class StepSizes:
    """gamma of eq. 2.17 per parameter (chapter: 1, 1, 0.5); dimensionless."""

    kp: float = 1.0
    ki: float = 1.0
    kd: float = 0.5

    def __post_init__(self):
        for name in PARAMETERS:
            value = getattr(self, name)
            if not (np.isfinite(value) and 0.0 < value <= 10.0):
                raise ConfigError(f"'step_size_{name}' must be in (0, 10], got {value!r}")

    def as_array(self) -> np.ndarray:
        return np.array([self.kp, self.ki, self.kd])

    def scaled(self, factor: float) -> 'StepSizes':
        return StepSizes(*(factor * self.as_array()))


def _polynomials(gains: Gains, config: PidConfig):
    """N and the three M of the module docstring, as coefficient arrays in q^-1."""
    if config.derivative_on != 'error':
        raise IftError("IFT's eq. 2.20 holds for the one-degree-of-freedom PID: "
                       "set 'derivative_on' to 'error'")
    T, tau = config.period_s, config.derivative_filter_s
    F = np.array([tau + T, -tau])
    difference = np.array([1.0, -1.0])
    D = np.convolve(difference, F)
    M = (D, T * np.concatenate(([0.0], F)), np.convolve(difference, difference))
    N = gains.kp * D + gains.ki * M[1] + gains.kd * M[2]
    return N, M


def controller_zeros(gains: Gains, config: PidConfig) -> np.ndarray:
    """Zeros of C in the q plane (roots of N); IFT needs them inside the unit circle."""
    N, _ = _polynomials(gains, config)
    return np.roots(np.trim_zeros(N, 'b')) if np.any(N[1:]) else np.array([])


def output_sensitivity(gains: Gains, config: PidConfig, y_gradient: np.ndarray) -> np.ndarray:
    """dy/drho for Kp, Ki, Kd, shape (3, n), from the gradient experiment's output [m]."""
    N, M = _polynomials(gains, config)
    if N[0] == 0.0:
        raise IftError('C has no direct term (Kp = Kd = 0): 1/C is not causal')
    zeros = controller_zeros(gains, config)
    if zeros.size and np.max(np.abs(zeros)) >= 1.0:
        raise IftError(f'the controller has a zero at |q| = {np.max(np.abs(zeros)):.4g} >= 1: '
                       '(1/C) dC/drho is unstable (Ki T too large against Kp)')
    # Imported here, not with the module: scipy.signal takes 1.3 s to import, and every
    # node reaches this module (through the tuning file's reader) without filtering.
    from scipy.signal import lfilter
    y2 = np.asarray(y_gradient, dtype=float)
    return np.vstack([lfilter(m, N, y2) for m in M])


@dataclass(frozen=True)
class IftStep:
    """One Gauss-Newton step. Units per parameter: J [m^2]; gradient [m^2 per gain unit]."""

    cost_j: float                 # eq. 2.15 of the normal experiment [m^2] (plus
                                  # lambda/(2N) sum u^2 with an effort weight)
    gradient: np.ndarray          # dJ/drho, eq. 2.16
    hessian: np.ndarray           # R, eq. 2.18
    proposed: np.ndarray          # -gamma R^-1 dJ/drho before the 100% rule
    step: np.ndarray              # what was applied
    limit_factor: float           # 1: unlimited; < 1: the 100% rule scaled the step
    gains: Gains                  # rho_{i+1}


def gauss_newton_step(gains: Gains, config: PidConfig, error_normal: np.ndarray,
                      y_gradient: np.ndarray, step_sizes: StepSizes = StepSizes(),
                      max_change: float = 1.0, use: np.ndarray = None,
                      effort_weight: float = 0.0, u_normal: np.ndarray = None,
                      u_gradient: np.ndarray = None) -> IftStep:
    """rho_{i+1} from the normal experiment's control error e = r - y1 [m] and the gradient
    experiment's output y2 [m] (same length, same sample period as `config`).

    `use` (bool per sample, default all) selects the samples that enter J's gradient and R;
    the filters always run over the whole record so their states stay right.

    `effort_weight` lambda [m^2/V^2] > 0 tunes for Hjalmarsson's criterion
    J = 1/(2N) sum(e^2 + lambda u^2) instead of eq. 2.15 (lambda = 0, the chapter's): it
    needs the normal experiment's voltage u1 and the gradient experiment's u2 [V], since
    du/drho = (1/C) dC/drho u2 as dy/drho = (1/C) dC/drho y2 (u = C S r, u2 = C S^2 r). A
    loop that chatters pays for it in J and IFT moves away from it.

    The 100% rule: the step is scaled down as a whole (keeping its direction) until no gain
    changes by more than max_change times its scale, where the scale is the gain itself,
    except for Kd, whose scale is max(Kd, Kp T): Kd starts at 0 and would otherwise never
    move; Kp T is the derivative gain whose action on a one-sample error change equals Kp's.
    """
    e = np.asarray(error_normal, dtype=float)
    y2 = np.asarray(y_gradient, dtype=float)
    if e.shape != y2.shape or e.ndim != 1 or e.size < 3:
        raise IftError(f'the two experiments must have the same number of samples (>= 3), '
                       f'got {e.shape} and {y2.shape}')
    if not (np.all(np.isfinite(e)) and np.all(np.isfinite(y2))):
        raise IftError('an experiment has missing (non-finite) samples')
    dy = output_sensitivity(gains, config, y2)
    mask = np.ones(e.size, bool) if use is None else np.asarray(use, bool)
    n = int(mask.sum())
    if n < 3:
        raise IftError(f'only {n} samples are usable for the gradient')
    cost = tracking_cost(e)
    gradient = dy[:, mask] @ -e[mask] / n          # eq. 2.16: mean of y~ dy/drho, y~ = -e
    hessian = dy[:, mask] @ dy[:, mask].T / n
    if effort_weight:
        if effort_weight < 0 or u_normal is None or u_gradient is None:
            raise IftError("'effort_weight' must be >= 0 and comes with both experiments' "
                           'voltages')
        u1, u2 = (np.asarray(x, dtype=float) for x in (u_normal, u_gradient))
        if u1.shape != e.shape or u2.shape != e.shape:
            raise IftError('the voltages must have one sample per error sample')
        du = output_sensitivity(gains, config, u2)
        cost += effort_weight * tracking_cost(u1)
        gradient = gradient + effort_weight * (du[:, mask] @ u1[mask] / n)
        hessian = hessian + effort_weight * (du[:, mask] @ du[:, mask].T / n)
    try:
        direction = np.linalg.solve(hessian, gradient)
    except np.linalg.LinAlgError as exc:
        raise IftError('the Gauss-Newton matrix R is singular') from exc
    proposed = -step_sizes.as_array() * direction
    rho = np.array([gains.kp, gains.ki, gains.kd])
    scale = rho.copy()
    scale[2] = max(gains.kd, gains.kp * config.period_s)
    with np.errstate(divide='ignore', invalid='ignore'):
        ratios = np.where(proposed != 0.0, max_change * scale / np.abs(proposed), np.inf)
    factor = float(min(1.0, np.min(ratios)))
    step = factor * proposed
    new = np.maximum(rho + step, 0.0)    # gains stay >= 0 (Kd from 0 may ask for less)
    return IftStep(cost, gradient, hessian, proposed, new - rho, factor, Gains(*new))

