"""calibrate: fit the material parameters (Table 2.2) to recordings of one strip.

    calibrate --recording PATH [--recording PATH ...] --out DIR [--initial PARAMS.yaml]
              [--holdout PATH ...] [--max-evaluations N] [--workers N] [--quiet]

PATH is an experiment bag (live or imported) or a CSV recording (NAME). Free recordings give
current and laser displacement, blocked ones current and force: the circuit is fitted on
the currents, the coupling on the forces, E on the displacements, then all jointly
(ipmc_identification.calibration.fit). The model's input is the voltage recorded at the strip, the
command where that is all a recording has, so closed-loop recordings serve too. --holdout
recordings (any geometry: the 30 and 35 mm samples of Fig. 2.12) are predicted with the
result, not fitted. An initial model file's driver_dead_band and sensor_delay are held:
every recording's input passes through the band, every predicted laser reading lags by the
delay, and parameters.yaml carries both (any other augmentation is refused: diagnose fits
those). Writes DIR/parameters.yaml (the material
file format, identification geometry the fitted strip's), DIR/calibration.json,
DIR/report.md and a PNG per recording, all at once at the end. Exit 2 on bad input
(nothing written). Progress (the stage, its model runs of at most N, elapsed and time
left) goes to stderr, never stdout; --quiet leaves it out.
"""
import argparse
from dataclasses import replace
import sys

from ipmc_recordings.bags import BagError

from ipmc_common.errors import ConfigError, IpmcError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parallel import Workers
from ipmc_common.progress import Progress
from ipmc_sim.model.augmented import SampleAugmentations, load_model
from ipmc_sim.report import OutputFolder

from ..calibration.fit import calibrate
from ..calibration.report import write_calibration
from .recordings import recording_models

DEFAULT_INITIAL = 'config/materials/nafion_pt_table_2_2.yaml'
# Augmentations of an initial model file that calibrate holds: what stands between the
# strip and the recording (the driver's band before it, the laser's delay after it), so
# the strip's own physics is fitted behind them.
HELD = ('driver_dead_band', 'sensor_delay')


def _held(entries, path):
    """The initial file's augmentations, refused unless calibrate can hold them."""
    # (A laser's first-order lag is a filter calibrate does not run: diagnose's to fit.)
    others = sorted(e.name for e in entries if e.name not in HELD
                    or (e.name == 'sensor_delay' and e.variant == 'first-order lag'))
    if others:
        raise ConfigError(f'{path}: calibrate holds only {", ".join(HELD)}; {others} are '
                          "diagnose's to fit: start from the parameters.yaml beside the model "
                          'file')
    return entries


def _through(models, held):
    """The recordings as the held physics makes the model see them: the input through
    the band, the laser reading delayed."""
    extra = SampleAugmentations(held)
    return [replace(m, input_v=extra.through_dead_band(m.input_v),
                    reading_delay_s=extra.sensor_delay_s) for m in models]




def _main(argv) -> int:
    parser = argparse.ArgumentParser(prog='calibrate', description=__doc__.splitlines()[0])
    parser.add_argument('--recording', action='append', required=True, metavar='PATH',
                        help='a recording to fit (bag or CSV stem); repeat for more')
    parser.add_argument('--holdout', action='append', default=[], metavar='PATH',
                        help='a recording to predict, not fit; repeat for more')
    parser.add_argument('--initial', default=DEFAULT_INITIAL,
                        help=f'material file to start from (default {DEFAULT_INITIAL})')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--max-evaluations', type=int, default=2000,
                        help='model evaluations per least-squares stage, in [10, 100000]')
    parser.add_argument('--workers', type=int, default=None,
                        help="processes sharing each Jacobian's model runs, in [1, 64] "
                             '(default: the cores available; the fit is the same)')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress lines on stderr')
    args = parser.parse_args(argv)
    try:
        if not 10 <= args.max_evaluations <= 100000:
            raise ConfigError(f"'--max-evaluations' must be in [10, 100000], got "
                              f'{args.max_evaluations}')
        if args.workers is not None and not 1 <= args.workers <= 64:
            raise ConfigError(f"'--workers' must be in [1, 64], got {args.workers}")
        initial, held = load_model(args.initial)
        held = _held(held, args.initial)
        taken = set()
        models = _through(recording_models(args.recording, taken, 'calibrate'), held)
        holdout = _through(recording_models(args.holdout, taken, 'calibrate'), held)
        output_folder(args.out, check_only=True)       # before minutes of fitting
        with Workers(args.workers, preload=(
                'ipmc_identification.calibration.fit', 'ipmc_sim.model.kernels:load_all')) as pool:
            result = calibrate(models, initial, holdout, max_evaluations=args.max_evaluations,
                               differences=pool.differences,
                               progress=Progress('calibrate', enabled=not args.quiet))
        out = OutputFolder(args.out)
    except (IpmcError, BagError) as err:
        print(f'calibrate: {err}', file=sys.stderr)
        return 2
    try:
        write_calibration(result, models, holdout, out, args.initial, held)
        out.commit()
    except BaseException:
        out.discard()
        raise
    for name, why in result.unidentifiable.items():
        print(f'calibrate: not identified: {name}: {why}')
    for group, table in (('fit', result.fit_nrmse), ('holdout', result.holdout_nrmse)):
        for name, channels in table.items():
            figures = ', '.join(f'{c} {v:.4g}' for c, v in channels.items())
            print(f'calibrate: {group} {name}: NRMSE {figures}')
    print(f'calibrate: {len(models)} recordings fitted in {result.wall_s:.1f} s -> '
          f'{out.path / "parameters.yaml"}')
    return 0


def main(argv=None) -> int:
    with writes_reported('calibrate'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
