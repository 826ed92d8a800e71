"""Faradaic current of water splitting across the strip (pure): the branch that bends nothing.

Above the decomposition voltage V_d the electrodes split the solvent. The reaction's
kinetics (Tafel: a current i0 (exp(eta_k / b) - 1) for a kinetic overpotential eta_k, b the
Tafel slope, i0 the exchange current) sit in series with the branch's own resistance 1 / G_F,
so that for eta = |V| - V_d > 0 the current I solves

    eta = I / G_F + b ln(1 + I / i0)

and is 0 below V_d. Small currents rise exponentially with the voltage (the kinetics take
nearly all of it), large ones linearly (the resistance does): b = 0 leaves the linear branch
G_F max(|V| - V_d, 0) alone.

Solved in closed form: with u = I + i0 = G_F b W, W e^W = z, z = i0 / (G_F b) exp((eta +
i0 / G_F) / b), W the Lambert W function of z, found from its logarithm (z overflows for
a small b) by Newton's method on q = ln W: e^q + q = ln z.
"""
import numpy as np

NEWTON_STEPS = 40      # a bound: ln z from -40 to 1e5 converges to 1e-15 in 6


def _log_lambert_w(log_z: np.ndarray) -> np.ndarray:
    """q = ln W(z) from ln z: the root of e^q + q = ln z. Both starts lie at or right of the
    root of a convex increasing function, so Newton's steps fall to it monotonically."""
    s = np.asarray(log_z, float)
    q = np.where(s > 1.0, np.log(np.maximum(s, 1.0)), s)
    for _ in range(NEWTON_STEPS):
        e = np.exp(q)
        step = (e + q - s) / (e + 1.0)
        q = q - step
        if np.all(np.abs(step) <= 1e-15 * np.maximum(1.0, np.abs(q))):
            break
    return q


def faradaic_current(voltage_v, conductance_s: float, onset_v: float,
                     tafel_slope_v: float = 0.0, exchange_current_a: float = 1.0):
    """The Faradaic current [A] at the voltage across the strip [V], of its sign: a branch of
    conductance conductance_s [S] from onset_v [V] on, behind Tafel kinetics of slope
    tafel_slope_v [V] and exchange current exchange_current_a [A] (0 V: none, linear)."""
    voltage_v = np.asarray(voltage_v, float)
    over = np.maximum(np.abs(voltage_v) - onset_v, 0.0)
    if tafel_slope_v <= 0.0:
        return np.sign(voltage_v) * conductance_s * over
    g, b, i0 = conductance_s, tafel_slope_v, exchange_current_a
    log_z = np.log(i0 / (g * b)) + (over + i0 / g) / b
    current = g * b * np.exp(_log_lambert_w(log_z)) - i0
    return np.sign(voltage_v) * np.where(over > 0.0, np.maximum(current, 0.0), 0.0)
