"""Benchmark: diagnose on recordings in which an effect is concealed, put in by code of its
own here (other mathematical forms than the library's), never read by the diagnosis.

A case is one strip (Table 2.2 with every entry scaled by a factor in [0.8, 1.25]) and
what a user records of it with the rig's noise (laser 3 um steps, 1 um rms; current
0.2 mA; force 2 mgf): at 100 Hz, free and blocked 60 s steps at 1, 2, 3 V, a +-3 V 0.1 Hz
sine and a -2 V to +2 V reversal; then at 10 Hz a 160 s stair step (+-0.15 to +-0.6 mm)
under a PI controller (Kp 3000 V/m, Ki 1000 V/(m s)), with the effect inside the loop:
the controller sees the affected reading and tracks anyway, so the effect shows in the
voltage and current it needed. Effects, each plain and subtle, applied sample by sample to
what the strip would give:

  sensor_delay           the laser reading 50 and 20 ms late (5 and 2 samples at 100 Hz;
                         in the 10 Hz loop, between samples)
  beam_inertia           the rig's own first-mode filter (model/dynamics.py), 2 Hz
                         damping 0.2 and 5 Hz damping 0.3
  direction_asymmetry    bending toward -y weaker by 20% and 7% (on the response itself)
  dehydration_drift      gain 1 - t/T falling linearly over operating time, T = 3000 and
                         12000 s (on the response itself)
  electrode_resistance_  the response times exp(-eps / eps_c) of the surface strain eps
  strain                 (from the reading's curvature, or the blocked force), eps_c =
                         1% and 5%
  electrolysis_current   a smooth onset, G w ln(1 + exp((|V| - 1.5 V) / w)), w = 0.1 V,
                         G = 10 and 3 mS
  driver_dead_band       a soft threshold between driver and strip, which sees
                         sign(V) (s(|V| - V0) - s(-V0)), s(x) = w ln(1 + exp(x / w)),
                         w = V0 / 4 (a diode pair's rounded knee), V0 = 0.3 and 0.1 V;
                         the driver's output is what is recorded
and null cases (`none`), and an effect outside the library (`unexplained`): a mechanical
stop that holds the laser reading within 0.5 mm of rest.

Prints per case the verdict against the truth and the wall time, then the confusion
matrix, false positives on null cases, the median held-out NRMSE reduction where an effect
is present ((before - after) / before, on the channel it acts on), the median wall time.
Last line: accuracy=<x> false_positives=<n> median_nrmse_cut=<y> median_case_wall_s=<w>
max_case_wall_s=<m>. Progress (case k of n, elapsed, time left) on stderr; --quiet leaves
it out.

    ros2_ws/.venv/bin/python bench/diagnosis_benchmark.py [--seeds N] [--first-seed K]
        [--plain-only] [--open-loop-only] [--effects TRUTH ...] [--quiet]
"""
import argparse
from collections import deque
import math
import pathlib
import statistics
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_recordings', 'ipmc_sim', 'ipmc_identification',
            'ipmc_control'):
    sys.path.insert(0, str(REPO / pkg))

from ipmc_recordings.recording import Recording, RecordingInfo  # noqa: E402
from machine import Phase, require_idle  # noqa: E402

from ipmc_common.geometry import Geometry  # noqa: E402
from ipmc_common.progress import Progress  # noqa: E402
from ipmc_control.pid import Gains, Pid, PidConfig  # noqa: E402
from ipmc_identification.calibration.predictions import RecordingModel  # noqa: E402
from ipmc_identification.calibration.synthetic import (  # noqa: E402
    RigNoise,
    scaled_parameters,
    synthetic_recording,  # noqa: E402
)
from ipmc_identification.diagnosis.diagnose import diagnose  # noqa: E402
from ipmc_sim.model.dynamics import BeamMode, ReadingPath  # noqa: E402
from ipmc_sim.model.parameters import load_parameters  # noqa: E402
from ipmc_sim.model.plant import Plant  # noqa: E402
from ipmc_sim.model.sensor import LaserSensor  # noqa: E402
from ipmc_sim.rig import SimulatedRig  # noqa: E402

SAMPLE = Geometry(0.024, 0.005, 0.010, 0.0007)
LASER_M, RATE_HZ, N = 0.017, 100.0, 6000
LOOP_HZ, LOOP_LEVELS_M, LOOP_LEVEL_S = 10.0, (3e-4, 6e-4, -3e-4, -6e-4, 0.0, 4.5e-4,
                                               -4.5e-4, 1.5e-4), 20.0
