"""bag_recover: rebuild a complete bag from one whose recorder was killed.

    bag_recover bags/<experiment> [--out bags/<experiment>_recovered]

Keeps every message of the complete MCAP chunks (the recorder flushes one every
`flush_period_s`) and writes a new bag with metadata.yaml; prints the count per topic.
Exit 2, naming the cause, when the input is no MCAP file, holds no complete message, or the
output exists already.
"""
import argparse
import pathlib
import sys

from ..bags import BagError, recover


def main(argv=None):
    parser = argparse.ArgumentParser(prog='bag_recover', description=__doc__.split('\n')[0])
    parser.add_argument('bag', help='damaged bag directory (or its .mcap file)')
    parser.add_argument('--out', help='new bag directory (default: <bag>_recovered)')
    args = parser.parse_args(argv)
    source = pathlib.Path(args.bag)
    out = pathlib.Path(args.out) if args.out else source.with_name(source.name + '_recovered')
    try:
        counts = recover(source, out)
    except BagError as err:
        print(f'bag_recover: {err}', file=sys.stderr)
        return 2
    except OSError as err:
        print(f'bag_recover: {err.filename or source}: {err.strerror}', file=sys.stderr)
        return 2
    for topic, n in sorted(counts.items()):
        print(f'{topic}: {n} messages')
    print(f'recovered bag: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
