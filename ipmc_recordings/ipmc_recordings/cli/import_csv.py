"""import_csv: lab recordings (NAME.csv + NAME.yaml, format ipmc-csv-1) into experiment bags.

    import_csv NAME [NAME ...] --out DIR

Each recording becomes DIR/NAME/, a rosbag2 bag (MCAP) in the layout of a live experiment:
/actuator_state, /voltage_command, /controller_state (when there is a reference),
/recording/extra (the other columns) and /experiment/metadata (the YAML and the CSV's
sha256), so every tool reads imports and live runs alike. Warnings (gaps, unknown columns)
are printed; bad input stops with exit 2, naming the file and the line, before anything is
written.
"""
import argparse
import datetime
import sys

from ament_index_python.packages import get_package_share_directory
import yaml

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported

from ..bag_recording import write_recording_bag
from ..bags import BagError, typestore_with
from ..csv_format import files_of, read_csv_recording


def _main(argv):
    parser = argparse.ArgumentParser(prog='import_csv', description=__doc__.split('\n')[0])
    parser.add_argument('recordings', nargs='+', help='NAME (or NAME.csv, NAME.yaml)')
    parser.add_argument('--out', required=True, help='folder of the bags (created)')
    args = parser.parse_args(argv)
    try:
        read = [(name, *read_csv_recording(name)) for name in args.recordings]
        out = output_folder(args.out)
    except ConfigError as err:
        print(f'import_csv: {err}', file=sys.stderr)
        return 2
    typestore = typestore_with([get_package_share_directory('ipmc_interfaces')])
    for name, recording, warnings in read:
        for warning in warnings:
            print(f'import_csv: warning: {warning}', file=sys.stderr)
        yaml_path, _ = files_of(name)
        bag = out / yaml_path.stem
        metadata = {'experiment_id': yaml_path.stem,
                    'recording': yaml.safe_load(yaml_path.read_text())['recording'],
                    'source_file': recording.info.source_file,
                    'source_sha256': recording.info.source_sha256,
                    'imported_at': datetime.datetime.now(datetime.timezone.utc).isoformat()}
        try:
            write_recording_bag(recording, bag, typestore, metadata)
        except BagError as err:
            print(f'import_csv: {err}', file=sys.stderr)
            return 2
        print(f'import_csv: {yaml_path.stem}: {len(recording)} samples -> {bag}')
    return 0


def main(argv=None):
    with writes_reported('import_csv'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
