"""What happens between the quasi-static beam and the laser reading on a real rig (pure).

The chapter's beam model is quasi-static: the strip takes its elastic curve at once. On the
rig the strip is a cantilever in water with a first bending mode, and the laser and its
electronics average and delay. `ReadingPath` applies, per sample, in this order:
  1. BeamMode: y'' + 2 z w y' + w^2 y = w^2 y_qs(t), the displacement at the laser driven
     by the quasi-static one, y_qs taken linear between samples (first-order hold) and
     discretised exactly for it; off when frequency_hz = 0;
  2. a delay, linear between samples when it is not a whole number of periods;
  3. a first-order low-pass of the samples, y_f,k = a y_f,k-1 + (1 - a) y_k, a = exp(-T/tau)
     (the laser's averaging); off when tau = 0.
Noise and quantisation come after it, in LaserSensor.observe.

`first_mode` gives the mode of a strip from its geometry, modulus and density and the medium
around it, for a rig that does not state its measured frequency.
"""
from collections import deque
from dataclasses import dataclass
import math

import numpy as np
from scipy.linalg import expm

from .errors import ConfigError


@dataclass(frozen=True)
class BeamMode:
    """First bending mode of the strip in its medium: natural frequency [Hz] (0: none, the
    quasi-static model) and damping ratio (water damps far more than air)."""

    frequency_hz: float = 0.0
    damping_ratio: float = 0.3

    def __post_init__(self):
        if not (math.isfinite(self.frequency_hz) and 0.0 <= self.frequency_hz <= 1e4):
            raise ConfigError(f"'mode_frequency_hz' must be in [0, 1e4] Hz, "
                              f"got {self.frequency_hz!r}")
        if not (math.isfinite(self.damping_ratio) and 0.0 < self.damping_ratio <= 10.0):
            raise ConfigError(f"'mode_damping_ratio' must be in (0, 10], "
                              f"got {self.damping_ratio!r}")

    def discretise(self, period_s: float):
        """(Phi, g0, g1): x_k+1 = Phi x_k + g0 u_k + g1 u_k+1 for x = (y, dy/dt) and an
        input u linear between samples."""
        w = 2.0 * math.pi * self.frequency_hz
        z = self.damping_ratio
        # State (y, y', u, u'), u' constant over the sample: the exponential gives the FOH.
        a = np.array([[0.0, 1.0, 0.0, 0.0],
                      [-w * w, -2.0 * z * w, w * w, 0.0],
                      [0.0, 0.0, 0.0, 1.0],
                      [0.0, 0.0, 0.0, 0.0]])
        m = expm(a * period_s)
        phi, from_u, from_slope = m[:2, :2], m[:2, 2], m[:2, 3] / period_s
        return phi, from_u - from_slope, from_slope


# Medium around the strip: density [kg/m^3] (its added mass) and a typical damping ratio of
# the first mode of a thin IPMC strip in it.
MEDIA = {'water': (998.0, 0.2), 'air': (1.2, 0.02)}
CANTILEVER_FIRST_ROOT = 1.8751   # beta_1 L of a clamped-free Euler-Bernoulli beam


def first_mode(geometry, youngs_modulus_pa: float, density_kg_per_m3: float, medium: str,
               damping_ratio: float = 0.0) -> BeamMode:
    """First bending mode of the free length L_B in `medium`:
        f1 = (beta_1 L)^2 / (2 pi L^2) sqrt(E I / mu),   mu = rho w t + (pi / 4) rho_m w^2,
    the second term the added mass of the fluid on a thin strip of width w (inviscid limit;
    viscosity adds a little more in water, so the true frequency is somewhat lower).
    damping_ratio 0 takes the medium's typical value (MEDIA)."""
    if medium not in MEDIA:
        raise ConfigError(f"'medium' must be one of {', '.join(MEDIA)}, got {medium!r}")
    if not (math.isfinite(density_kg_per_m3) and density_kg_per_m3 > 0):
        raise ConfigError(f"'strip_density_kg_per_m3' must be > 0 kg/m^3, "
                          f"got {density_kg_per_m3!r}")
    fluid_density, typical_damping = MEDIA[medium]
    w, t, length = geometry.width_m, geometry.thickness_m, geometry.length_beam_m
    mass_per_length = density_kg_per_m3 * w * t + 0.25 * math.pi * fluid_density * w * w
    omega = (CANTILEVER_FIRST_ROOT / length) ** 2 * math.sqrt(
        youngs_modulus_pa * geometry.second_moment_m4 / mass_per_length)
    return BeamMode(omega / (2.0 * math.pi), damping_ratio or typical_damping)


