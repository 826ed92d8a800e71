"""Study: diagnose on the library's physics in other mathematical forms than the
benchmark's (bench/diagnosis_benchmark.py), other severities and other experiment mixes,
through the contract an outside user has: CSV recordings (`ipmc-csv-1`) and the
`diagnose` CLI. Not a timing and not a goal: a check that the detectors model the physics
and not the benchmark's formulas. Nothing here was tuned on; what it misses is reported.

Each case is one strip (Table 2.2 scaled by 0.8-1.25, the rig's noise) recorded as the
benchmark records it (free and blocked steps at 1-3 V, a sine, a reversal, a PI stair step
in closed loop) unless its mix says otherwise, with the effect put in by code of its own
here. Every recording carries its start (`started_at`), as a rig's clock stamps it: a
mix that leaves recordings out (free only) leaves a gap in the strip's operating time that
only the stamps show.

  dehydration_drift     gain exp(-t / T), T = 5000 s; and T = 8000 s with free recordings
                        only (no blocked force)
  direction_asymmetry   bending toward -y at 0.6 of the model (the benchmark: 0.8, 0.93)
  electrolysis_current  G (|V| - 1.23 V) above the thermodynamic onset, G = 5 mS (linear,
                        sharp); and a Tafel-like i0 (exp((|V| - 1.23 V) / b) - 1),
                        i0 = 20 uA, b = 0.25 V (no longer blind: the library's Tafel
                        form was built after this case showed the linear one's miss)
  sensor_delay          80 ms at 100 Hz; 60 ms on another strip (30 x 5 x 0.25 mm, laser
                        at 20 mm) sampled at 50 Hz
  beam_inertia          a 3 Hz mode with damping 0.1 (rings)
  electrode_resistance_ the response divided by 1 + eps / 2%
  strain
  driver_dead_band      a sharp 0.2 V band
  none                  open loop only; and the other strip at 50 Hz
  unexplained           the laser's zero creeping at 0.2 um/s; 0.1 mm of play in the
                        laser's mount (backlash)
  (either)              a laser that low-passes its reading (first order, 50 ms): a lag
                        the library has as a transport delay or as an overdamped mode, and
                        either name is taken as right

    ros2_ws/setup.sh && ros2_ws/.venv/bin/python bench/diagnosis_other_forms.py \
        [--keep DIR] [--quiet] [CASE ...]

Prints per case the verdict, the effect's fitted parameters, the held-out RMS of each
channel before and after [noise units] and the wall time; last line `right=<n>/<cases>
median_case_wall_s=<x> max_case_wall_s=<y>`. Progress (case k of n, elapsed, time left)
on stderr; --quiet leaves it out (the CLI runs --quiet either way).
"""
import argparse
import dataclasses
import datetime
import json
import math
import pathlib
import statistics
import subprocess
import tempfile
import time

import diagnosis_benchmark as bench
from diagnosis_benchmark import REPO, Effect
from ipmc_recordings.csv_format import write_csv_recording
from machine import load_report
import numpy as np

from ipmc_common.geometry import Geometry
from ipmc_common.progress import Progress
from ipmc_identification.calibration.predictions import RecordingModel
from ipmc_sim.model.parameters import load_parameters

OTHER_STRIP = Geometry(0.030, 0.005, 0.008, 0.00025)
OTHER_LASER_M = 0.020


class ExponentialDrying(Effect):
    def __init__(self, life_s):
        self.life_s = life_s

    def __call__(self, t_op, v, y, i, f):
        g = math.exp(-t_op / self.life_s)
        return y * g, i, f * g


class LinearSplitting(Effect):
    def __init__(self, conductance_s, onset_v=1.23):
        self.conductance_s, self.onset_v = conductance_s, onset_v

    def __call__(self, t_op, v, y, i, f):
        extra = self.conductance_s * max(abs(v) - self.onset_v, 0.0)
        return y, i + math.copysign(extra, v), f


