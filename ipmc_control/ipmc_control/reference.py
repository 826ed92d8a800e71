"""Reference trajectories of the loop's signal, sampled at t_k = k T (pure; mirrors
ReferenceSpec.msg). Values are in the signal's unit (signals.py: m, or rad on a joint)."""
from dataclasses import dataclass, field
import math
from typing import Tuple

import numpy as np

from ipmc_common.checks import check_range

from .errors import ConfigError
from .signals import WIDEST_REFERENCE

KINDS = ('stairs', 'levels', 'step', 'sine')


@dataclass(frozen=True)
class Reference:
    """kind: 'stairs' (+A, 0, -A, 0, each hold_s, then 0), 'levels' (levels_m each hold_s,
    then the last), 'step' (A), 'sine' (A sin(2 pi f t)). A = amplitude_m [m, or rad on a
    joint]; within the widest signal's limit here, its own signal's by
    signals.check_reference."""

    kind: str
    amplitude_m: float = 0.0
    hold_s: float = 15.0
    frequency_hz: float = 0.0
    levels_m: Tuple[float, ...] = field(default_factory=tuple)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"'reference.kind' must be one of {', '.join(KINDS)}, "
                              f"got {self.kind!r}")
        check_range('reference.amplitude_m', self.amplitude_m, -WIDEST_REFERENCE,
                    WIDEST_REFERENCE, 'm or rad')
        if self.kind in ('stairs', 'levels'):
            check_range('reference.hold_s', self.hold_s, 0.0, 1e5, 's', low_open=True)
        if self.kind == 'sine':
            check_range('reference.frequency_hz', self.frequency_hz, 0.0, 100.0, 'Hz',
                        low_open=True)
        if self.kind == 'levels':
            if not self.levels_m:
                raise ConfigError("'reference.levels_m' must hold at least one level for "
                                  "kind 'levels'")
            for i, level in enumerate(self.levels_m):
                check_range(f'reference.levels_m[{i}]', level, -WIDEST_REFERENCE,
                            WIDEST_REFERENCE, 'm or rad')
        object.__setattr__(self, 'levels_m', tuple(float(v) for v in self.levels_m))

    def at(self, t_s: float) -> float:
        """Reference [m or rad] at time t_s [s] since the start of the experiment."""
        if self.kind == 'step':
            return self.amplitude_m
        if self.kind == 'sine':
            return self.amplitude_m * math.sin(2.0 * math.pi * self.frequency_hz * t_s)
        levels = (self.levels_m if self.kind == 'levels'
                  else (self.amplitude_m, 0.0, -self.amplitude_m, 0.0))
        # The small offset keeps t = k T exactly on a boundary in the new level.
        index = int(math.floor(t_s / self.hold_s + 1e-9))
        return levels[min(index, len(levels) - 1)]

    def sample(self, samples: int, period_s: float) -> np.ndarray:
        return np.array([self.at(k * period_s) for k in range(samples)])

    def as_dict(self) -> dict:
        """The fields as plain types, in the form experiment_file.reference_from_dict reads."""
        return {'kind': self.kind, 'amplitude_m': self.amplitude_m, 'hold_s': self.hold_s,
                'frequency_hz': self.frequency_hz, 'levels_m': list(self.levels_m)}
