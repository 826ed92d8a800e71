"""The state of an IFT session, typed, with its JSON form (pure).

Saved after every completed iteration (atomically: a kill mid-write leaves the previous
file), so a killed supervisor resumes at the iteration it was in. The file is JSON:

    {"version": 2, "settings": {...the TuningSettings...}, "iteration": 2,
     "gains": {"kp":..,"ki":..,"kd":..}, "step_sizes": {...}, "retries": 0,
     "history": [{"iteration": 0, "gains": {...}, "cost_j": .., "gradient": [3],
                  "hessian": [[3]x3], "step": [3], "limit_factor": .., "saturated_fraction": ..,
                  "bags": [normal, gradient], "normal": {LoopRecord as lists}}, ...],
     "final": null | {"gains": {...}, "cost_j": .., "normal": {LoopRecord as lists}},
     "bags": [every experiment's bag in the order run, rejected tries included]}
"""
from dataclasses import asdict, dataclass, field, fields
import json
import os
import pathlib
from typing import List, Optional

from .errors import ConfigError
from .ift import StepSizes
from .loop_record import LoopRecord
from .pid import Gains

STATE_VERSION = 2


@dataclass
class Iteration:
    """A completed iteration: its normal experiment and the Gauss-Newton step taken from it."""

    iteration: int
    gains: Gains                 # of the normal experiment
    cost_j: float                # its J [m^2]
    gradient: List[float]        # dJ/drho (eq. 2.16)
    hessian: List[List[float]]   # R (eq. 2.18)
    step: List[float]            # applied to Kp, Ki, Kd [their units]
    limit_factor: float          # < 1 where the 100% rule shortened the step
    saturated_fraction: float
    bags: List[str]              # normal, gradient
    normal: LoopRecord


@dataclass
class FinalRun:
    """The gains the session ends with and the normal experiment that measured their J."""

    gains: Gains
    cost_j: float
    normal: LoopRecord


@dataclass
class TuningState:
    settings: dict               # JSON form of the TuningSettings it belongs to
    gains: Gains                 # of the next normal experiment
    step_sizes: StepSizes
    iteration: int = 0
    retries: int = 0             # rejections in a row of the last step
    history: List[Iteration] = field(default_factory=list)
    final: Optional[FinalRun] = None
    bags: List[str] = field(default_factory=list)

    @property
    def last_good(self) -> Optional[Iteration]:
        """The last accepted iteration (its gains, J and step), None before the first."""
        return self.history[-1] if self.history else None

    @property
    def done(self) -> bool:
        return self.final is not None

    def to_json(self) -> dict:
        def plain(value):
            if isinstance(value, Gains):
                return asdict(value)
            return value.as_lists() if isinstance(value, LoopRecord) else value
        return {
            'version': STATE_VERSION, 'settings': self.settings, 'iteration': self.iteration,
            'gains': asdict(self.gains), 'step_sizes': asdict(self.step_sizes),
            'retries': self.retries,
            'history': [{f.name: plain(getattr(h, f.name)) for f in fields(Iteration)}
                        for h in self.history],
            'final': None if self.final is None else {
                f.name: plain(getattr(self.final, f.name)) for f in fields(FinalRun)},
            'bags': list(self.bags)}

    @classmethod
    def from_json(cls, d: dict) -> 'TuningState':
        history = [Iteration(**{**h, 'gains': Gains(**h['gains']),
                                'normal': LoopRecord.from_lists(h['normal'])})
                   for h in d['history']]
        final = d['final'] and FinalRun(Gains(**d['final']['gains']), d['final']['cost_j'],
                                        LoopRecord.from_lists(d['final']['normal']))
        return cls(d['settings'], Gains(**d['gains']), StepSizes(**d['step_sizes']),
                   d['iteration'], d['retries'], history, final or None, list(d['bags']))


def save_state(path, state: TuningState):
    """Write atomically: a kill mid-write leaves the previous state, never half a file."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + '.tmp')
    tmp.write_text(json.dumps(state.to_json(), indent=1) + '\n')
    with open(tmp, 'rb') as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load_state(path) -> Optional[TuningState]:
    """The saved state, or None when there is no file."""
    path = pathlib.Path(path)
    if not path.exists():
        return None
    try:
        d = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ConfigError(f'{path}: not a tuning state file ({err})') from None
    if not isinstance(d, dict) or d.get('version') != STATE_VERSION:
        raise ConfigError(f'{path}: not a tuning state file of version {STATE_VERSION}')
    try:
        return TuningState.from_json(d)
    except (KeyError, TypeError) as err:
        raise ConfigError(f'{path}: tuning state file is incomplete ({err!r})') from None
