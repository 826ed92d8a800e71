"""From the induced moment to what the tip does: chapter section 2.2.3's large-deflection
beam, the strip's bending modes and a polymer that relaxes under a stop.

Free strip, as the chapter computes it: the free length cut into segments of at most 1 mm,
each a small-deflection cantilever under the uniform moment M (deflection M ds^2 / (2 E I),
turn M ds / (E I)), chained from the clamp; the laser's spot, fixed at x_L along the
undeformed strip, reads the chain's height where it crosses x = x_L (linear between nodes;
NaN once it curls away). The continuous limit, the circular arc of curvature M / (E I)
(`arc_reading_m`), differs from it by up to 1e-3 at 0.6 rad of bend: the chapter's
segments are kept so that a `none` case is the chapter's model to rounding.

Blocked strip (a stop holds the tip at y = 0 and pushes in -y, a fixed direction): the
elastica E I theta'(s) = M + P (x_tip - x(s)), theta(0) = 0, y(L) = 0, solved for the tip
force P on a fine grid of s (fixed point on the moment arms, Newton on P), tabulated once
per recording in mu = M L / (E I) (the force scales as E I / L^2) and interpolated.
"""
import math

import numpy as np

from .effects import BeamMode, StressRelaxation
from .material import Strip

_NODES = 200
_CLAMPED_PINNED_RATIO = (3.9266023 / 1.8751041) ** 2    # omega_cp / omega_1 = 4.385
_SECOND_MODE_RATIO = (4.6940911 / 1.8751041) ** 2       # omega_2 / omega_1 = 6.267


SEGMENT_M = 1e-3


def free_reading_m(curvature_per_m: np.ndarray, laser_m: float, length_m: float) -> np.ndarray:
    """Height of the segmented strip (chapter section 2.2.3) under a uniform curvature
    M / (E I) [1/m] where it crosses x = x_L [m] (NaN where it no longer does)."""
    k = np.asarray(curvature_per_m, dtype=float)
    count = max(1, math.ceil(length_m / SEGMENT_M - 1e-9))
    ds = length_m / count
    turn = k * ds
    chord = ds + 1j * k * (ds * ds / 2.0)              # a segment's end in its own frame
    steps = np.arange(count)
    # node j+1 = sum over the segments before it of chord exp(i j turn)
    z = np.concatenate([np.zeros((k.size, 1), complex),
                        np.cumsum(chord[:, None] * np.exp(1j * np.outer(turn, steps)),
                                  axis=1)], axis=1)
    x, y = z.real, z.imag
    before = (x < laser_m).sum(axis=1)                  # nodes before the spot
    out = np.full(k.size, np.nan)
    ok = (before > 0) & (before < count + 1)
    rows = np.flatnonzero(ok)
    i0, i1 = before[rows] - 1, before[rows]
    x0, x1 = x[rows, i0], x[rows, i1]
    y0, y1 = y[rows, i0], y[rows, i1]
    out[rows] = y0 + (y1 - y0) * (laser_m - x0) / (x1 - x0)
    return out


def arc_reading_m(curvature_per_m: np.ndarray, laser_m: float, length_m: float) -> np.ndarray:
    """Height of the arc of curvature kappa at the spot x_L [m] (NaN where the strip no
    longer crosses x = x_L): the continuous limit of free_reading_m."""
    k = np.asarray(curvature_per_m, dtype=float)
    kx = k * laser_m
    ok = np.abs(kx) < 1.0
    with np.errstate(invalid='ignore'):
        root = np.sqrt(np.where(ok, 1.0 - kx * kx, 1.0))
        y = np.where(ok, k * laser_m ** 2 / (1.0 + root), np.nan)
        # the arc must reach the spot before the strip ends: s* = asin(k x) / k <= L
        s_star = np.where(np.abs(k) > 0, np.arcsin(np.clip(kx, -1, 1)) / np.where(
            k == 0, 1.0, k), laser_m)
    return np.where(s_star <= length_m, y, np.nan)


def _cumtrapz(f: np.ndarray, ds: float) -> np.ndarray:
    out = np.zeros_like(f)
    out[..., 1:] = np.cumsum(0.5 * (f[..., 1:] + f[..., :-1]), axis=-1) * ds
    return out


