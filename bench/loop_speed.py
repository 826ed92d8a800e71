"""Benchmark: the closed loop over ROS 2 against the same loop in-process, in one run.

- baseline: SimulatedRig + Pid in one Python loop (no ROS) for the chapter's 60 s stair step,
  at 10 Hz and 100 Hz;
- lockstep: ros2_ws/rig.sh (plant_sim lockstep, controller, recorder, experiment_runner) for
  the same 60 s experiment at 10 Hz and 100 Hz; real-time factor = 60 s / wall time of the
  experiment (from arming the controller to its last sample, reported by the runner);
- real time: plant_sim on the wall clock at 100 Hz and 500 Hz for 60 s, with normal
  scheduling and with `rig.sh --rt` (plant_sim and controller under SCHED_FIFO, where the
  system permits it); from the recorded bag, period jitter |t_k - t_k-1 - T| (p50, p99, max,
  from the sample stamps the plant takes at each tick) and dropped samples (sequence numbers
  missing in the bag). Baseline: the same statistics of a bare Python loop sleeping to
  100 Hz deadlines for 20 s, nothing else running (and under SCHED_FIFO): the machine's own
  timer floor.

A busy machine is refused (bench/machine.py: the 1-minute load average must be below 0.5;
--allow-busy times anyway); every timing line ends with the load average and the CPU that
other processes took during that phase (BUSY when more than 0.2 cores).
Goal (issue 3): at 100 Hz with normal scheduling, p99 jitter <= 2 ms and 0 dropped.
Last line (normal scheduling):
  lockstep_rtf_10hz=<x> rt100_p99_jitter_ms=<y> rt100_dropped=<n> rt500_dropped=<m>

    ros2_ws/setup.sh && ros2_ws/.venv/bin/python bench/loop_speed.py [--duration 60]
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_recordings', 'ipmc_sim', 'ipmc_control'):
    sys.path.insert(0, str(REPO / pkg))

from machine import Phase, require_idle  # noqa: E402

from ipmc_common.parameter_files import load_document, section  # noqa: E402
from ipmc_control.pid import Gains, Pid, PidConfig  # noqa: E402
from ipmc_control.reference import Reference  # noqa: E402
from ipmc_sim.rig import rig_from_plant_section  # noqa: E402

CONFIG = REPO / 'config' / 'pid_stairs_1mm.yaml'
RT_PRIORITY = 50


def config_for(rate_hz, mode, duration_s, folder) -> pathlib.Path:
    doc = load_document(CONFIG)
    doc['plant_sim']['ros__parameters'].update(sample_rate_hz=rate_hz, time_mode=mode)
    doc['controller']['ros__parameters']['rate_hz'] = rate_hz
    doc['run_experiment']['ros__parameters'].update(sample_rate_hz=rate_hz,
                                                    duration_s=duration_s)
    path = folder / f'{mode}_{rate_hz:g}hz.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def in_process(rate_hz, duration_s) -> float:
    """Wall time of the same loop without ROS [s]."""
    settings = dict(section(load_document(CONFIG), 'plant_sim'))
    settings['sample_rate_hz'] = rate_hz
    settings['parameters_file'] = str(REPO / settings['parameters_file'])
    rig = rig_from_plant_section(settings)
    pid = Pid(Gains(1000.0, 500.0, 0.0), PidConfig(period_s=1.0 / rate_hz))
    reference = Reference('stairs', 1e-3, duration_s / 4)
    start = time.perf_counter()
    sample = rig.sample
    for k in range(int(round(duration_s * rate_hz))):
        out = pid.update(reference.at(k / rate_hz), sample.displacement_m)
        sample = rig.advance((out.output_v,))
    return time.perf_counter() - start


def run_rig(config, out, realtime=False) -> dict:
    command = [str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(out)]
    done = subprocess.run(command + (['--rt'] if realtime else []), capture_output=True,
                          text=True, cwd=REPO, env=dict(os.environ, MPLBACKEND='Agg'))
    if done.returncode != 0:
        raise SystemExit(f'rig.sh failed for {config.name}:\n{done.stdout}\n{done.stderr}')
    result = json.loads((out / 'result.json').read_text())
    result['rt_granted'] = 'SCHED_FIFO priority' in done.stdout
    return result


def jitter(result, rate_hz):
    from ipmc_recordings.bags import read_experiment
    states = read_experiment(result['bag_path']).topics['/actuator_state']
    seq, t = states['sequence'], states['stamp_s']
    order = np.argsort(seq)
    seq, t = seq[order], t[order]
    expected = int(seq[-1] - seq[0] + 1)
    dropped = expected - len(np.unique(seq))
    gaps = np.diff(t) / np.diff(seq)            # per-sample period across any gap
    dev_ms = 1e3 * np.abs(gaps - 1.0 / rate_hz)
    return np.percentile(dev_ms, 50), np.percentile(dev_ms, 99), dev_ms.max(), dropped


def bare_timer_jitter(rate_hz, seconds):
    """p50, p99, max [ms] of |t_k - t_k-1 - T| for a loop sleeping to absolute deadlines."""
    period, stamps = 1.0 / rate_hz, []
    start = time.monotonic()
    for k in range(1, int(seconds * rate_hz)):
        delay = start + k * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        stamps.append(time.monotonic())
    dev = 1e3 * np.abs(np.diff(stamps) - period)
    return [float(np.percentile(dev, 50)), float(np.percentile(dev, 99)), float(dev.max())]


def bare_timer_jitter_fifo(rate_hz, seconds):
    """The same loop in a process under SCHED_FIFO; None where that is not permitted."""
    done = subprocess.run(['chrt', '-f', str(RT_PRIORITY), sys.executable, __file__,
                           '--bare-loop', str(rate_hz), str(seconds)],
                          capture_output=True, text=True)
    return json.loads(done.stdout) if done.returncode == 0 else None


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=60.0, help='experiment length [s]')
    parser.add_argument('--bare-loop', nargs=2, type=float, metavar=('RATE', 'SECONDS'),
                        help=argparse.SUPPRESS)
    parser.add_argument('--allow-busy', action='store_true',
                        help='time even when the machine is busy (figures flagged)')
    args = parser.parse_args()
    if args.bare_loop:
        print(json.dumps(bare_timer_jitter(*args.bare_loop)))
        return
    require_idle()
    d = args.duration
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        rtf = {}
        for rate in (10.0, 100.0):
            with Phase() as phase:
                base = in_process(rate, d)
                result = run_rig(config_for(rate, 'lockstep', d, tmp),
                                 tmp / f'lockstep{rate:g}')
            rtf[rate] = d / result['wall_time_s']
            print(f'lockstep {rate:g} Hz: {result["samples_recorded"]} samples in '
                  f'{result["wall_time_s"]:.2f} s, real-time factor {rtf[rate]:.0f}; '
                  f'in-process without ROS {base:.2f} s (real-time factor {d / base:.0f}); '
                  f'ROS graph / in-process time = {result["wall_time_s"] / base:.1f}; '
                  f'{phase.report()}', flush=True)
        with Phase() as phase:
            p50, p99, worst = bare_timer_jitter(100.0, 20.0)
        print(f'baseline: bare Python loop at 100 Hz: jitter p50 {p50:.3f} ms, p99 {p99:.3f} '
              f'ms, max {worst:.3f} ms; {phase.report()}', flush=True)
        with Phase() as phase:
            fifo = bare_timer_jitter_fifo(100.0, 20.0)
        print('baseline: bare loop under SCHED_FIFO: ' + (
            f'jitter p50 {fifo[0]:.3f} ms, p99 {fifo[1]:.3f} ms, max {fifo[2]:.3f} ms'
            if fifo else 'not permitted here') + f'; {phase.report()}', flush=True)
        figures = {}
        for realtime in (False, True):
            for rate in (100.0, 500.0):
                name = f'realtime{rate:g}' + ('_rt' if realtime else '')
                with Phase() as phase:
                    result = run_rig(config_for(rate, 'realtime', d, tmp), tmp / name,
                                     realtime)
                p50, p99, worst, lost = jitter(result, rate)
                figures[(realtime, rate)] = (p99, lost)
                how = ('SCHED_FIFO' if result['rt_granted'] else 'SCHED_FIFO refused, normal'
                       ) if realtime else 'normal scheduling'
                print(f'realtime {rate:g} Hz, {how}: period jitter p50 {p50:.3f} ms, p99 '
                      f'{p99:.3f} ms, max {worst:.3f} ms; dropped {lost} of '
                      f'{result["samples_recorded"]} recorded; experiment success '
                      f'{result["success"]}; {phase.report()}', flush=True)
    (p99_rt, lost100_rt), (_, lost500_rt) = figures[(True, 100.0)], figures[(True, 500.0)]
    print(f'with --rt: rt100_p99_jitter_ms={p99_rt:.3f} rt100_dropped={lost100_rt} '
          f'rt500_dropped={lost500_rt}')
    (p99, lost100), (_, lost500) = figures[(False, 100.0)], figures[(False, 500.0)]
    print(f'lockstep_rtf_10hz={rtf[10.0]:.0f} rt100_p99_jitter_ms={p99:.3f} '
          f'rt100_dropped={lost100} rt500_dropped={lost500}')


if __name__ == '__main__':
    main()