class TafelSplitting(Effect):
    def __init__(self, exchange_a, slope_v, onset_v=1.23):
        self.exchange_a, self.slope_v, self.onset_v = exchange_a, slope_v, onset_v

    def __call__(self, t_op, v, y, i, f):
        over = abs(v) - self.onset_v
        extra = self.exchange_a * math.expm1(over / self.slope_v) if over > 0 else 0.0
        return y, i + math.copysign(extra, v), f


class RationalCracking(bench.Cracking):
    """The benchmark's strain, another loss with it: 1 / (1 + eps / eps_c)."""

    def gain(self, strain):
        return 1.0 / (1.0 + strain / self.critical)


class SharpBand(Effect):
    def __init__(self, width_v):
        self.width_v = width_v

    def drive(self, v):
        return np.sign(v) * np.maximum(np.abs(v) - self.width_v, 0.0)


class ZeroCreep(Effect):
    def __init__(self, rate_m_per_s):
        self.rate = rate_m_per_s

    def __call__(self, t_op, v, y, i, f):
        return y + self.rate * t_op, i, f


class Play(Effect):
    """The reading follows the strip only once it has moved `gap_m` the other way."""

    def __init__(self, gap_m):
        self.gap_m = gap_m

    def start(self, y0, period_s):
        self.out = y0

    def __call__(self, t_op, v, y, i, f):
        self.out = min(max(self.out, y - self.gap_m), y + self.gap_m)
        return self.out, i, f


class LowPassLaser(Effect):
    def __init__(self, time_constant_s):
        self.tau = time_constant_s

    def start(self, y0, period_s):
        self.keep, self.out = math.exp(-period_s / self.tau), y0

    def __call__(self, t_op, v, y, i, f):
        self.out = self.keep * self.out + (1.0 - self.keep) * y
        return self.out, i, f


# name: (right answers, effect, mix); mix keys: loop (default True), free_only, other_strip
CASES = {
    'none_open_loop': (('none',), Effect, {'loop': False}),
    'none_other_strip_50hz': (('none',), Effect, {'other_strip': True}),
    'drying_exponential': (('dehydration_drift',), lambda: ExponentialDrying(5000.0), {}),
    'drying_free_only': (('dehydration_drift',), lambda: ExponentialDrying(8000.0),
                         {'free_only': True}),
    'asymmetry_strong': (('direction_asymmetry',), lambda: bench.WeakerDown(0.6), {}),
    'electrolysis_linear': (('electrolysis_current',), lambda: LinearSplitting(5e-3), {}),
    'electrolysis_tafel': (('electrolysis_current',), lambda: TafelSplitting(2e-5, 0.25), {}),
    'delay_80ms': (('sensor_delay',), lambda: bench.Delay(0.08), {}),
    'delay_other_strip_50hz': (('sensor_delay',), lambda: bench.Delay(0.06),
                               {'other_strip': True}),
    'inertia_ringing': (('beam_inertia',), lambda: bench.Inertia(3.0, 0.1), {}),
    'cracking_rational': (('electrode_resistance_strain',), lambda: RationalCracking(0.02),
                          {}),
    'band_sharp': (('driver_dead_band',), lambda: SharpBand(0.2), {}),
    'zero_creep': (('unexplained',), lambda: ZeroCreep(2e-7), {}),
    'play': (('unexplained',), lambda: Play(1e-4), {}),
    'low_pass_laser': (('sensor_delay', 'beam_inertia'), lambda: LowPassLaser(0.05), {}),
}


