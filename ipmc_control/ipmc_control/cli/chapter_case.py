"""chapter_case: the chapter's closed-loop J (Table 2.3, section 2.4.6) against simulated rigs.

    chapter_case --config config/chapter_case.yaml --out out/chapter_case [--jobs 2]

Offline and in-process (no ROS); the study is ipmc_control.studies.chapter_case. Each
variant's free settings ([low, high] in the config) are fitted to Table 2.3 first; section
2.4.6 is held out. Writes case.md (the table per experiment, the regimes), case.json and
case.png (the ratios per experiment and variant).
Exit 0 when it ran, 2 on a bad config.
"""
import argparse
import json
import sys

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parameter_files import load_document

from ..plots import plot_chapter_case
from ..studies.chapter_case import case_markdown, load_case, run_case


def print_step(variant, values, value):
    fitted = ', '.join(f'{k} {v:.4g}' for k, v in values.items())
    print(f'chapter_case: {variant}: {fitted}: ln-ratio rms {value:.3f}', flush=True)


def _main(argv):
    parser = argparse.ArgumentParser(prog='chapter_case', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with plant_sim, controller and '
                        'chapter_case sections (or their base files)')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--jobs', type=int, default=2, help='worker processes')
    args = parser.parse_args(argv)
    try:
        plan = load_case(load_document(args.config))
        out = output_folder(args.out, check_only=False)
    except ConfigError as err:
        print(f'chapter_case: {args.config}: {err}', file=sys.stderr)
        return 2
    results = run_case(plan, args.jobs, print_step)
    (out / 'case.json').write_text(json.dumps(results, indent=1, default=float) + '\n')
    (out / 'case.md').write_text(case_markdown(results))
    plot_chapter_case(results, out / 'case.png')
    print((out / 'case.md').read_text().split('\n## ')[0])
    return 0


def main(argv=None):
    with writes_reported('chapter_case'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
