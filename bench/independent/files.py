"""Writing a recording as `ipmc-csv-1` (README, "The CSV format ipmc-csv-1"), by hand: a
header row, one row per sample, SI units; NAME.yaml beside it with a `recording:` section."""
import math
import pathlib

import yaml


def _cell(v: float) -> str:
    return 'nan' if not math.isfinite(v) else repr(float(v))


def write_recording(directory, name: str, columns: dict, info: dict):
    """NAME.csv (columns in the order given) and NAME.yaml (`info`: the recording keys)."""
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    names = list(columns)
    rows = zip(*(columns[n] for n in names))
    with open(directory / f'{name}.csv', 'w') as f:
        f.write(','.join(names) + '\n')
        for row in rows:
            f.write(','.join(_cell(v) for v in row) + '\n')
    document = {'recording': {'format': 'ipmc-csv-1', 'csv': f'{name}.csv', **info}}
    (directory / f'{name}.yaml').write_text(yaml.safe_dump(document, sort_keys=False))
    return directory / f'{name}.csv', directory / f'{name}.yaml'