LOOP_GAINS = Gains(3000.0, 1000.0, 0.0)
CHANNEL = {'sensor_delay': 'displacement_m', 'beam_inertia': 'displacement_m',
           'electrode_resistance_strain': 'displacement_m',
           'direction_asymmetry': 'displacement_m', 'dehydration_drift': 'displacement_m',
           'electrolysis_current': 'current_a', 'driver_dead_band': 'current_a'}


class Effect:
    """What the strip gives, changed sample by sample: start_strip() once per case,
    start() at each recording, then __call__(t_op, v, y, i, f) with the operating time
    [s], the voltage that drove the current [V], displacement [m], current [A] and
    blocked force [N]. drive(v): the voltage the strip sees of the driver's output v [V]."""

    def start_strip(self, params):
        pass

    def drive(self, v):
        return v

    def start(self, y0, period_s):
        pass

    def __call__(self, t_op, v, y, i, f):
        return y, i, f


class Delay(Effect):
    """The reading of `seconds` ago; between samples (a 50 ms delay read at 10 Hz), linear
    between the two samples around it."""

    def __init__(self, seconds):
        self.seconds = seconds

    def start(self, y0, period_s):
        self.lag = self.seconds / period_s
        self.history = deque([y0] * (int(self.lag) + 2), maxlen=int(self.lag) + 2)

    def __call__(self, t_op, v, y, i, f):
        self.history.append(y)
        n, frac = int(self.lag), self.lag - int(self.lag)
        late = self.history[-1 - n]
        if frac > 1e-9:
            late = (1.0 - frac) * late + frac * self.history[-2 - n]
        return late, i, f


class Inertia(Effect):
    def __init__(self, frequency, damping):
        self.mode = BeamMode(frequency, damping)

    def start(self, y0, period_s):
        self.path = ReadingPath(self.mode, 0.0, 0.0, period_s)
        self.path.reset(y0)

    def __call__(self, t_op, v, y, i, f):
        return self.path.advance(y), i, f


class WeakerDown(Effect):
    def __init__(self, factor):
        self.factor = factor

    def __call__(self, t_op, v, y, i, f):
        return (self.factor * y if y < 0 else y), i, (self.factor * f if f < 0 else f)


class Drying(Effect):
    def __init__(self, life_s):
        self.life_s = life_s

    def __call__(self, t_op, v, y, i, f):
        g = min(max(1.0 - t_op / self.life_s, 0.0), 1.0)
        return y * g, i, f * g


class Splitting(Effect):
    def __init__(self, conductance, width_v=0.1):
        self.conductance, self.width_v = conductance, width_v

    def __call__(self, t_op, v, y, i, f):
        w = self.width_v
        extra = self.conductance * w * np.logaddexp(0.0, (abs(v) - 1.5) / w)
        return y, i + math.copysign(extra, v), f


class Cracking(Effect):
    """Electrodes that crack with surface strain: the response times exp(-eps / eps_c),
    eps = (t / 2) kappa, the curvature from the reading (kappa = 2 y / x^2 at the laser)
    or, held blocked, from the force (M = 2 F L_B / 3 for a stop at the tip)."""

    def __init__(self, critical_strain):
        self.critical = critical_strain

    def start_strip(self, params):
        self.rigidity = params.youngs_modulus_pa * SAMPLE.second_moment_m4

    def strain(self, y, f):
        """The surface strain, from the reading y [m] or the blocked force f [N]."""
        half = SAMPLE.thickness_m / 2.0
        return max(half * 2.0 * abs(y) / LASER_M ** 2,
                   half * (2.0 * abs(f) * SAMPLE.length_beam_m / 3.0) / self.rigidity)

    def gain(self, strain):
        return math.exp(-strain / self.critical)

    def __call__(self, t_op, v, y, i, f):
        g = self.gain(self.strain(y, f))
        return y * g, i, f * g


class SoftThreshold(Effect):
    def __init__(self, threshold_v):
        self.threshold_v, self.knee_v = threshold_v, threshold_v / 4.0

    def drive(self, v):
        w, v0 = self.knee_v, self.threshold_v
        magnitude = w * (np.logaddexp(0.0, (np.abs(v) - v0) / w) - np.logaddexp(0.0, -v0 / w))
        return np.sign(v) * magnitude


class Stop(Effect):
    def __init__(self, limit_m):
        self.limit_m = limit_m

    def __call__(self, t_op, v, y, i, f):
        return min(max(y, -self.limit_m), self.limit_m), i, f


