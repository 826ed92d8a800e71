"""config_files: the parameter files of an experiment file, lowest first (rig.sh uses it).

    config_files config/ift_tune_1p5mm.yaml
    # /abs/config/simulated_rig.yaml
    # /abs/config/ift_tune_1p5mm.yaml

Prints one absolute path per line: the base files named in the file's `rig: base_files`
(each after its own bases), then the file. Exit 2 with the reason on a bad file.
"""
import argparse
import sys

from ..errors import ConfigError
from ..parameter_files import file_chain, load_document


def main(argv=None):
    parser = argparse.ArgumentParser(prog='config_files', description=__doc__.split('\n')[0])
    parser.add_argument('config', help='experiment parameter file')
    args = parser.parse_args(argv)
    try:
        chain = file_chain(args.config)
        load_document(args.config)        # every file of the chain parses
    except ConfigError as err:
        print(f'config_files: {err}', file=sys.stderr)
        return 2
    for path in chain:
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
