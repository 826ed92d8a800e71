"""Benchmark: diagnose on recordings in which an effect is concealed, put in by code of its
own here (other mathematical forms than the library's), never read by the diagnosis.

A case is one strip (Table 2.2 with every entry scaled by a factor in [0.8, 1.25]) and
what a user records of it at 100 Hz with the rig's noise (laser 3 um steps, 1 um rms;
current 0.2 mA; force 2 mgf): free and blocked 60 s steps at 1, 2, 3 V, a +-3 V 0.1 Hz
sine, and a -2 V to +2 V reversal. Effects, each plain and subtle:

  sensor_delay           the laser reading shifted by whole samples (5 and 2)
  beam_inertia           the rig's own first-mode filter (model/dynamics.py), 2 Hz
                         damping 0.2 and 5 Hz damping 0.3
  direction_asymmetry    bending toward -y weaker by 20% and 7% (on the response itself)
  dehydration_drift      gain 1 - t/T falling linearly over operating time, T = 3000 and
                         12000 s (on the response itself)
  electrolysis_current   a smooth onset, G w ln(1 + exp((|V| - 1.5 V) / w)), w = 0.1 V,
                         G = 10 and 3 mS
and null cases (`none`), and an effect outside the library (`unexplained`): a mechanical
stop that holds the tip's laser reading within 70% of its free range.

Not yet: the closed-loop stair step under PID the issue asks for in every case.

Prints per case the verdict against the truth and the wall time, then the confusion
matrix, false positives on null cases, the median held-out NRMSE reduction where an effect
is present ((before - after) / before, on the channel it acts on), the median wall time.
Last line: accuracy=<x> false_positives=<n> median_nrmse_cut=<y> case_wall_s=<w>.

    ros2_ws/.venv/bin/python bench/diagnosis_benchmark.py [--seeds N] [--plain-only]
"""
import argparse
import pathlib
import statistics
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_recordings', 'ipmc_sim'):
    sys.path.insert(0, str(REPO / pkg))

from ipmc_recordings.recording import Recording  # noqa: E402
from machine import Phase, require_idle  # noqa: E402

from ipmc_common.geometry import Geometry  # noqa: E402
from ipmc_sim.calibration.predictions import RecordingModel  # noqa: E402
from ipmc_sim.calibration.synthetic import (  # noqa: E402
    RigNoise,
    scaled_parameters,
    synthetic_recording,  # noqa: E402
)
from ipmc_sim.diagnosis.diagnose import diagnose  # noqa: E402
from ipmc_sim.model.dynamics import BeamMode, ReadingPath  # noqa: E402
from ipmc_sim.model.parameters import load_parameters  # noqa: E402

SAMPLE = Geometry(0.024, 0.005, 0.010, 0.0007)
LASER_M, RATE_HZ, N = 0.017, 100.0, 6000
CHANNEL = {'sensor_delay': 'displacement_m', 'beam_inertia': 'displacement_m',
           'direction_asymmetry': 'displacement_m', 'dehydration_drift': 'displacement_m',
           'electrolysis_current': 'current_a'}


def delay(samples):
    def effect(kind, t, t_op, v, y, i, f):
        return np.concatenate([np.full(samples, y[0]), y[:-samples]]), i, f
    return effect


def inertia(frequency, damping):
    def effect(kind, t, t_op, v, y, i, f):
        path = ReadingPath(BeamMode(frequency, damping), 0.0, 0.0, 1.0 / RATE_HZ)
        path.reset(y[0])
        return np.array([y[0]] + [path.advance(x) for x in y[1:]]), i, f
    return effect


def weaker_down(factor):
    def effect(kind, t, t_op, v, y, i, f):
        return np.where(y < 0, factor * y, y), i, np.where(f < 0, factor * f, f)
    return effect


def drying(life_s):
    def effect(kind, t, t_op, v, y, i, f):
        g = np.clip(1.0 - t_op / life_s, 0.0, 1.0)
        return y * g, i, f * g
    return effect


def splitting(conductance):
    def effect(kind, t, t_op, v, y, i, f):
        w = 0.1
        extra = conductance * w * np.logaddexp(0.0, (np.abs(v) - 1.5) / w) * np.sign(v)
        return y, i + extra, f
    return effect


def stop(kind, t, t_op, v, y, i, f):
    limit = 0.7 * np.max(np.abs(y)) if kind == 'free' else np.inf
    return np.clip(y, -limit, limit), i, f