def recordings_of(name, number):
    """The case's recordings (RecordingModel), the benchmark's builders on the case's mix."""
    _, effect, mix = CASES[name]
    saved = bench.SAMPLE, bench.LASER_M, bench.RATE_HZ, bench.N
    try:
        if mix.get('other_strip'):
            bench.SAMPLE, bench.LASER_M = OTHER_STRIP, OTHER_LASER_M
            bench.RATE_HZ, bench.N = 50.0, 3000
        base = load_parameters(REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml')
        rng = np.random.default_rng([2026, number])
        models = bench.case(bench.scaled_parameters(base, rng), rng, effect(),
                            mix.get('loop', True))
    finally:
        bench.SAMPLE, bench.LASER_M, bench.RATE_HZ, bench.N = saved
    # Each recording stamped with its start, as a rig's clock would (`started_at`): where a
    # mix leaves recordings out, the strip still ran through them, and only the stamps say so.
    start, stamped = datetime.datetime(2026, 12, 1, 10, 0, tzinfo=datetime.timezone.utc), []
    for m in models:
        info = dataclasses.replace(m.recording.info,
                                   started_at=start.isoformat(timespec='milliseconds'))
        stamped.append(RecordingModel.of(m.name, dataclasses.replace(m.recording, info=info)))
        start += datetime.timedelta(seconds=m.recording.time_s.size
                                    / m.recording.info.sample_rate_hz)
    if mix.get('free_only'):
        stamped = [m for m in stamped if m.recording.info.condition != 'blocked']
    return stamped


def run_case(name, number, folder: pathlib.Path):
    """Writes the case's CSV recordings to `folder`, runs the diagnose CLI on them (in the
    order they were made) and returns (diagnosis.json, wall time [s])."""
    folder.mkdir(parents=True, exist_ok=True)
    args = []
    for k, model in enumerate(recordings_of(name, number)):
        stem = folder / f'{k:02d}_{model.name}'
        write_csv_recording(model.recording, stem)
        args += ['--recording', str(stem)]
    t0 = time.perf_counter()
    done = subprocess.run([str(REPO / 'ros2_ws' / 'run.sh'), 'ipmc_identification', 'diagnose',
                           *args, '--out', str(folder / 'diagnosis'), '--quiet'], cwd=REPO,
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f'{name}: diagnose exited {done.returncode}:\n{done.stderr}')
    return json.loads((folder / 'diagnosis' / 'diagnosis.json').read_text()), wall


def summary(d) -> str:
    chosen = next((e for e in d['effects'] if e.get('chosen')), None)
    found = ''
    if chosen is not None:
        found = ' ' + ', '.join(f'{k} {p["value"]:.4g}' for k, p in chosen['parameters'].items())
    elif d.get('closest'):
        c = d['closest']
        found = f" (closest {c['name']} {c.get('variant') or ''}".rstrip() + ')'
    rms = ', '.join(f"{c} {v['before']['rms']:.2f} -> {v['after']['rms']:.2f}"
                    for c, v in d['channels'].items())
    return f'{found}; rms {rms}'


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('cases', nargs='*', metavar='CASE',
                        help=f'some of: {", ".join(CASES)} (default: all)')
    parser.add_argument('--keep', type=pathlib.Path, default=None,
                        help='folder to keep the recordings and diagnoses in')
    parser.add_argument('--quiet', action='store_true', help='no progress lines on stderr')
    args = parser.parse_args()
    unknown = [n for n in args.cases if n not in CASES]
    if unknown:
        parser.error(f'unknown case {unknown[0]!r}; the cases: {", ".join(CASES)}')
    names = args.cases or list(CASES)
    right, walls = 0, []
    progress = Progress('diagnosis_other_forms', enabled=not args.quiet)
    progress.stage('cases', total=len(names))
    with tempfile.TemporaryDirectory() as scratch:
        root = args.keep or pathlib.Path(scratch)
        for name in names:
            answers = CASES[name][0]
            d, wall = run_case(name, list(CASES).index(name), root / name)
            ok = d['verdict'] in answers
            right += ok
            print(f"{name:24s} {'/'.join(answers):28s} -> {d['verdict']:28s} "
                  f"{'ok  ' if ok else 'MISS'}{summary(d)}; {wall:.0f} s ({load_report()})",
                  flush=True)
            walls.append(wall)
            progress.advance(detail=name)
    progress.done()
    print(f'right={right}/{len(names)} median_case_wall_s={statistics.median(walls):.0f} '
          f'max_case_wall_s={max(walls):.0f}')


if __name__ == '__main__':
    main()
