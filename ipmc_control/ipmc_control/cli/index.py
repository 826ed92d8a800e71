"""index: every experiment under a folder, one line each.

    index DIR [--out FOLDER]

Finds every bag (live or imported) and CSV recording under DIR and prints id, start time,
source, condition, reference kind and size [m], mode and gains, J [m^2], peak voltage [V],
duration [s], samples and gaps; writes the same as FOLDER/index.json and FOLDER/index.csv
(FOLDER defaults to DIR). A bag that cannot be read is listed under 'unreadable' with the
reason (exit 1); exit 2 when DIR is no folder or FOLDER cannot be written.
"""
import argparse
import sys

from ipmc_recordings.bags import BagError

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported

from ..experiment_index import build_index, table_text, write_index


def _main(argv):
    parser = argparse.ArgumentParser(prog='index', description=__doc__.split('\n')[0])
    parser.add_argument('folder', help='folder of experiments (searched recursively)')
    parser.add_argument('--out', help='where index.json and index.csv go (default: the folder)')
    args = parser.parse_args(argv)
    try:
        rows, problems = build_index(args.folder)
        out = output_folder(args.out or args.folder)
    except (BagError, ConfigError) as err:
        print(f'index: {err}', file=sys.stderr)
        return 2
    print(table_text(rows), end='')
    json_path, csv_path = write_index(rows, problems, out)
    for problem in problems:
        print(f'index: unreadable: {problem}', file=sys.stderr)
    print(f'index: {len(rows)} experiments -> {json_path}, {csv_path}')
    return 1 if problems else 0


def main(argv=None):
    with writes_reported('index'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
