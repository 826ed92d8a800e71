"""Segmented large-deflection beam (chapter section 2.2.3).

The free section (length L_B) is cut into segments of at most `segment_length_m` (1 mm by
default). Each segment is a small-deflection cantilever, clamped at its start with the slope
of the previous segment and loaded at its end by the bending moment M and the transverse
shear P of everything beyond it:

    v = M ds^2 / (2 E I) + P ds^3 / (3 E I),    phi = M ds / (E I) + P ds^2 / (2 E I).

Chaining the segments gives the whole elastic curve, valid for large deflections while each
segment's own deflection stays small. Coordinates: x along the undeformed beam from the clamp
edge, y perpendicular, positive toward where positive stress bends it. Point forces keep a
fixed direction (+y, as a load cell or an obstacle applies them); their moment arms come from
the deformed shape, found by fixed-point iteration.

The electrically induced moment is EIM = 2 sigma I / t (flexure formula at y = t / 2),
uniform along the free section because the stress is.
"""
import cmath
from dataclasses import dataclass
import math

import numpy as np

from ipmc_common.geometry import Geometry

from . import kernels
from .errors import ConfigError, ConvergenceError

_SHAPE_TOL_M = 1e-13      # fixed point on the deformed x coordinates
_FORCE_TOL_M = 1e-12      # tip position error accepted when solving for a tip force
_MAX_ITERATIONS = 100


@dataclass(frozen=True)
class PointForce:
    """A force in +y [N] at arc length `position_m` from the clamp edge, in (0, L_B]."""

    position_m: float
    force_n: object  # float, or an array with one value per sample


@dataclass(frozen=True)
class ElasticCurve:
    """Shape of the free section at n samples over its nodes; arrays (n, nodes)."""

    s: np.ndarray      # (nodes,) arc length of each node from the clamp edge [m]
    x: np.ndarray      # [m]
    y: np.ndarray      # [m]
    theta: np.ndarray  # slope angle [rad]

    @property
    def tip_displacement(self) -> np.ndarray:
        return self.y[:, -1]

    @property
    def tip_angle(self) -> np.ndarray:
        return self.theta[:, -1]

    def displacement_at_arc_length(self, position_m: float) -> np.ndarray:
        """y of the material point at arc length `position_m` [m], per sample."""
        i = int(np.clip(np.searchsorted(self.s, position_m), 1, self.s.size - 1))
        frac = (position_m - self.s[i - 1]) / (self.s[i] - self.s[i - 1])
        return self.y[:, i - 1] + frac * (self.y[:, i] - self.y[:, i - 1])

    def displacement_at_x(self, x_m: float) -> np.ndarray:
        """y where the curve crosses the line x = x_m (a fixed laser spot) [m]; NaN if the
        beam does not reach it."""
        k = (self.x < x_m).sum(axis=1)          # nodes before the spot (x grows along s)
        out = np.full(self.x.shape[0], np.nan)
        ok = (k > 0) & (k < self.x.shape[1])
        rows = np.flatnonzero(ok)
        i0, i1 = k[rows] - 1, k[rows]
        x0, x1 = self.x[rows, i0], self.x[rows, i1]
        y0, y1 = self.y[rows, i0], self.y[rows, i1]
        out[rows] = y0 + (y1 - y0) * (x_m - x0) / (x1 - x0)
        return out


