"""diagnose: where the model and recordings of one strip differ, and which physics it left out.

    diagnose --recording PATH [--recording PATH ...] --out DIR [--parameters PARAMS.yaml]
             [--block-s S] [--workers N] [--quiet]

PATH: a bag or a CSV recording (NAME); all of one strip. The recordings are split in time
(blocks of S seconds, even ones to train, odd ones held out), the model calibrated on the
training blocks, its held-out residual tested, every augmentation of the library fitted
and scored held out (ipmc_identification.diagnosis). Writes DIR/diagnosis.json, DIR/report.md,
DIR/model.yaml (the calibrated parameters and the chosen augmentation),
DIR/parameters.yaml (the calibrated parameters alone) and PNGs, all at once. Exit 0 on any
verdict, 2 on bad input (nothing written), 1 on an internal failure. The candidates are
fitted on N processes (default: the cores available). Progress (the stage, candidate n of
m, elapsed and time left) goes to stderr, never stdout; --quiet leaves it out.
"""
import argparse
import sys
import traceback

from ipmc_recordings.bags import BagError

from ipmc_common.errors import IpmcError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.progress import Progress
from ipmc_sim.model.parameters import load_parameters
from ipmc_sim.report import OutputFolder

from ..diagnosis.diagnose import BLOCK_S, diagnose
from ..diagnosis.report import write_diagnosis
from .calibrate import DEFAULT_INITIAL
from .recordings import recording_models


def _main(argv) -> int:
    parser = argparse.ArgumentParser(prog='diagnose', description=__doc__.splitlines()[0])
    parser.add_argument('--recording', action='append', required=True, metavar='PATH',
                        help='a recording of the strip (bag or CSV stem); repeat for more')
    parser.add_argument('--parameters', default=DEFAULT_INITIAL,
                        help=f'material file to calibrate from (default {DEFAULT_INITIAL})')
    parser.add_argument('--block-s', type=float, default=BLOCK_S,
                        help=f'train/held-out block length [s], in [1, 3600] '
                             f'(default {BLOCK_S:g})')
    parser.add_argument('--workers', type=int, default=None,
                        help='processes fitting the candidates, in [1, 64] (default: the '
                             'cores available)')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress lines on stderr')
    args = parser.parse_args(argv)
    try:
        if not 1.0 <= args.block_s <= 3600.0:
            raise BagError(f"'--block-s' must be in [1, 3600] s, got {args.block_s:g}")
        if args.workers is not None and not 1 <= args.workers <= 64:
            raise BagError(f"'--workers' must be in [1, 64], got {args.workers}")
        initial = load_parameters(args.parameters)
        models = recording_models(args.recording, set(), 'diagnose')
        output_folder(args.out, check_only=True)
    except (IpmcError, BagError) as err:
        print(f'diagnose: {err}', file=sys.stderr)
        return 2
    try:
        result = diagnose(models, initial, block_s=args.block_s, workers=args.workers,
                          progress=Progress('diagnose', enabled=not args.quiet))
        out = OutputFolder(args.out)
        try:
            write_diagnosis(result, out)
            out.commit()
        except BaseException:
            out.discard()
            raise
    except IpmcError as err:
        print(f'diagnose: {err}', file=sys.stderr)
        return 2
    except Exception:                                   # an internal failure, said whole
        traceback.print_exc()
        return 1
    found = ''
    if result.chosen is not None:
        values = result.chosen.augmentation.parameters_of(result.chosen.values)
        found = ' (' + ', '.join(f'{k} {v:.4g}' for k, v in values.items()) + ')'
    elif result.ambiguous:
        found = ' (' + ' or '.join(c.augmentation.key for c, _ in result.ambiguous) + ')'
    if result.suggestion is not None:
        found += f'; the recording that would decide: {result.suggestion.plan.words()}'
    print(f'diagnose: verdict {result.verdict}{found} -> {out.path / "report.md"}')
    return 0


def main(argv=None) -> int:
    with writes_reported('diagnose'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
