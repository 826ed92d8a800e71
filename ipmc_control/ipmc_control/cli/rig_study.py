"""rig_study: which features of the rig make IFT tune as it did on the chapter's rig.

    rig_study --config config/rig_study.yaml --out out/rig_study [--jobs 2]

Offline and in-process (no ROS); the study itself is ipmc_control.studies.rig_study (the
variants, the trend checks, the report). Writes study.md (one table per variant and the
trend checks) and study.json. Exit 0 when it ran, 2 on a bad config.
"""
import argparse
import json
import sys

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parameter_files import load_document

from ..studies.rig_study import load_study, run_study, study_markdown


def print_result(variant, target, row):
    if isinstance(row, str):
        print(f'rig_study: {variant} {target * 1e3:g} mm: {row}', flush=True)
    else:
        print(f"rig_study: {variant:24s} {target * 1e3:4g} mm: Kp {row['kp']:7.0f} "
              f"Ki {row['ki']:6.0f} Kd {row['kd']:6.0f}  J "
              f"{row['improvement_percent']:5.1f}% better", flush=True)


def _main(argv):
    parser = argparse.ArgumentParser(prog='rig_study', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with plant_sim, controller, '
                        'tune and rig_study sections (or their base files)')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--jobs', type=int, default=2, help='worker processes')
    args = parser.parse_args(argv)
    try:
        plan = load_study(load_document(args.config))
        out = output_folder(args.out, check_only=False)
    except ConfigError as err:
        print(f'rig_study: {args.config}: {err}', file=sys.stderr)
        return 2
    results = run_study(plan, args.jobs, print_result)
    (out / 'study.json').write_text(json.dumps(results, indent=1, default=float) + '\n')
    (out / 'study.md').write_text(study_markdown(results))
    print((out / 'study.md').read_text().split('\n## ')[0])
    return 0


def main(argv=None):
    with writes_reported('rig_study'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