EFFECTS = {('none', ''): Effect,
           ('sensor_delay', 'plain'): lambda: Delay(0.05),
           ('sensor_delay', 'subtle'): lambda: Delay(0.02),
           ('beam_inertia', 'plain'): lambda: Inertia(2.0, 0.2),
           ('beam_inertia', 'subtle'): lambda: Inertia(5.0, 0.3),
           ('direction_asymmetry', 'plain'): lambda: WeakerDown(0.8),
           ('direction_asymmetry', 'subtle'): lambda: WeakerDown(0.93),
           ('dehydration_drift', 'plain'): lambda: Drying(3000.0),
           ('dehydration_drift', 'subtle'): lambda: Drying(12000.0),
           ('electrode_resistance_strain', 'plain'): lambda: Cracking(0.01),
           ('electrode_resistance_strain', 'subtle'): lambda: Cracking(0.05),
           ('electrolysis_current', 'plain'): lambda: Splitting(0.01),
           ('electrolysis_current', 'subtle'): lambda: Splitting(0.003),
           ('driver_dead_band', 'plain'): lambda: SoftThreshold(0.3),
           ('driver_dead_band', 'subtle'): lambda: SoftThreshold(0.1),
           ('unexplained', 'stop'): lambda: Stop(5e-4)}


def _laser(y, rng, noise):
    return np.round((y + rng.normal(0, noise.laser_std_m, np.shape(y)))
                    / noise.laser_resolution_m) * noise.laser_resolution_m


def open_loop(params, rng, effect, operating):
    """The step, sine and reversal recordings at RATE_HZ; returns them and the operating
    time at their end [s]."""
    t = np.arange(N) / RATE_HZ
    inputs = [(f'{c}_{v:g}V', c, np.full(N, v)) for c in ('free', 'blocked')
              for v in (1.0, 2.0, 3.0)]
    inputs += [('free_sine', 'free', 3.0 * np.sin(2 * np.pi * 0.1 * t)),
               ('free_reverse', 'free', np.where(t < 30.0, -2.0, 2.0))]
    noise, models = RigNoise(), []
    for name, kind, v in inputs:
        clean = synthetic_recording(params, SAMPLE, LASER_M, effect.drive(v), RATE_HZ, kind,
                                    rng, noise=RigNoise(0.0, 0.0, 0.0, 0.0))
        y, i = clean.displacement_m.copy(), clean.current_a.copy()
        f = clean.force_n.copy() if kind == 'blocked' else np.zeros(N)
        effect.start(y[0], 1.0 / RATE_HZ)
        for k in range(N):     # the synthetic current is read just after each switch: v_k
            y[k], i[k], f[k] = effect(operating + t[k], v[k], y[k], i[k], f[k])
        if kind == 'blocked':
            y = np.zeros(N)                  # the stop holds the strip: the laser sees rest
        operating += t[-1] + 1.0 / RATE_HZ
        signals = dict(voltage_v=v, current_a=i + rng.normal(0, noise.current_std_a, N),
                       displacement_m=_laser(y, rng, noise))
        if kind == 'blocked':
            signals['force_n'] = f + rng.normal(0, noise.force_std_n, N)
        models.append(RecordingModel.of(name, Recording.of(t, clean.info, **signals)))
    return models, operating


def closed_loop(params, rng, effect, operating):
    """The PI stair step at LOOP_HZ on the strip, the effect and the noise inside the loop:
    the controller acts on what the laser reports."""
    period = 1.0 / LOOP_HZ
    r = np.repeat(LOOP_LEVELS_M, round(LOOP_LEVEL_S * LOOP_HZ))
    rig = SimulatedRig(Plant(SAMPLE, params, sensor=LaserSensor(LASER_M, 0.0)), period)
    pid = Pid(LOOP_GAINS, PidConfig(period_s=period))
    noise = RigNoise()
    sample = rig.sample
    effect.start(sample.displacement_m, period)
    y, i, u = np.empty(r.size), np.empty(r.size), np.empty(r.size)
    held = 0.0                                     # the driver's output, from rest
    for k in range(r.size):
        # `held` drove the current read now
        clean_y, i[k], _ = effect(operating + k * period, held, sample.displacement_m,
                                  sample.current_a, 0.0)
        y[k] = _laser(clean_y, rng, noise)
        i[k] += rng.normal(0, noise.current_std_a)
        out = pid.update(r[k], y[k], held if k else math.nan)
        held = float(rig.plant.driver.apply(out.output_v)[0])
        sample = rig.advance((effect.drive(held),))
        u[k] = held                                # the voltage held from t_k on
    info = RecordingInfo(condition='free', sample_rate_hz=LOOP_HZ, geometry=SAMPLE,
                         laser_position_m=LASER_M, source='synthetic',
                         description='PI stair step', current_sampled='before_switch')
    recording = Recording.of(np.arange(r.size) * period, info, voltage_v=u, current_a=i,
                             displacement_m=y)
    return RecordingModel.of('loop_stairs', recording)


