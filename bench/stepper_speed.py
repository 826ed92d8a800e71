"""Benchmark: the stepper motor through the graph and its design study in-process (issue 31).

- lockstep: ros2_ws/rig.sh --job run_stepper on the four-strip motor (config/
  stepper_motor_4.yaml: one turn, 8 steps of 8 s, 74 s simulated at 10 Hz): real-time
  factor = simulated time / the recorder's wall time from its first to its last message;
  beside it, the same motor advanced sample by sample in-process (no ROS), the baseline;
- design study: a grid of 7 lengths x 2 voltages x 5 step times x 2 frictions (140 points)
  on every core (Workers), points per second of wall time; beside it, one worker.
A busy machine is refused (bench/machine.py; --allow-busy times anyway); every timing line
ends with the load average and the CPU other processes took.
Goals: stepper_lockstep_rtf >= 20 (four strips at 10 Hz), design_points_per_s >= 20, on the
2-core machine, idle. Last line:
  stepper_lockstep_rtf=<x> design_points_per_s=<y>

    ros2_ws/setup.sh && ros2_ws/.venv/bin/python bench/stepper_speed.py
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_recordings', 'ipmc_sim', 'ipmc_control'):
    sys.path.insert(0, str(REPO / pkg))

from machine import Phase, require_idle  # noqa: E402

from ipmc_common.parallel import Workers  # noqa: E402
from ipmc_common.parameter_files import load_document, section  # noqa: E402
from ipmc_control.stepper_sequence import program_from_settings  # noqa: E402
from ipmc_control.studies.stepper_design import checked_base, grid, run_grid  # noqa: E402
from ipmc_sim.devices.registry import device_from_settings  # noqa: E402
from ipmc_sim.devices.stepper_motor import GRAM_FORCE_N  # noqa: E402
from ipmc_sim.rig import device_part  # noqa: E402

CONFIG = REPO / 'config' / 'stepper_motor_4.yaml'
PRELOAD = ('ipmc_control.studies.stepper_design', 'ipmc_sim.model.kernels:load_all')


def motor_settings() -> dict:
    plant = device_part(section(load_document(CONFIG), 'plant_sim'))
    plant['parameters_file'] = str(REPO / plant['parameters_file'])
    return plant


def in_process() -> float:
    """Real-time factor of the motor advanced sample by sample without ROS."""
    motor = device_from_settings(motor_settings())
    program = program_from_settings(dict(section(load_document(CONFIG), 'stepper_sequencer')))
    period = motor.sample_period_s
    samples = round(program.duration_s / period)
    start = time.perf_counter()
    for k in range(samples):
        motor.advance(program.voltages_at(k * period))
    return samples * period / (time.perf_counter() - start)


def through_graph(out) -> dict:
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(CONFIG), str(out), '--job',
                           'run_stepper'], capture_output=True, text=True, cwd=REPO,
                          env=dict(os.environ, MPLBACKEND='Agg'))
    if done.returncode != 0:
        raise SystemExit(f'rig.sh failed:\n{done.stdout}\n{done.stderr}')
    return json.loads((out / 'result.json').read_text())


def design(workers: int) -> float:
    """Points per second of the design grid on `workers` processes."""
    base = checked_base({k: v for k, v in motor_settings().items()
                         if k not in ('device',)} | {'actuator_count': 4})
    points = grid([0.015, 0.020, 0.025, 0.030, 0.035, 0.040, 0.045], [2.0, 3.0],
                  [4.0, 6.0, 8.0, 10.0, 12.0], [0.2 * GRAM_FORCE_N, 0.27 * GRAM_FORCE_N])
    with Workers(workers, preload=PRELOAD) as pool:
        pool.map(sum, [[1]] * workers)            # the workers up before the clock starts
        start = time.perf_counter()
        run_grid(points, base, pool.imap)
        return len(points) / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--allow-busy', action='store_true',
                        help='time even when the machine is busy (figures flagged)')
    parser.parse_args()
    require_idle()
    with tempfile.TemporaryDirectory() as tmp:
        with Phase() as phase:
            baseline = in_process()
        print(f'in-process motor: rtf={baseline:.1f} ({phase.report()})', flush=True)
        with Phase() as phase:
            result = through_graph(pathlib.Path(tmp) / 'run')
        rtf = result['simulated_s'] / result['wall_time_s']
        print(f"graph lockstep: {result['steps_made']} of {result['steps_planned']} steps, "
              f"{result['simulated_s']:g} s simulated in {result['wall_time_s']:.2f} s: "
              f'rtf={rtf:.1f}, {rtf / baseline:.2f} of in-process ({phase.report()})',
              flush=True)
    with Phase() as phase:
        one = design(1)
    print(f'design grid, 1 worker: {one:.1f} points/s ({phase.report()})', flush=True)
    cores = len(os.sched_getaffinity(0))
    with Phase() as phase:
        many = design(cores)
    print(f'design grid, {cores} workers: {many:.1f} points/s, {many / one:.2f} x one worker '
          f'({phase.report()})', flush=True)
    print(f'stepper_lockstep_rtf={rtf:.1f} design_points_per_s={many:.1f}')


if __name__ == '__main__':
    main()
