"""The index of a folder of experiments (pure): one row per bag or CSV recording, for the
terminal, JSON and CSV. Columns (None / empty where they do not apply):

  id, started_at (ISO 8601), source (plant_sim | driver | import | csv), condition,
  reference (stairs | levels | step | sine | recorded | open loop | program: a stepper's),
  reference_size_m (the amplitude, or the largest |level|), mode (pid | gs | open loop |
  recorded | stepper), kp [V/m],
  ki [V/(m s)], kd [V s/m], cost_j [m^2] (eq. 2.15), peak_voltage_v [V], duration_s [s],
  samples, gaps (sample intervals longer than 1.5 nominal periods), path.
"""
import csv
import io
import json
import math
import pathlib
from typing import List, Tuple

from ipmc_recordings.bags import BagError
import numpy as np

from ipmc_common.errors import ConfigError

from .experiments import Experiment, find_experiments, load_experiment

COLUMNS = ('id', 'started_at', 'source', 'condition', 'reference', 'reference_size_m', 'mode',
           'kp', 'ki', 'kd', 'cost_j', 'peak_voltage_v', 'duration_s', 'samples', 'gaps',
           'path')
GAP_PERIODS = 1.5


def gaps_of(time_s, sample_rate_hz: float) -> int:
    """Intervals longer than GAP_PERIODS nominal periods (the median interval when the
    nominal rate is unknown)."""
    dt = np.diff(np.asarray(time_s, float))
    if not dt.size:
        return 0
    period = 1.0 / sample_rate_hz if sample_rate_hz > 0 else float(np.median(dt))
    return int(np.sum(dt > GAP_PERIODS * period))


def _reference(experiment: Experiment):
    if experiment.is_device:
        return 'program', None
    reference = experiment.metadata.get('reference')
    if isinstance(reference, dict) and reference.get('kind'):
        levels = [abs(float(v)) for v in reference.get('levels_m') or []]
        size = max(levels) if reference['kind'] == 'levels' and levels else \
            abs(float(reference.get('amplitude_m', 0.0)))
        return reference['kind'], size
    if experiment.loop is not None:
        return 'recorded', float(np.nanmax(np.abs(experiment.loop.reference_m)))
    return 'open loop', None


def index_row(experiment: Experiment) -> dict:
    recording, meta = experiment.recording, experiment.metadata
    kind, size = _reference(experiment)
    gains = meta.get('gains') if isinstance(meta.get('gains'), dict) else {}
    mode = meta.get('mode') or ('stepper' if experiment.is_device else
                                'recorded' if experiment.loop is not None else 'open loop')
    volts = recording.input_voltage_v
    volts = volts[np.isfinite(volts)]
    t = recording.time_s
    return {'id': experiment.id, 'started_at': recording.info.started_at or None,
            'source': experiment.source, 'condition': recording.info.condition,
            'reference': kind, 'reference_size_m': size, 'mode': mode,
            'kp': gains.get('kp'), 'ki': gains.get('ki'), 'kd': gains.get('kd'),
            'cost_j': experiment.loop.cost_j if experiment.loop is not None else None,
            'peak_voltage_v': float(np.max(np.abs(volts))) if volts.size else None,
            'duration_s': float(t[-1] - t[0]) + (1.0 / recording.info.sample_rate_hz
                                                 if recording.info.sample_rate_hz else 0.0),
            'samples': len(recording),
            'gaps': gaps_of(t, recording.info.sample_rate_hz),
            'path': str(experiment.path)}


def build_index(folder) -> Tuple[List[dict], List[str]]:
    """(rows, problems): a row per experiment under `folder`, and what could not be read
    (path: reason), so that one broken bag does not hide the others."""
    rows, problems = [], []
    for path in find_experiments(folder):
        try:
            rows.append(index_row(load_experiment(path)))
        except (BagError, ConfigError, ValueError, KeyError) as err:
            problems.append(f'{path}: {err}')
    rows.sort(key=lambda r: (r['started_at'] or '', r['path']))
    return rows, problems


def _text(value, column) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    if column in ('kp', 'ki', 'kd'):
        return f'{value:.4g}'
    if column in ('cost_j', 'reference_size_m'):
        return f'{value:.3e}'
    if column in ('peak_voltage_v', 'duration_s'):
        return f'{value:.2f}'
    if column == 'started_at':
        return str(value)[:19]
    return str(value)


def table_text(rows, columns=COLUMNS[:-1]) -> str:
    """The rows as an aligned text table (the path column left out: it is in the files)."""
    cells = [list(columns)] + [[_text(row[c], c) for c in columns] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(columns))]
    return '\n'.join('  '.join(c.ljust(w) for c, w in zip(r, widths)).rstrip()
                     for r in cells) + '\n'


def csv_text(rows) -> str:
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow(['' if row[c] is None else row[c] for c in COLUMNS])
    return out.getvalue()


def write_index(rows, problems, folder) -> Tuple[pathlib.Path, pathlib.Path]:
    folder = pathlib.Path(folder)
    json_path, csv_path = folder / 'index.json', folder / 'index.csv'
    json_path.write_text(json.dumps({'columns': list(COLUMNS), 'experiments': rows,
                                     'unreadable': problems}, indent=1) + '\n')
    csv_path.write_text(csv_text(rows))
    return json_path, csv_path
