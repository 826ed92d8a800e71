"""Benchmark: calibration on recordings of strips whose parameters are known.

From one run: 5 parameter sets, each Table 2.2 with every entry (each slope and intercept
apart) scaled by a random factor in [0.8, 1.25] (ipmc_identification.calibration.synthetic).
For each: free and blocked 60 s steps from rest at 1, 2 and 3 V, and a +/-3 V 0.1 Hz sine held out,
at 100 Hz, with the rig's noise (laser 3 um resolution and 1 um rms, current 0.2 mA rms,
force 2 mgf rms), on the 24 mm identification sample; also held out, Fig. 2.12's check,
2 V steps of the same material cut 30 and 35 mm long. Calibration starts from Table 2.2.
Prints per set the median and the worst relative error of the identified parameters (each
line evaluated at 1, 2 and 3 V), the held-out sine's displacement NRMSE, the wall time, and,
as a baseline of the same run, the wall time of one plain simulation of the six recordings
(Plant.simulate with the exact blocked force), so that the calibration's cost reads as a
number of such simulations on any machine.

The calibration shares its Jacobians' model runs over --workers processes, as the
calibrate CLI does (default: the cores available; the fit is the same on any number).
Progress (set k of n, the stage, elapsed, time left) on stderr; --quiet leaves it out.

Last line: param_err_median=<x> param_err_max=<y> heldout_nrmse=<z> calib_wall_s=<w>
(medians over the sets). Goals: 0.02, 0.10, 0.02, 60 s.

    ros2_ws/.venv/bin/python bench/calibration_speed.py [--sets N] [--seed S] [--workers N]
        [--quiet]
"""
import argparse
import pathlib
import statistics
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_recordings', 'ipmc_sim', 'ipmc_identification'):
    sys.path.insert(0, str(REPO / pkg))

from machine import Phase, require_idle  # noqa: E402

from ipmc_common.geometry import Geometry  # noqa: E402
from ipmc_common.parallel import Workers  # noqa: E402
from ipmc_common.progress import Progress  # noqa: E402
from ipmc_identification.calibration.fit import calibrate, relative_errors  # noqa: E402
from ipmc_identification.calibration.predictions import RecordingModel  # noqa: E402
from ipmc_identification.calibration.synthetic import (  # noqa: E402
    scaled_parameters,  # noqa: E402
    step_recordings,
    synthetic_recording,
)
from ipmc_sim.model.parameters import load_parameters  # noqa: E402

SAMPLE = Geometry(0.024, 0.005, 0.010, 0.0007)
LASER_M = 0.017
RATE_HZ, DURATION_S = 100.0, 60.0


def one_set(base, rng):
    truth = scaled_parameters(base, rng)
    models = [RecordingModel.of(name, r) for name, r in
              step_recordings(truth, SAMPLE, LASER_M, rng, duration_s=DURATION_S,
                              rate_hz=RATE_HZ).items()]
    t = np.arange(int(DURATION_S * RATE_HZ)) / RATE_HZ
    sine = RecordingModel.of('sine_0.1Hz', synthetic_recording(
        truth, SAMPLE, LASER_M, 3.0 * np.sin(2 * np.pi * 0.1 * t), RATE_HZ, 'free', rng))
    # Fig. 2.12's geometry check: the same material 30 and 35 mm long, a 2 V step.
    longer = [RecordingModel.of(f'{L * 1e3:.0f}mm', synthetic_recording(
        truth, Geometry(L, 0.005, 0.010, 0.0007), L - 0.012, np.full(t.size, 2.0), RATE_HZ,
        'free', rng)) for L in (0.030, 0.035)]
    return truth, models, sine, longer


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--sets', type=int, default=5)
    parser.add_argument('--seed', type=int, default=2026)
    parser.add_argument('--workers', type=int, default=None,
                        help='processes sharing the Jacobians (default: the cores available)')
    parser.add_argument('--quiet', action='store_true', help='no progress lines on stderr')
    parser.add_argument('--allow-busy', action='store_true',
                        help='time even on a busy machine (bench/machine.py)')
    args = parser.parse_args()
    require_idle()
    progress = Progress('calibration_speed', enabled=not args.quiet)
    base = load_parameters(REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml')
    rng = np.random.default_rng(args.seed)
    medians, worsts, heldouts, walls = [], [], [], []
    for k in range(args.sets):
        truth, models, sine, longer = one_set(base, rng)
        with Phase() as baseline:
            t0 = time.perf_counter()
            for m in models:
                m.predict(truth)
            one_eval = time.perf_counter() - t0
        with Phase() as phase, Workers(args.workers) as pool:
            cal = calibrate(models, base, [sine] + longer, differences=pool.differences,
                            progress=progress.within(f'set {k + 1} of {args.sets}'))
        identified = {cal.parametrization.entry_of(i) for i in np.flatnonzero(cal.fitted)}
        errors = relative_errors(cal.params, truth, identified)
        worst = max(errors, key=errors.get)
        medians.append(statistics.median(errors.values()))
        worsts.append(errors[worst])
        heldouts.append(cal.holdout_nrmse['sine_0.1Hz']['displacement_m'])
        walls.append(cal.wall_s)
        print(f'set {k}: identified {len(identified)}/11 entries, not: '
              f'{", ".join(cal.unidentifiable) or "none"}; relative error median '
              f'{medians[-1]:.4f}, worst {worsts[-1]:.4f} ({worst}); held-out sine '
              f'displacement NRMSE {heldouts[-1]:.4f}, 30 and 35 mm strips '
              + ' '.join(f"{cal.holdout_nrmse[m.name]['displacement_m']:.4f}"
                         for m in longer) + f'; calibration {walls[-1]:.1f} s = '
              f'{walls[-1] / one_eval:.0f} plain simulations of the six recordings '
              f'(Plant.simulate, exact blocked force: {one_eval * 1e3:.0f} ms, '
              f'{baseline.report()}); {phase.report()}',
              flush=True)
    print(f'param_err_median={statistics.median(medians):.4f} '
          f'param_err_max={statistics.median(worsts):.4f} '
          f'heldout_nrmse={statistics.median(heldouts):.4f} '
          f'calib_wall_s={statistics.median(walls):.1f}')


if __name__ == '__main__':          # the workers import this module: guarded
    main()
