"""Exact zero-order-hold discretisation tools for the model's small linear blocks.

Every linear block of the model (an electrode section, the coupling C_EM) has two states and,
while the input voltage is held, constant coefficients with two real distinct eigenvalues.
Over one sample of length h its state moves exactly as

    x(s) = x_ss + sum_j exp(lam_j s) P_j (x0 - x_ss),      0 <= s <= h,

with the spectral projectors P_1 = (A - lam_2 I)/(lam_1 - lam_2), P_2 = I - P_1. Everything
here works on stacks of samples (leading axis n) so that a whole input series is discretised
with array operations, and the resulting time-varying affine recurrence is solved by a
parallel prefix scan instead of a Python loop.
"""
import numpy as np
from scipy.special import exprel

from .errors import ModelError


def eigenvalues_2x2(A: np.ndarray, what: str) -> np.ndarray:
    """Eigenvalues (n, 2) of a stack of real 2x2 matrices (n, 2, 2), larger first.

    The model's blocks must have real distinct eigenvalues; anything else is reported as an
    error naming the block (`what`).
    """
    half_trace = 0.5 * (A[:, 0, 0] + A[:, 1, 1])
    det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    disc = half_trace ** 2 - det
    scale = np.maximum(half_trace ** 2, np.abs(det))
    if np.any(disc <= 1e-12 * scale):
        k = int(np.flatnonzero(disc <= 1e-12 * scale)[0])
        raise ModelError(f'{what}: eigenvalues not real and distinct at sample {k} '
                         f'(trace/2 = {half_trace[k]:g}, det = {det[k]:g})')
    root = np.sqrt(disc)
    return np.stack([half_trace + root, half_trace - root], axis=1)


def spectral_projectors(A: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Projectors (n, 2, 2, 2) with P[:, j] onto the eigenspace of lam[:, j]."""
    eye = np.eye(2)
    gap = (lam[:, 0] - lam[:, 1])[:, None, None]
    p0 = (A - lam[:, 1, None, None] * eye) / gap
    return np.stack([p0, eye - p0], axis=1)


def transition(projectors: np.ndarray, lam: np.ndarray, h: float) -> np.ndarray:
    """exp(A h) (n, 2, 2) from the spectral decomposition."""
    return np.einsum('nj,njab->nab', np.exp(lam * h), projectors)


def exp_convolution(a: np.ndarray, b: np.ndarray, h: float) -> np.ndarray:
    """Integral over s in [0, h] of exp(a (h - s)) exp(b s), elementwise; stable for a == b."""
    return h * np.exp(a * h) * exprel((b - a) * h)


def affine_scan(Phi: np.ndarray, g: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """Solve x[k+1] = Phi[k] x[k] + g[k] for k = 0..n-1; returns x (n + 1, m).

    A work-efficient prefix scan: consecutive pairs of steps are fused into one affine map,
    the half-length problem is solved recursively, and the odd states are filled in. The work
    is about 2n small matrix products, done as array operations.
    """
    n = Phi.shape[0]
    x = np.empty((n + 1, x0.shape[0]))
    x[0] = x0
    if n <= 32:
        for k in range(n):
            x[k + 1] = Phi[k] @ x[k] + g[k]
        return x
    half = n // 2
    even, odd = slice(0, 2 * half, 2), slice(1, 2 * half, 2)
    Phi_pair = Phi[odd] @ Phi[even]
    g_pair = np.einsum('kab,kb->ka', Phi[odd], g[even]) + g[odd]
    x[0:2 * half + 1:2] = affine_scan(Phi_pair, g_pair, x0)
    x[1:2 * half:2] = np.einsum('kab,kb->ka', Phi[even], x[0:2 * half - 1:2]) + g[even]
    if n % 2:
        x[n] = Phi[n - 1] @ x[n - 1] + g[n - 1]
    return x