class ReadingPath:
    """Mode, delay and filter between the quasi-static displacement and the laser."""

    def __init__(self, mode: BeamMode, delay_s: float, filter_s: float, period_s: float):
        if not (math.isfinite(delay_s) and 0.0 <= delay_s <= 10.0):
            raise ConfigError(f"'sensor_delay_s' must be in [0, 10] s, got {delay_s!r}")
        if not (math.isfinite(filter_s) and 0.0 <= filter_s <= 100.0):
            raise ConfigError(f"'sensor_filter_s' must be in [0, 100] s, got {filter_s!r}")
        samples = delay_s / period_s
        whole = round(samples)
        if abs(samples - whole) < 1e-6:        # a whole number of periods: exact
            self.delay, self.fraction = int(whole), 0.0
        else:
            self.delay, self.fraction = int(math.floor(samples)), samples - math.floor(samples)
        self.mode = mode
        self.step = mode.discretise(period_s) if mode.frequency_hz > 0 else None
        self.keep = math.exp(-period_s / filter_s) if filter_s > 0 else 0.0
        self.reset(0.0)

    @property
    def passes_through(self) -> bool:
        return self.step is None and self.delay == 0 and self.fraction == 0.0 \
            and self.keep == 0.0

    def reset(self, displacement_m: float):
        """At rest at `displacement_m` (the quasi-static value)."""
        self.x = np.array([displacement_m, 0.0])
        self.last_input = displacement_m
        # The last delay + 2 values, newest last: y_k ... y_k-delay-1.
        self.history = deque([displacement_m] * (self.delay + 2), maxlen=self.delay + 2)
        self.filtered = displacement_m

    def through(self, displacement_m: np.ndarray) -> np.ndarray:
        """A whole series from rest at its first value: the first value as it is, then
        every later one as advance() gives it."""
        series = np.asarray(displacement_m, dtype=float)
        if series.size == 0 or self.passes_through:
            return series
        self.reset(float(series[0]))
        return np.array([series[0]] + [self.advance(float(y)) for y in series[1:]])

    def advance(self, displacement_m: float) -> float:
        """The next sample: quasi-static displacement at t_k+1 in, what reaches the laser's
        output at t_k+1 out (before noise). NaN (no reading) passes as NaN; the mode then
        holds its last input."""
        if self.passes_through:
            return displacement_m
        value = displacement_m
        if self.step is not None:
            u1 = displacement_m if math.isfinite(displacement_m) else self.last_input
            phi, g0, g1 = self.step
            self.x = phi @ self.x + g0 * self.last_input + g1 * u1
            self.last_input = u1
            value = float(self.x[0]) if math.isfinite(displacement_m) else math.nan
        if self.delay or self.fraction:
            self.history.append(value)
            value = self.history[-1 - self.delay]
            if self.fraction:           # y(t - (n + f) T) between y_k-n and y_k-n-1
                value = (1.0 - self.fraction) * value \
                    + self.fraction * self.history[-2 - self.delay]
        if self.keep:
            if math.isfinite(value):
                self.filtered = self.keep * self.filtered + (1.0 - self.keep) * value
                value = self.filtered
        return value