EFFECTS = {('none', ''): None,
           ('sensor_delay', 'plain'): delay(5), ('sensor_delay', 'subtle'): delay(2),
           ('beam_inertia', 'plain'): inertia(2.0, 0.2),
           ('beam_inertia', 'subtle'): inertia(5.0, 0.3),
           ('direction_asymmetry', 'plain'): weaker_down(0.8),
           ('direction_asymmetry', 'subtle'): weaker_down(0.93),
           ('dehydration_drift', 'plain'): drying(3000.0),
           ('dehydration_drift', 'subtle'): drying(12000.0),
           ('electrolysis_current', 'plain'): splitting(0.01),
           ('electrolysis_current', 'subtle'): splitting(0.003),
           ('unexplained', 'stop'): stop}


def case(params, rng, effect):
    t = np.arange(N) / RATE_HZ
    inputs = [(f'{c}_{v:g}V', c, np.full(N, v)) for c in ('free', 'blocked')
              for v in (1.0, 2.0, 3.0)]
    inputs += [('free_sine', 'free', 3.0 * np.sin(2 * np.pi * 0.1 * t)),
               ('free_reverse', 'free', np.where(t < 30.0, -2.0, 2.0))]
    noise, models, operating = RigNoise(), [], 0.0
    for name, kind, v in inputs:
        clean = synthetic_recording(params, SAMPLE, LASER_M, v, RATE_HZ, kind, rng,
                                    noise=RigNoise(0.0, 0.0, 0.0, 0.0))
        y, i = clean.displacement_m, clean.current_a
        f = clean.force_n if kind == 'blocked' else np.zeros(N)
        if effect is not None:
            y, i, f = effect(kind, t, operating + t, v, y, i, f)
        if kind == 'blocked':
            y = np.zeros(N)                  # the stop holds the strip: the laser sees rest
        operating += t[-1] + 1.0 / RATE_HZ
        signals = dict(voltage_v=v, current_a=i + rng.normal(0, noise.current_std_a, N),
                       displacement_m=np.round((y + rng.normal(0, noise.laser_std_m, N))
                                               / noise.laser_resolution_m)
                       * noise.laser_resolution_m)
        if kind == 'blocked':
            signals['force_n'] = f + rng.normal(0, noise.force_std_n, N)
        models.append(RecordingModel.of(name, Recording.of(t, clean.info, **signals)))
    return models


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=3)
    parser.add_argument('--plain-only', action='store_true')
    args = parser.parse_args()
    require_idle()
    base = load_parameters(REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml')
    results = []
    for seed in range(args.seeds):
        for (truth, severity), effect in EFFECTS.items():
            if args.plain_only and severity == 'subtle':
                continue
            rng = np.random.default_rng([seed, len(results)])
            strip = scaled_parameters(base, rng)
            models = case(strip, rng, effect)
            with Phase() as phase:
                t0 = time.perf_counter()
                d = diagnose(models, base)
                wall = time.perf_counter() - t0
            channel = CHANNEL.get(truth)
            cut = None
            if channel and d.verdict == truth:
                before = d.heldout_nrmse_before[channel]
                cut = (before - d.heldout_nrmse_after[channel]) / before
            results.append((truth, severity, d.verdict, cut, wall))
            print(f'seed {seed} {truth:21s} {severity:6s} -> {d.verdict:21s} '
                  f"{'ok ' if d.verdict == truth else 'MISS'} "
                  f"cut {'-' if cut is None else f'{cut:.3f}'} {wall:.0f} s "
                  f'({phase.report()})', flush=True)
    names = sorted({r[0] for r in results} | {r[2] for r in results})
    print('\nconfusion (rows truth, columns verdict):')
    print(' ' * 22 + ' '.join(f'{n[:10]:>10s}' for n in names))
    for truth in names:
        row = [sum(1 for r in results if r[0] == truth and r[2] == v) for v in names]
        if any(row):
            print(f'{truth:22s}' + ' '.join(f'{x:10d}' for x in row))
    accuracy = sum(r[0] == r[2] for r in results) / len(results)
    false_positives = sum(1 for r in results if r[0] == 'none' and r[2] != 'none')
    cuts = [r[3] for r in results if r[3] is not None]
    print(f'accuracy={accuracy:.3f} false_positives={false_positives} '
          f'median_nrmse_cut={statistics.median(cuts) if cuts else float("nan"):.3f} '
          f'case_wall_s={statistics.median(r[4] for r in results):.0f}')


if __name__ == '__main__':
    main()