def case(params, rng, effect, with_loop=True):
    effect.start_strip(params)
    models, operating = open_loop(params, rng, effect, 0.0)
    if with_loop:
        models.append(closed_loop(params, rng, effect, operating))
    return models


def refit_times(d) -> str:
    """The refits' wall times [s], in the order run."""
    return '+'.join(f"{r['wall_s']:.0f}" for r in d.refits) or '0'


def chosen_rank(d) -> str:
    """Where the kept effect came from: 'held rank k' (the k-th leader by its score
    with Table 2.2 held, refitted from the nominal result), 'initial' (the second round,
    from the initial file) or 'nothing' (nothing kept)."""
    if d.chosen is None:
        return 'nothing'
    key = d.chosen.augmentation.key
    first = [r['key'] for r in d.refits if r['start'] == 'nominal']
    if key in first and not any(r['key'] == key and r['start'] == 'initial'
                                and r['score'] > d.refits[first.index(key)]['score']
                                for r in d.refits):
        return f'held rank {first.index(key) + 1}'
    return 'initial'


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=3)
    parser.add_argument('--first-seed', type=int, default=0,
                        help='start at this seed (its cases are those of a run from 0)')
    parser.add_argument('--plain-only', action='store_true')
    parser.add_argument('--open-loop-only', action='store_true',
                        help='leave out the closed-loop stair step')
    parser.add_argument('--effects', nargs='+', metavar='TRUTH',
                        help='only the cases of these truths (their seeds those of a '
                             'whole run)')
    parser.add_argument('--quiet', action='store_true', help='no progress lines on stderr')
    parser.add_argument('--allow-busy', action='store_true',
                        help='time even on a busy machine (bench/machine.py)')
    args = parser.parse_args()
    cases = [(key, effect) for key, effect in EFFECTS.items()
              if not (args.plain_only and key[1] == 'subtle')]
    truths = sorted({truth for (truth, _), _ in cases})
    unknown = set(args.effects or ()) - set(truths)
    if unknown:
        parser.error(f"--effects: no cases of {', '.join(sorted(unknown))} (accepted: "
                     f"{', '.join(truths)})")
    require_idle()
    base = load_parameters(REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml')
    results, ranks = [], []
    todo = args.seeds * sum(1 for (truth, _), _ in cases
                            if not args.effects or truth in args.effects)
    progress = Progress('diagnosis_benchmark', enabled=not args.quiet)
    progress.stage('cases', total=todo)
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        for k, ((truth, severity), effect) in enumerate(cases):
            if args.effects and truth not in args.effects:
                continue
            # The case's number in a run from seed 0 seeds its draws, so that a run from
            # a later seed repeats that run's cases.
            rng = np.random.default_rng([seed, seed * len(cases) + k])
            strip = scaled_parameters(base, rng)
            models = case(strip, rng, effect(), not args.open_loop_only)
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
            ranks.append(chosen_rank(d))
            form = f' ({d.chosen.augmentation.variant})' if d.chosen is not None \
                and d.chosen.augmentation.variant else ''
            print(f'seed {seed} {truth:21s} {severity:6s} -> {d.verdict:21s}{form} '
                  f"{'ok ' if d.verdict == truth else 'MISS'} "
                  f"cut {'-' if cut is None else f'{cut:.3f}'} {wall:.0f} s, "
                  f'refits {refit_times(d)} s, kept {ranks[-1]} ({phase.report()})',
                  flush=True)
            progress.advance(detail=f'seed {seed} {truth} {severity}'.rstrip())
    progress.done()
    names = sorted({r[0] for r in results} | {r[2] for r in results})
    print('\nconfusion (rows truth, columns verdict):')
    print(' ' * 22 + ' '.join(f'{n[:10]:>10s}' for n in names))
    for truth in names:
        row = [sum(1 for r in results if r[0] == truth and r[2] == v) for v in names]
        if any(row):
            print(f'{truth:22s}' + ' '.join(f'{x:10d}' for x in row))
    print('the kept effect came from (held rank of the leader refitted, or the initial '
          'file): ' + ', '.join(f'{k} {ranks.count(k)}' for k in sorted(set(ranks))))
    accuracy = sum(r[0] == r[2] for r in results) / len(results)
    false_positives = sum(1 for r in results if r[0] == 'none' and r[2] != 'none')
    cuts = [r[3] for r in results if r[3] is not None]
    print(f'accuracy={accuracy:.3f} false_positives={false_positives} '
          f'median_nrmse_cut={statistics.median(cuts) if cuts else float("nan"):.3f} '
          f'median_case_wall_s={statistics.median(r[4] for r in results):.0f} '
          f'max_case_wall_s={max(r[4] for r in results):.0f}')


if __name__ == '__main__':
    main()
