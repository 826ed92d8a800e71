"""Voltage driver between the command and the IPMC electrodes."""
from dataclasses import dataclass
import math

import numpy as np

from .errors import ConfigError


@dataclass(frozen=True)
class VoltageDriver:
    """An ideal voltage source with symmetric output limits [V].

    Commands beyond +/- limit_v are clipped, as a real amplifier's rails would; the result
    reports which samples were clipped.
    """

    limit_v: float = 10.0

    def __post_init__(self):
        if not (isinstance(self.limit_v, (int, float)) and math.isfinite(self.limit_v)
                and self.limit_v > 0):
            raise ConfigError(f"'limit_v' must be in (0, inf) V, got {self.limit_v!r}")

    def apply(self, command_v: np.ndarray):
        """(applied voltage [V], clipped mask)."""
        command_v = np.asarray(command_v, dtype=float)
        if not np.all(np.isfinite(command_v)):
            k = int(np.flatnonzero(~np.isfinite(command_v))[0])
            raise ConfigError(f"'voltage' command must be finite, got {float(command_v[k])!r} "
                              f"at sample {k}")
        applied = np.clip(command_v, -self.limit_v, self.limit_v)
        return applied, applied != command_v
