"""The closed loop of Fig. 2.20 run in-process, sample by sample, without ROS.

Any one-actuator device (ipmc_sim/devices/device.py: `sample`, the reading at t_k, and
`advance((voltage,))`, the next one) will do: ipmc_sim's SimulatedRig or first-order rig, or
a test plant. The order is the rig's: read y_k with the last
command held, compute u_k, hold it until t_k+1. Used for finite-difference checks of IFT,
bias studies, the offline studies and the benchmark baseline; experiments on the rig go
through the node graph.
"""
import math

import numpy as np

from .loop_record import LoopRecord, saturation
from .pid import Pid, PidConfig
from .tuning import Request

# What the loop reads of a device's sample for each measured signal (node_settings.SIGNALS).
READINGS = {'displacement': lambda sample: sample.displacement_m,
            'joint_angle': lambda sample: sample.angle_rad}


def run_loop(rig, pid: Pid, reference_m: np.ndarray, schedule=None,
             signal: str = 'displacement') -> LoopRecord:
    """Close the loop for len(reference_m) samples from the rig's present state. With a
    `schedule` (schedule.LogGainSchedule) the gains follow the reference sample by sample,
    as the controller node's gain_scheduled mode does. `signal`: what it controls, as the
    controller's measured_signal (a rotary joint's joint_angle: reference and gains per
    radian)."""
    read = READINGS[signal]
    r = np.asarray(reference_m, dtype=float)
    y = np.empty_like(r)
    u = np.empty_like(r)
    saturated = np.zeros(r.size, bool)
    limited = np.zeros(r.size, bool)
    sample = rig.sample
    for k in range(r.size):
        y[k] = read(sample)
        if schedule is not None:
            gains = schedule.gains(r[k])
            if gains != pid.gains:
                pid.set_gains(gains)
        # The voltage the rig applied of the previous output, where the rig reports one
        # (the controller node does the same with ActuatorState.applied_voltage).
        applied = getattr(sample, 'applied_voltage_v', math.nan) if k else math.nan
        out = pid.update(r[k], y[k], applied)
        u[k], saturated[k], limited[k] = out.output_v, out.saturated, out.previous_limited
        sample = rig.advance((u[k],))
    return LoopRecord.sampled(r, y, u, saturation(saturated, limited), pid.config.period_s)


def loop_runner(rig, config: PidConfig, samples: int, signal: str = 'displacement'):
    """A `tuning.Tuner` run function that plays each experiment of `samples` samples on
    `rig` in-process, from rest (rig.reset()) with a fresh PID, as the graph's experiment
    runner does; `signal` as for run_loop."""
    def run(request: Request) -> LoopRecord:
        rig.reset()
        return run_loop(rig, Pid(request.gains, config),
                        request.reference.sample(samples, config.period_s), signal=signal)
    return run
