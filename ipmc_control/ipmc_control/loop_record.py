"""One closed-loop experiment as the controller saw it: the type every tool passes around
(pure). The in-process loop makes one, the graph's runner sends one in its action result
(ExperimentSamples), a bag gives one back (`bags.read_loop_record`); IFT, the plots and the
step metrics take one, whichever way it came.
"""
from dataclasses import dataclass

import numpy as np

from .cost import tracking_cost


def saturation(own, actuator_limited) -> np.ndarray:
    """Sample k was saturated when the controller limited its output at k or the actuator
    cut that output short (reported with sample k + 1: ControllerState.actuator_limited)."""
    own = np.asarray(own, dtype=bool)
    cut = np.zeros_like(own)
    cut[:-1] = np.asarray(actuator_limited, dtype=bool)[1:]
    return own | cut


@dataclass(frozen=True)
class LoopRecord:
    """Sample k of each array is the controller's k-th sample (time_s[0] = 0)."""

    time_s: np.ndarray          # since the first sample [s]
    reference_m: np.ndarray     # r [m]
    measurement_m: np.ndarray   # y [m] (NaN: no reading)
    output_v: np.ndarray        # u after saturation [V]
    saturated: np.ndarray       # bool: the output was limited
    bag_path: str = ''          # where the experiment is kept ('' in-process)

    def __post_init__(self):
        arrays = {name: np.asarray(getattr(self, name), dtype=bool if name == 'saturated'
                                   else float)
                  for name in ('time_s', 'reference_m', 'measurement_m', 'output_v',
                               'saturated')}
        sizes = {a.shape for a in arrays.values()}
        if len(sizes) != 1 or len(next(iter(sizes))) != 1:
            raise ValueError(f'a loop record needs 1-D arrays of one length, got '
                             f'{ {k: a.shape for k, a in arrays.items()} }')
        for name, array in arrays.items():
            object.__setattr__(self, name, array)

    def __len__(self) -> int:
        return self.reference_m.size

    @property
    def error_m(self) -> np.ndarray:
        """Control error e = r - y [m] (the toolkit's one sign convention)."""
        return self.reference_m - self.measurement_m

    @property
    def cost_j(self) -> float:
        """J of eq. 2.15 [m^2]."""
        return tracking_cost(self.error_m)

    @property
    def saturated_fraction(self) -> float:
        return float(np.mean(self.saturated)) if len(self) else 0.0

    @classmethod
    def sampled(cls, reference_m, measurement_m, output_v, saturated, period_s: float,
                bag_path: str = '') -> 'LoopRecord':
        """A record whose samples are period_s apart."""
        return cls(np.arange(len(reference_m)) * period_s, reference_m, measurement_m,
                   output_v, saturated, bag_path)

    def as_lists(self) -> dict:
        """JSON-ready form (the tuning state keeps records this way)."""
        return {'time_s': self.time_s.tolist(), 'reference_m': self.reference_m.tolist(),
                'measurement_m': self.measurement_m.tolist(),
                'output_v': self.output_v.tolist(), 'saturated': self.saturated.tolist(),
                'bag_path': self.bag_path}

    @classmethod
    def from_lists(cls, d: dict) -> 'LoopRecord':
        return cls(d['time_s'], d['reference_m'], d['measurement_m'], d['output_v'],
                   d['saturated'], d.get('bag_path', ''))
