"""Laser displacement sensor looking at the beam (the chapter's rig: Banner LG10A65PU)."""
from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

from .beam import Beam
from .errors import ConfigError


@dataclass(frozen=True)
class LaserSensor:
    """A laser spot fixed at distance `position_m` from the clamp edge along the undeformed
    beam, measuring the beam's displacement perpendicular to it.

    resolution_m: quantisation step of the reading [m] (0: none; the LG10A65PU: 3e-6).
    noise_std_m: standard deviation of white Gaussian noise added before quantisation [m].
    seed: seed of the noise generator, so a run can be repeated exactly.
    """

    position_m: float
    resolution_m: float = 0.0
    noise_std_m: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ('position_m', 'resolution_m', 'noise_std_m'):
            value = getattr(self, name)
            low_ok = value > 0 if name == 'position_m' else value >= 0
            if not (isinstance(value, (int, float)) and math.isfinite(value) and low_ok):
                bound = '(0, L_B]' if name == 'position_m' else '[0, inf)'
                raise ConfigError(f"'{name}' must be in {bound} m, got {value!r}")

    def measure(self, beam: Beam, moment_nm: np.ndarray,
                rng: Optional[np.random.Generator] = None) -> np.ndarray:
        """Readings [m] of `beam` under a uniform moment [N m], one per sample; NaN where the
        beam has curled away from the spot.

        The noise comes from `rng`, or from a generator seeded with `seed` when none is given
        (a whole run at once); a caller reading sample by sample passes one generator along.
        """
        return self.observe(beam.displacement_at_x(moment_nm, self.position_m), rng)

    def observe(self, displacement_m: np.ndarray,
                rng: Optional[np.random.Generator] = None) -> np.ndarray:
        """Readings [m] of a displacement at the spot: noise, then quantisation."""
        reading = np.asarray(displacement_m, dtype=float)
        if self.noise_std_m > 0:
            rng = rng if rng is not None else np.random.default_rng(self.seed)
            reading = reading + rng.normal(0.0, self.noise_std_m, reading.shape)
        if self.resolution_m > 0:
            reading = np.round(reading / self.resolution_m) * self.resolution_m
        return reading
