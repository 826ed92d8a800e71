"""The closed loop of Fig. 2.20 run in-process, sample by sample, without ROS.

Any rig with `sample` (the reading at t_k) and `advance(voltage) -> next reading` will do:
ipmc_sim's SimulatedRig, or a test plant. The order is the rig's: read y_k with the last
command held, compute u_k, hold it until t_k+1. Used for finite-difference checks of IFT,
bias studies and the benchmark baseline; experiments on the rig go through the node graph.
"""
from dataclasses import dataclass

import numpy as np

from .pid import Pid, PidConfig
from .tuning import Outcome, Request


@dataclass(frozen=True)
class LoopRecord:
    reference_m: np.ndarray
    measurement_m: np.ndarray
    output_v: np.ndarray
    saturated: np.ndarray

    @property
    def error_m(self) -> np.ndarray:
        """y - r [m], the sign of eq. 2.15."""
        return self.measurement_m - self.reference_m


def run_loop(rig, pid: Pid, reference_m: np.ndarray) -> LoopRecord:
    """Close the loop for len(reference_m) samples from the rig's present state."""
    r = np.asarray(reference_m, dtype=float)
    y = np.empty_like(r)
    u = np.empty_like(r)
    saturated = np.zeros(r.size, bool)
    sample = rig.sample
    for k in range(r.size):
        y[k] = sample.displacement_m
        out = pid.update(r[k], y[k])
        u[k], saturated[k] = out.output_v, out.saturated
        sample = rig.advance(u[k])
    return LoopRecord(r, y, u, saturated)



def loop_runner(rig, config: PidConfig, samples: int):
    """A `tuning.Tuner` run function that plays each experiment of `samples` samples on
    `rig` in-process, from rest (rig.reset()) with a fresh PID, as the graph's experiment
    runner does."""
    def run(request: Request) -> Outcome:
        rig.reset()
        record = run_loop(rig, Pid(request.gains, config),
                          request.reference.sample(samples, config.period_s))
        return Outcome(record.reference_m, record.measurement_m, record.saturated)
    return run