def blocked_elastica(mu: np.ndarray, laser_fraction: float):
    """Tip force P L^2 / (E I) (on the strip, +y) and the laser's height / L at x_L / L, for
    the dimensionless moments mu = M L / (E I) (arrays over mu)."""
    mu = np.asarray(mu, dtype=float)[:, None]
    s = np.linspace(0.0, 1.0, _NODES + 1)[None, :]
    ds = 1.0 / _NODES
    x = np.repeat(s, mu.shape[0], axis=0)
    p = -1.5 * mu[:, 0]                                 # small-deflection answer
    for _ in range(60):
        arm = x[:, -1:] - x
        theta = _cumtrapz(mu + p[:, None] * arm, ds)
        y_tip = np.sum(0.5 * (np.sin(theta[:, 1:]) + np.sin(theta[:, :-1])), axis=1) * ds
        d_theta = _cumtrapz(arm, ds)
        dy = np.cos(theta) * d_theta
        slope = np.sum(0.5 * (dy[:, 1:] + dy[:, :-1]), axis=1) * ds
        p_new = p - y_tip / slope
        x_new = _cumtrapz(np.cos(theta), ds)
        change = max(np.max(np.abs(p_new - p), initial=0.0),
                     np.max(np.abs(x_new - x), initial=0.0))
        p, x = p_new, x_new
        if change < 1e-12:
            break
    theta = _cumtrapz(mu + p[:, None] * (x[:, -1:] - x), ds)
    y = _cumtrapz(np.sin(theta), ds)
    x = _cumtrapz(np.cos(theta), ds)
    laser = np.array([np.interp(laser_fraction, xi, yi) for xi, yi in zip(x, y)])
    return p, laser


class BlockedTable:
    """The elastica of a blocked strip tabulated in mu over +-mu_max."""

    def __init__(self, mu_max: float, laser_fraction: float, points: int = 81):
        mu_max = max(float(mu_max), 1e-6) * 1.02
        self.mu = np.linspace(-mu_max, mu_max, points)
        p, laser = blocked_elastica(self.mu, laser_fraction)
        # ratio tables (smooth and even in mu) interpolate far better than the values
        safe = np.where(self.mu == 0, 1.0, self.mu)
        self.p_ratio = np.where(self.mu == 0, np.nan, p / safe)
        self.laser_ratio = np.where(self.mu == 0, np.nan, laser / safe)
        for table in (self.p_ratio, self.laser_ratio):
            mid = table.size // 2
            if np.isnan(table[mid]):
                table[mid] = 0.5 * (table[mid - 1] + table[mid + 1])

    def force_and_laser(self, mu: np.ndarray):
        mu = np.asarray(mu, dtype=float)
        return (mu * np.interp(mu, self.mu, self.p_ratio),
                mu * np.interp(mu, self.mu, self.laser_ratio))


def second_order(u: np.ndarray, dt: float, omega: float, zeta: float) -> np.ndarray:
    """y'' + 2 zeta omega y' + omega^2 y = omega^2 u, from rest at u[0], u linear between
    the uniform grid's points (exact discretisation, scipy.signal.lsim)."""
    from scipy import signal  # (only here: slow to import, and most cases have no mode)
    a = np.array([[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]])
    b = np.array([[0.0], [omega * omega]])
    sys = signal.StateSpace(a, b, np.array([[1.0, 0.0]]), np.array([[0.0]]))
    t = np.arange(u.size) * dt
    _, y, _ = signal.lsim(sys, u, t, X0=[u[0], 0.0])
    return np.asarray(y, dtype=float)


def first_order(u: np.ndarray, dt: float, tau: float, y0: float) -> np.ndarray:
    """tau y' = u - y, u linear between points (exact recurrence)."""
    e = math.exp(-dt / tau)
    c1 = 1.0 - tau / dt * (1.0 - e)          # weight of u[k+1] for a linear segment
    c0 = (1.0 - e) - c1
    y = np.empty_like(u)
    y[0] = y0
    for k in range(u.size - 1):
        y[k + 1] = e * y[k] + c0 * u[k] + c1 * u[k + 1]
    return y


