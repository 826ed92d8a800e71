"""check_config: check every section and key of a run's parameter files, touching nothing.

    check_config --config config/ift_tune_1p5mm.yaml [--params FILE ...] [--job tune]

The config with its base files, then each --params file laid over it (as rig.sh gives them
to the nodes): a section no node or job takes, or a key, type or value a node or job would
refuse, stops with exit 2 and its name. rig.sh runs it before it starts any node.
"""
import argparse
import sys

from ipmc_common.errors import ConfigError
from ipmc_common.parameter_files import load_document, merge

from ..run_check import JOB_NODE_SECTIONS, JOB_READERS, check_run


def main(argv=None):
    parser = argparse.ArgumentParser(prog='check_config', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='experiment parameter file')
    parser.add_argument('--params', action='append', default=[],
                        help='one more parameter file laid over it (repeatable)')
    parser.add_argument('--job', choices=sorted({*JOB_READERS, *JOB_NODE_SECTIONS}),
                        help="the run's job")
    args = parser.parse_args(argv)
    try:
        document = load_document(args.config)
        for extra in args.params:
            document = merge(document, load_document(extra))
        check_run(document, args.job)
    except ConfigError as err:
        print(f'check_config: {args.config}: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