class Beam:
    """The free section of one strip: geometry, stiffness E I and the segmentation."""

    def __init__(self, geometry: Geometry, youngs_modulus_pa: float,
                 segment_length_m: float = 1e-3):
        if not (isinstance(segment_length_m, (int, float)) and math.isfinite(segment_length_m)
                and 0 < segment_length_m <= geometry.length_beam_m):
            raise ConfigError(f"'segment_length_m' must be in (0, L_B = "
                              f"{geometry.length_beam_m:g}] m, got {segment_length_m!r}")
        self.geometry = geometry
        self.length_m = geometry.length_beam_m
        self.flexural_rigidity = youngs_modulus_pa * geometry.second_moment_m4  # E I [N m^2]
        self.segment_length_m = float(segment_length_m)

    def moment_from_stress(self, stress_pa):
        """EIM = 2 sigma I / t [N m]."""
        g = self.geometry
        return 2.0 * np.asarray(stress_pa) * g.second_moment_m4 / g.thickness_m

    def nodes(self, extra_positions=()) -> np.ndarray:
        count = max(1, math.ceil(self.length_m / self.segment_length_m - 1e-9))
        s = np.linspace(0.0, self.length_m, count + 1)
        if extra_positions:
            s = np.unique(np.concatenate([s, np.asarray(extra_positions, dtype=float)]))
        return s

    def shape(self, moment_nm, forces=()) -> ElasticCurve:
        """Elastic curve under a uniform moment [N m] (per sample) and point forces."""
        moment = np.atleast_1d(np.asarray(moment_nm, dtype=float))
        n = moment.shape[0]
        for f in forces:
            if not 0.0 < f.position_m <= self.length_m * (1 + 1e-12):
                raise ConfigError(f"'position_m' of a point force must be in (0, L_B = "
                                  f"{self.length_m:g}] m, got {f.position_m!r}")
        s = self.nodes([min(f.position_m, self.length_m) for f in forces])
        at_node = [int(np.argmin(np.abs(s - f.position_m))) for f in forces]
        load = [np.broadcast_to(np.asarray(f.force_n, dtype=float), (n,)) for f in forces]
        if not forces:
            return self._chain_uniform(s, moment)
        # Node-major arrays (nodes, n) keep each node's samples contiguous.
        x = np.repeat(s[:, None], n, axis=1)   # first guess: the undeformed beam
        for _ in range(_MAX_ITERATIONS):
            x_new, y, theta = self._chain(s, moment, x, at_node, load)
            change = np.max(np.abs(x_new - x), initial=0.0)
            x = x_new
            if change < _SHAPE_TOL_M:
                return ElasticCurve(s, x.T, y.T, theta.T)
        raise ConvergenceError(f'beam shape under point forces did not converge in '
                               f'{_MAX_ITERATIONS} iterations (last change {change:.3g} m)')

    def free_tip(self, moment_nm):
        """Tip x [m], y [m] and angle [rad] under the moment alone, per sample.

        The chained segments in closed form: segment k turns by k phi, phi = M ds / (E I), so
        the tip is the segment chord times sum_k exp(i k phi)
        = exp(i (N - 1) phi / 2) sin(N phi / 2) / sin(phi / 2). Same result as `shape`,
        without building the whole curve.
        """
        moment = np.atleast_1d(np.asarray(moment_nm, dtype=float))
        s = self.nodes()
        count, ds = s.size - 1, s[1] - s[0]
        phi = moment * (ds / self.flexural_rigidity)
        chord = ds + 1j * moment * (ds ** 2 / (2 * self.flexural_rigidity))
        with np.errstate(invalid='ignore', divide='ignore'):
            ratio = np.where(phi == 0.0, float(count),
                             np.sin(0.5 * count * phi) / np.sin(0.5 * phi))
        tip = chord * np.exp(0.5j * (count - 1) * phi) * ratio
        return tip.real, tip.imag, count * phi

    def free_tip_at(self, moment_nm: float):
        """free_tip of one sample in float arithmetic (a device stepped sample by sample):
        (x [m], y [m], angle [rad]) of the tip under the moment alone."""
        count = max(1, math.ceil(self.length_m / self.segment_length_m - 1e-9))
        ds = self.length_m / count
        phi = float(moment_nm) * (ds / self.flexural_rigidity)
        chord = complex(ds, float(moment_nm) * (ds ** 2 / (2 * self.flexural_rigidity)))
        ratio = float(count) if phi == 0.0 else math.sin(0.5 * count * phi) / math.sin(0.5 * phi)
        tip = chord * cmath.exp(0.5j * (count - 1) * phi) * ratio
        return tip.real, tip.imag, count * phi

    def displacement_at_x(self, moment_nm, x_m: float) -> np.ndarray:
        """y [m] where the curve under the moment alone [N m] (per sample) crosses the line
        x = x_m (a fixed laser spot); NaN where it does not reach it. The same numbers as
        shape(moment_nm).displacement_at_x(x_m), without building the curve (kernels.py)."""
        moment = np.atleast_1d(np.asarray(moment_nm, dtype=float))
        s = self.nodes()
        return kernels.displacement_at_x(moment, s[1] - s[0], s.size - 1,
                                         self.flexural_rigidity, float(x_m))

    def _chain_uniform(self, s, moment) -> ElasticCurve:
        """The same chaining under the moment alone: with equal segments every one turns by
        the same angle, so directions follow by complex rotation instead of trigonometry."""
        EI = self.flexural_rigidity
        ds = s[1] - s[0]
        turn = np.exp(1j * moment * (ds / EI))        # rotation per segment
        chord = ds + 1j * moment * (ds ** 2 / (2 * EI))  # segment end in its own frame
        z = np.zeros((s.size, moment.size), dtype=complex)
        direction = np.ones(moment.size, dtype=complex)
        for i in range(s.size - 1):
            z[i + 1] = z[i] + direction * chord
            direction = direction * turn
        theta = np.outer(np.arange(s.size), moment * (ds / EI))
        return ElasticCurve(s, z.real.T, z.imag.T, theta.T)

    def _chain(self, s, moment, x_arms, at_node, load):
        """One pass along the segments with moment arms from `x_arms`; (nodes, n) arrays."""
        EI = self.flexural_rigidity
        x = np.zeros((s.size, moment.size))
        y = np.zeros_like(x)
        theta = np.zeros_like(x)
        for i in range(s.size - 1):
            ds = s[i + 1] - s[i]
            # Loads beyond node i+1: bending moment there, and the shear they pass on.
            m_end = moment
            shear = 0.0
            for node, f in zip(at_node, load):
                if node > i:
                    m_end = m_end + f * (x_arms[node] - x_arms[i + 1])
                    shear = shear + f
            c, sn = np.cos(theta[i]), np.sin(theta[i])
            p_local = shear * c
            v = m_end * (ds ** 2 / (2 * EI)) + p_local * (ds ** 3 / (3 * EI))
            phi = m_end * (ds / EI) + p_local * (ds ** 2 / (2 * EI))
            x[i + 1] = x[i] + ds * c - v * sn
            y[i + 1] = y[i] + ds * sn + v * c
            theta[i + 1] = theta[i] + phi
        return x, y, theta

    def tip_force_for_displacement(self, moment_nm, tip_displacement_m) -> np.ndarray:
        """Force in +y that must be applied at the tip to hold it at y = tip_displacement [N]."""
        moment = np.atleast_1d(np.asarray(moment_nm, dtype=float))
        target = np.broadcast_to(np.asarray(tip_displacement_m, dtype=float), moment.shape)
        compliance = self.length_m ** 3 / (3 * self.flexural_rigidity)   # small-deflection
        # Start from superposition of the linear solutions, then secant steps.
        force = (target - moment * self.length_m ** 2 / (2 * self.flexural_rigidity)) / compliance
        error = self._tip_y(moment, force) - target
        # A second point, a force that would move the tip by L/1000, starts the secant.
        prev_force = force + 1e-3 * self.length_m / compliance
        prev_error = self._tip_y(moment, prev_force) - target
        for _ in range(_MAX_ITERATIONS):
            if np.max(np.abs(error)) < _FORCE_TOL_M:
                return force
            step = force - prev_force
            with np.errstate(divide='ignore', invalid='ignore'):
                slope = (error - prev_error) / step
            # Converged samples (step 0) and wild secants fall back to the linear compliance.
            slope = np.where(np.isfinite(slope) & (np.abs(slope) > 0.1 * compliance),
                             slope, compliance)
            prev_force, prev_error = force, error
            force = force - error / slope
            error = self._tip_y(moment, force) - target
        raise ConvergenceError(f'tip force did not converge in {_MAX_ITERATIONS} iterations '
                               f'(tip error {np.max(np.abs(error)):.3g} m)')

    def blocked_force(self, moment_nm) -> np.ndarray:
        """Force the tip exerts on a stop that holds it at y = 0 [N] (positive: pushes +y)."""
        return -self.tip_force_for_displacement(moment_nm, 0.0)

    def force_at_displacement(self, moment_nm, tip_displacement_m) -> np.ndarray:
        """Force the tip exerts on a stop holding it at y = tip_displacement [N] (Fig. 2.11)."""
        return -self.tip_force_for_displacement(moment_nm, tip_displacement_m)

    # One sample at a time (a device stepped sample by sample), compiled: the same
    # iterations as force_at_displacement and shape, in scalar arithmetic (kernels.py).
    def tip_force_at(self, moment_nm: float, tip_displacement_m: float) -> float:
        """force_at_displacement of one sample [N]: what the tip pushes on a stop holding
        it at y = tip_displacement_m [m], under the moment [N m]."""
        force = kernels.tip_force_for_displacement(
            float(moment_nm), float(tip_displacement_m), self.nodes(), self.length_m,
            self.flexural_rigidity, _SHAPE_TOL_M, _FORCE_TOL_M, _MAX_ITERATIONS)
        if not math.isfinite(force):
            raise ConvergenceError(f'tip force for y = {tip_displacement_m:g} m did not '
                                   f'converge in {_MAX_ITERATIONS} iterations')
        return -force

    def kernel_numbers(self):
        """(nodes [m], (E I [N m^2], L_B [m], shape tolerance [m], force tolerance [m],
        iterations)): what the compiled one-sample solves take (devices/shaft_kernel.py)."""
        return self.nodes(), np.array([self.flexural_rigidity, self.length_m, _SHAPE_TOL_M,
                                       _FORCE_TOL_M, float(_MAX_ITERATIONS)])

    def tip_loaded(self, moment_nm: float, tip_force_n: float, x_m: float):
        """One sample's curve under the moment [N m] and a force [N, +y] at the tip: (y
        where it crosses x = x_m [m], NaN if it does not reach it; the tip angle [rad]),
        as shape(...).displacement_at_x(x_m) and .tip_angle give them."""
        xs, ys, thetas = kernels.tip_loaded_shape(float(moment_nm), float(tip_force_n),
                                                  self.nodes(), self.flexural_rigidity,
                                                  _SHAPE_TOL_M, _MAX_ITERATIONS)
        if xs.size == 0:
            raise ConvergenceError(f'beam shape under a tip force did not converge in '
                                   f'{_MAX_ITERATIONS} iterations')
        k = int((xs < x_m).sum())               # nodes before the spot, as displacement_at_x
        y = math.nan
        if 0 < k < xs.size:
            y = ys[k - 1] + (ys[k] - ys[k - 1]) * (x_m - xs[k - 1]) / (xs[k] - xs[k - 1])
        return y, float(thetas[-1])

    def _tip_y(self, moment, tip_force) -> np.ndarray:
        return self.shape(moment, [PointForce(self.length_m, tip_force)]).tip_displacement
