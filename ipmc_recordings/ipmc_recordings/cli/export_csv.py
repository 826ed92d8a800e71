"""export_csv: an experiment bag (live or imported) to the CSV format ipmc-csv-1, or a
device run of several strips (the stepper motor) to ipmc-csv-2.

    export_csv BAG --out NAME [--geometry L_T,L_C,W,T] [--laser-position X]

Writes NAME.csv and NAME.yaml. A live bag from plant_sim knows its strip; a driver's does
not: give --geometry [m] and --laser-position [m] then. Exit 2 on bad input, naming it.
"""
import argparse
from dataclasses import replace
import pathlib
import sys

from ipmc_common.errors import ConfigError
from ipmc_common.geometry import Geometry
from ipmc_common.output import output_folder, writes_reported

from ..bag_recording import device_recording_of, is_device_run, recording_of
from ..bags import BagError, read_experiment
from ..csv_format import write_csv_recording, write_device_csv


def _with_info(recording, **changes):
    return replace(recording, info=replace(recording.info, **changes))


def _main(argv):
    parser = argparse.ArgumentParser(prog='export_csv', description=__doc__.split('\n')[0])
    parser.add_argument('bag', help='experiment bag directory')
    parser.add_argument('--out', required=True, help='NAME: writes NAME.csv and NAME.yaml')
    parser.add_argument('--geometry', help='L_T,L_C,W,T [m] when the bag does not say')
    parser.add_argument('--laser-position', type=float, help='[m] when the bag does not say')
    args = parser.parse_args(argv)
    try:
        data = read_experiment(args.bag)
        device = is_device_run(data)
        recording = (device_recording_of if device else recording_of)(data, args.bag)
        if args.geometry:
            values = [float(v) for v in args.geometry.split(',')]
            if len(values) != 4:
                raise ConfigError(f"'--geometry' needs L_T,L_C,W,T [m], got {args.geometry!r}")
            recording = _with_info(recording, geometry=Geometry(*values))
        if args.laser_position is not None:
            recording = _with_info(recording, laser_position_m=args.laser_position)
        out = pathlib.Path(args.out)
        output_folder(out.parent)
        write = write_device_csv if device else write_csv_recording
        yaml_path, csv_path = write(recording, out)
    except (BagError, ConfigError, ValueError) as err:
        print(f'export_csv: {err}', file=sys.stderr)
        return 2
    print(f'export_csv: {len(recording)} samples -> {csv_path}, {yaml_path}')
    return 0


def main(argv=None):
    with writes_reported('export_csv'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
