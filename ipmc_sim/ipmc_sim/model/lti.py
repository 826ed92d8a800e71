"""Exact zero-order-hold discretisation tools for the model's small linear blocks.

Every linear block of the model (an electrode section, the coupling C_EM) has two states and,
while the input voltage is held, constant coefficients with two real distinct eigenvalues.
Over an interval of length h its state moves exactly as

    x(s) = x_ss + sum_j exp(lam_j s) P_j (x0 - x_ss),      0 <= s <= h,

with the spectral projectors P_1 = (A - lam_2 I)/(lam_1 - lam_2), P_2 = I - P_1.

Everything here works on stacks over the n intervals of a series, stored component-major so
that each matrix entry is one contiguous array: vectors (2, n), matrices (2, 2, n), and
projector pairs (2, 2, 2, n). The recurrence from sample to sample that results is run by
the compiled loops of kernels.py.
"""
import numpy as np

from .errors import ModelError


def matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(2, 2, n) x (2, n) -> (2, n), written out: faster than a reduction over axis 1."""
    return np.stack([M[0, 0] * v[0] + M[0, 1] * v[1], M[1, 0] * v[0] + M[1, 1] * v[1]])


def matmul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(2, 2, n) x (2, 2, n) -> (2, 2, n)."""
    return np.stack([matvec(A, B[:, 0]), matvec(A, B[:, 1])], axis=1)


def eigenvalues_2x2(A: np.ndarray, what: str) -> np.ndarray:
    """Eigenvalues (2, n) of a stack of real 2x2 matrices (2, 2, n), larger first.

    The model's blocks must have real distinct eigenvalues; anything else is reported as an
    error naming the block (`what`).
    """
    half_trace = 0.5 * (A[0, 0] + A[1, 1])
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    disc = half_trace ** 2 - det
    bad = disc <= 1e-12 * np.maximum(half_trace ** 2, np.abs(det))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise ModelError(f'{what}: eigenvalues not real and distinct at sample {k} '
                         f'(trace/2 = {half_trace[k]:g}, det = {det[k]:g})')
    root = np.sqrt(disc)
    return np.stack([half_trace + root, half_trace - root])


def spectral_projectors(A: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Projectors (2, 2, 2, n); P[j] projects onto the eigenspace of lam[j]."""
    eye = np.eye(2)[:, :, None]
    p0 = (A - lam[1] * eye) / (lam[0] - lam[1])
    return np.stack([p0, eye - p0])


def transition(projectors: np.ndarray, lam: np.ndarray, h: float) -> np.ndarray:
    """exp(A h) (2, 2, n) from the spectral decomposition; h scalar or (n,) [s]."""
    decay = np.exp(lam * h)
    return decay[0] * projectors[0] + decay[1] * projectors[1]


def exprel(x: np.ndarray) -> np.ndarray:
    """(exp(x) - 1) / x, 1 at x = 0; accurate for every x because expm1 is (and several
    times faster than scipy.special.exprel)."""
    x = np.asarray(x, dtype=float)
    return np.divide(np.expm1(x), x, out=np.ones_like(x), where=x != 0.0)


def exp_convolution(a: np.ndarray, b: np.ndarray, h) -> np.ndarray:
    """Integral over s in [0, h] of exp(a (h - s)) exp(b s), elementwise (h scalar or array).

    Equal to exp(m h) (1 - exp(-|a - b| h)) / |a - b| with m the larger of a, b; in that form
    nothing overflows for long intervals, and a == b (the limit h exp(a h)) is filled in.
    """
    gap = np.abs(a - b)
    h = np.broadcast_to(h, gap.shape)
    ratio = np.divide(-np.expm1(-gap * h), gap, out=np.array(h, dtype=float), where=gap != 0.0)
    return ratio * np.exp(np.maximum(a, b) * h)
