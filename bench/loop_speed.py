"""Benchmark: the closed loop over ROS 2 against the same loop in-process, in one run.

- baseline: SimulatedRig + Pid in one Python loop (no ROS) for the chapter's 60 s stair step,
  at 10 Hz and 100 Hz;
- lockstep: ros2_ws/rig.sh (plant_sim lockstep, controller, recorder, experiment_runner) for
  the same 60 s experiment at 10 Hz and 100 Hz; real-time factor = 60 s / wall time of the
  experiment (from arming the controller to its last sample, reported by the runner);
- real time: plant_sim on the wall clock at 100 Hz and 500 Hz for 60 s; from the recorded
  bag, period jitter |t_k - t_k-1 - T| (p50, p99, max, from the sample stamps the plant takes
  at each tick) and dropped samples (sequence numbers missing in the bag). Baseline: the
  same statistics of a bare Python loop sleeping to 100 Hz deadlines for 20 s, nothing else
  running: the machine's own timer floor.

Last line: lockstep_rtf_10hz=<x> rt100_p99_jitter_ms=<y> dropped=<n>
(dropped: total over both real-time runs).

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
for pkg in ('ipmc_sim', 'ipmc_control'):
    sys.path.insert(0, str(REPO / pkg))

from ipmc_control.pid import Gains, Pid, PidConfig  # noqa: E402
from ipmc_control.reference import Reference  # noqa: E402
from ipmc_sim.rig import rig_from_settings  # noqa: E402

CONFIG = REPO / 'config' / 'pid_stairs_1mm.yaml'


def config_for(rate_hz, mode, duration_s, folder) -> pathlib.Path:
    doc = yaml.safe_load(CONFIG.read_text())
    doc['plant_sim']['ros__parameters'].update(sample_rate_hz=rate_hz, time_mode=mode)
    doc['controller']['ros__parameters']['rate_hz'] = rate_hz
    doc['run_experiment']['ros__parameters'].update(sample_rate_hz=rate_hz,
                                                    duration_s=duration_s)
    path = folder / f'{mode}_{rate_hz:g}hz.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def in_process(rate_hz, duration_s) -> float:
    """Wall time of the same loop without ROS [s]."""
    settings = dict(yaml.safe_load(CONFIG.read_text())['plant_sim']['ros__parameters'])
    settings.pop('time_mode')
    settings['sample_rate_hz'] = rate_hz
    settings['parameters_file'] = str(REPO / settings['parameters_file'])
    rig = rig_from_settings(settings)
    pid = Pid(Gains(1000.0, 500.0, 0.0), PidConfig(period_s=1.0 / rate_hz))
    reference = Reference('stairs', 1e-3, duration_s / 4)
    start = time.perf_counter()
    sample = rig.sample
    for k in range(int(round(duration_s * rate_hz))):
        sample = rig.advance(pid.update(reference.at(k / rate_hz), sample.displacement_m).output_v)
    return time.perf_counter() - start


def run_rig(config, out) -> dict:
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(config), str(out)],
                          capture_output=True, text=True, cwd=REPO,
                          env=dict(os.environ, MPLBACKEND='Agg'))
    if done.returncode != 0:
        raise SystemExit(f'rig.sh failed for {config.name}:\n{done.stdout}\n{done.stderr}')
    return json.loads((out / 'result.json').read_text())


def jitter(result, rate_hz):
    from ipmc_control.bags import read_experiment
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
    return np.percentile(dev, 50), np.percentile(dev, 99), dev.max()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=60.0, help='experiment length [s]')
    args = parser.parse_args()
    d = args.duration
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        rtf = {}
        for rate in (10.0, 100.0):
            base = in_process(rate, d)
            result = run_rig(config_for(rate, 'lockstep', d, tmp), tmp / f'lockstep{rate:g}')
            rtf[rate] = d / result['wall_time_s']
            print(f'lockstep {rate:g} Hz: {result["samples_recorded"]} samples in '
                  f'{result["wall_time_s"]:.2f} s, real-time factor {rtf[rate]:.0f}; '
                  f'in-process without ROS {base:.2f} s (real-time factor {d / base:.0f}); '
                  f'ROS graph / in-process time = {result["wall_time_s"] / base:.1f}')
        stats, dropped = {}, 0
        p50, p99, worst = bare_timer_jitter(100.0, 20.0)
        print(f'baseline: bare Python loop at 100 Hz: jitter p50 {p50:.3f} ms, p99 {p99:.3f} '
              f'ms, max {worst:.3f} ms')
        for rate in (100.0, 500.0):
            result = run_rig(config_for(rate, 'realtime', d, tmp), tmp / f'realtime{rate:g}')
            p50, p99, worst, lost = jitter(result, rate)
            stats[rate] = p99
            dropped += lost
            print(f'realtime {rate:g} Hz: period jitter p50 {p50:.3f} ms, p99 {p99:.3f} ms, '
                  f'max {worst:.3f} ms; dropped {lost} of {result["samples_recorded"]} '
                  f'recorded; experiment success {result["success"]}')
    print(f'lockstep_rtf_10hz={rtf[10.0]:.0f} rt100_p99_jitter_ms={stats[100.0]:.3f} '
          f'dropped={dropped}')


if __name__ == '__main__':
    main()
