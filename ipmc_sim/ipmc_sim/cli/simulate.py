"""simulate: run the IPMC model on an experiment file; write CSV, PNG and summary.json.

    ros2 run ipmc_sim simulate --config config/simulate_step_3v.yaml --out out/step_3v
"""
import argparse
import sys

from ipmc_common.errors import IpmcError
from ipmc_common.output import writes_reported

from .. import report
from ..experiment import load_experiment


def _main(argv) -> int:
    parser = argparse.ArgumentParser(prog='simulate', description=__doc__.splitlines()[0])
    parser.add_argument('--config', required=True, help='experiment YAML (node "simulate")')
    parser.add_argument('--out', required=True, help='output folder (created if missing)')
    args = parser.parse_args(argv)
    try:
        experiment = load_experiment(args.config)
        result = experiment.run()
        reading_only = sorted({'beam_inertia', 'sensor_delay'}
                              & set(experiment.augmentations.by_name))
        if reading_only and experiment.laser is None:
            print(f"simulate: {', '.join(reading_only)} act(s) on the laser reading only, and "
                  "the experiment has no 'laser': the outputs are the quasi-static ones",
                  file=sys.stderr)
    except IpmcError as err:
        print(f'simulate: {err}', file=sys.stderr)
        return 2
    try:
        out = report.OutputFolder(args.out)
    except IpmcError as err:
        print(f'simulate: {err}', file=sys.stderr)
        return 2
    try:
        out.write_csv('signals.csv', report.columns(result))
        report.plot_result(out.file('signals.png'), result, experiment.source.name)
        data = report.summary(result)
        data['experiment'] = str(experiment.source)
        data['augmentations'] = sorted(experiment.augmentations.by_name)
        out.write_json('summary.json', data)
        out.commit()
    except BaseException:
        out.discard()
        raise
    print(f'simulate: wrote signals.csv, signals.png, summary.json to {out.path}')
    return 0


def main(argv=None) -> int:
    with writes_reported('simulate'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
