"""Output folders of `tune` (an IFT session) and `sweep`, read back for analysis (pure).

A session folder holds tuning.json (gains and J per iteration) and the state file it names
(which bag was the normal experiment of which iteration); a sweep folder holds sweep.json
(the tuned gains per target) and schedule.yaml (the fitted schedule's cut-off). Paths
recorded inside are absolute; a folder moved elsewhere is still read, by looking for each
bag under the folder's bags/.
"""
from dataclasses import dataclass
import json
import pathlib
from typing import List

import yaml

from ipmc_common.errors import ConfigError

from .loop_record import LoopRecord
from .pid import Gains
from .recorded_loops import read_loop_record
from .schedule import ScheduleFit, fit_log_schedule
from .signals import SIGNALS, signal_named


def is_tuning_session(folder) -> bool:
    return (pathlib.Path(folder) / 'tuning.json').is_file()


def is_sweep(folder) -> bool:
    return (pathlib.Path(folder) / 'sweep.json').is_file()


def _json(path: pathlib.Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise ConfigError(f"cannot read '{path}': {err}") from err


def _bag(folder: pathlib.Path, recorded: str) -> pathlib.Path:
    path = pathlib.Path(recorded)
    if path.exists():
        return path
    moved = folder / 'bags' / path.name
    if moved.exists():
        return moved
    raise ConfigError(f"bag '{recorded}' of '{folder}' is gone (not under {folder / 'bags'})")


@dataclass(frozen=True)
class TuningSession:
    folder: pathlib.Path
    rows: List[dict]               # iteration, kp, ki, kd, cost_j (tuning.json), bag
    normal_runs: List[LoopRecord]  # the normal experiment of each row, from its bag
    improvement_percent: float
    signal: str = 'displacement'   # the loop's measured_signal (signals.py)

    @property
    def unit(self) -> str:         # of the target and J: m, or rad on a joint
        return SIGNALS[self.signal].unit


def _signal_of(document: dict) -> str:
    """The measured_signal a tune or sweep wrote (files before it: the laser's)."""
    name = document.get('measured_signal', 'displacement')
    signal_named(name)
    return name


def load_tuning_session(folder) -> TuningSession:
    folder = pathlib.Path(folder)
    result = _json(folder / 'tuning.json')
    state_path = pathlib.Path(result.get('state_file', ''))
    if not state_path.is_file():
        state_path = folder / 'ift_state' / state_path.name
    state = _json(state_path)
    bags = [h['bags'][0] for h in state.get('history', [])]
    if state.get('final'):
        bags.append(state['final']['normal']['bag_path'])
    costs = result['cost_j']
    if len(bags) != len(costs):
        raise ConfigError(f"'{folder}': tuning.json has {len(costs)} iterations, its state "
                          f'file {len(bags)} normal experiments')
    rows = [{'iteration': i, 'kp': result['kp'][i], 'ki': result['ki'][i],
             'kd': result['kd'][i], 'cost_j': costs[i], 'bag': str(_bag(folder, b))}
            for i, b in enumerate(bags)]
    runs = [read_loop_record(row['bag']) for row in rows]
    return TuningSession(folder, rows, runs, float(result.get('improvement_percent', 0.0)),
                         _signal_of(result))


@dataclass(frozen=True)
class SweepFolder:
    folder: pathlib.Path
    rows: List[dict]               # target_m, kp, ki, kd, cost_j_initial, cost_j_final, ...
    fit: ScheduleFit
    signal: str = 'displacement'   # the loop's measured_signal (signals.py)

    @property
    def unit(self) -> str:         # of the targets: m, or rad on a joint
        return SIGNALS[self.signal].unit


def load_sweep_folder(folder) -> SweepFolder:
    folder = pathlib.Path(folder)
    document = _json(folder / 'sweep.json')
    rows = document['rows']
    try:
        params = yaml.safe_load((folder / 'schedule.yaml').read_text())
        cutoff = float(params['controller']['ros__parameters']['schedule_cutoff_m'])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as err:
        raise ConfigError(f"'{folder / 'schedule.yaml'}' has no schedule_cutoff_m: {err}") \
            from err
    targets = [row['target_m'] for row in rows]
    gains = [Gains(row['kp'], row['ki'], row['kd']) for row in rows]
    try:
        fit = fit_log_schedule(targets, gains, cutoff,
                               document.get('schedule_fit', 'least_squares'))
    except ValueError as err:
        raise ConfigError(f"'{folder}': {err}") from err
    return SweepFolder(folder, rows, fit,
                       _signal_of(document))