def _drag_oscillator(u: np.ndarray, dt: float, omega: float, zeta: float, drag: float,
                     ref: float) -> np.ndarray:
    """q'' + 2 zeta w q' + drag |q'| q' / (ref w) + w^2 (q - u) = 0 by RK4 (sub-stepped so
    that w dt <= 0.2), u linear between points; from rest at u[0]."""
    sub = max(1, math.ceil(omega * dt / 0.2))
    h = dt / sub
    c = drag / (ref * omega) if ref > 0 else 0.0
    q, v = float(u[0]), 0.0
    out = np.empty_like(u)
    out[0] = q
    w2, d = omega * omega, 2.0 * zeta * omega

    def acc(q, v, target):
        return -d * v - c * abs(v) * v - w2 * (q - target)

    for k in range(u.size - 1):
        u0, u1 = float(u[k]), float(u[k + 1])
        for j in range(sub):
            a0 = u0 + (u1 - u0) * j / sub
            am = u0 + (u1 - u0) * (j + 0.5) / sub
            a1 = u0 + (u1 - u0) * (j + 1) / sub
            k1q, k1v = v, acc(q, v, a0)
            k2q, k2v = v + 0.5 * h * k1v, acc(q + 0.5 * h * k1q, v + 0.5 * h * k1v, am)
            k3q, k3v = v + 0.5 * h * k2v, acc(q + 0.5 * h * k2q, v + 0.5 * h * k2v, am)
            k4q, k4v = v + h * k3v, acc(q + h * k3q, v + h * k3v, a1)
            q += h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
            v += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        out[k + 1] = q
    return out


def _cantilever_mode(beta: float, sigma: float, xi: np.ndarray) -> np.ndarray:
    return (np.cosh(beta * xi) - np.cos(beta * xi)
            - sigma * (np.sinh(beta * xi) - np.sin(beta * xi)))


_MODES = ((1.8751041, 0.7340955), (4.6940911, 1.0184664))


def _modal_shares(laser_fraction: float):
    """For a uniform curvature kappa (y = kappa L^2 xi^2 / 2): the laser's share of each of
    the first two modes, phi_n(xi_L) a_n / (kappa L^2), a_n the modal amplitude."""
    xi = np.linspace(0.0, 1.0, 2001)
    shares = []
    for beta, sig in _MODES:
        phi = _cantilever_mode(beta, sig, xi)
        a = np.trapezoid(0.5 * xi ** 2 * phi, xi) / np.trapezoid(phi * phi, xi)
        shares.append(float(_cantilever_mode(beta, sig, np.array([laser_fraction]))[0] * a))
    return shares


def free_laser(strip: Strip, curvature: np.ndarray, dt: float,
               mode: BeamMode = None) -> np.ndarray:
    """The true displacement at the laser spot on the fine grid [m], from the quasi-static
    curvature [1/m], through the strip's mode when there is one."""
    lb, xl = strip.length_beam_m, strip.laser_position_m
    if mode is None:
        return free_reading_m(curvature, xl, lb)
    w, z = mode.omega_rad_per_s, mode.zeta
    if mode.form == 'single':
        return free_reading_m(second_order(curvature, dt, w, z), xl, lb)
    if mode.form == 'drag':
        ref = float(np.max(np.abs(curvature), initial=0.0))
        return free_reading_m(_drag_oscillator(curvature, dt, w, z, mode.drag, ref), xl, lb)
    # two modes on top of the quasi-static (large-deflection) shape, in small deflection
    y = free_reading_m(curvature, xl, lb)
    w2 = w * _SECOND_MODE_RATIO
    for share, omega, zeta in zip(_modal_shares(xl / lb), (w, w2),
                                  (z, z * math.sqrt(w / w2))):
        static = share * curvature * lb * lb
        y = y + (second_order(static, dt, omega, zeta) - static)
    return y


def blocked_outputs(strip: Strip, moment_nm: np.ndarray, modulus_pa: np.ndarray, dt: float,
                    mode: BeamMode = None, relaxation: StressRelaxation = None,
                    relaxed0: float = 0.0):
    """(force on the stop [N], laser height at the spot [m], relaxation state at the end)
    on the fine grid of a blocked recording."""
    lb, inertia = strip.length_beam_m, strip.second_moment_m4
    m = np.asarray(moment_nm, dtype=float)
    relaxed_end = relaxed0
    if relaxation is not None:
        low = first_order(m, dt, relaxation.tau_s, relaxed0)
        relaxed_end = float(low[-1])
        m = m - relaxation.fraction * low
    ei = modulus_pa * inertia
    mu = m * lb / ei
    table = BlockedTable(np.max(np.abs(mu), initial=0.0), strip.laser_position_m / lb)
    p, laser = table.force_and_laser(mu)
    force = -p * ei / (lb * lb)
    if mode is not None:
        force = second_order(force, dt, mode.omega_rad_per_s * _CLAMPED_PINNED_RATIO,
                             mode.zeta)
    return force, laser * lb, relaxed_end
