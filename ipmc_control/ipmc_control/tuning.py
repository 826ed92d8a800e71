"""An IFT tuning session (chapter section 2.4.4): experiments in, gains out, pure.

`Tuner` decides which experiment comes next and what follows from its data; whoever runs
the experiments (the ift_supervisor node through the node graph, or an in-process loop in
tests and studies) passes in a function `run(request) -> Outcome`. The session state is a
plain dict saved after every completed iteration, so a killed supervisor resumes there.

Per iteration i (gains rho_i):
  normal experiment (reference r)  -> J_i, e~ = y1 - r; checked for instability;
  gradient experiment              -> y2;  rho_{i+1} from ift.gauss_newton_step.
After the last iteration one more normal experiment measures the final J (Table 2.3).
An unstable normal experiment (|e~| beyond the bound, or the output saturated most of the
time), or one whose J rose, is not used: the last good gains come back, their step is
halved and tried again, at most max_retries times in a row; then the last good gains are
the result.
"""
from dataclasses import asdict, dataclass, field
import json
import os
import pathlib
from typing import Callable, List, Optional

import numpy as np

from ipmc_common.checks import check_range

from .errors import ConfigError
from .ift import IftError, StepSizes, gauss_newton_step
from .pid import Gains, PidConfig
from .reference import Reference

GRADIENT_EXPERIMENTS = ('standard', 'perturbation')
SATURATED_SAMPLES = ('use', 'exclude')
STATE_VERSION = 1


@dataclass(frozen=True)
class TuningSettings:
    """What a user sets for one tuning run (units in the names)."""

    target_m: float = 1e-3
    iterations: int = 5
    initial: Gains = Gains(1000.0, 500.0, 0.0)
    step_sizes: StepSizes = StepSizes()
    max_change: float = 1.0              # the chapter's 100% rule
    duration_s: float = 60.0
    sample_rate_hz: float = 10.0
    reference: Optional[Reference] = None   # None: the chapter's stair step at target_m
    # 'standard': reference r - y1 (chapter); 'perturbation': r + delta (r - y1), y2 taken
    # as (y2' - y1) / delta, the loop linearised along the normal run (docs/ift-note.md).
    gradient_experiment: str = 'standard'
    perturbation: float = 0.1
    saturated_samples: str = 'use'       # or 'exclude' from the gradient and R
    error_bound_m: float = 0.0           # 0: 3 x target (at least 1 mm)
    max_saturated_fraction: float = 0.5
    # Not in the chapter: a step that raises J is also taken back (halved and retried), so
    # the J history only falls (saturation and noise can make a Gauss-Newton step overshoot).
    reject_cost_increase: bool = True
    max_retries: int = 3

    def __post_init__(self):
        check_range('target_m', self.target_m, 0.0, 0.05, 'm', low_open=True)
        if not (isinstance(self.iterations, int) and 1 <= self.iterations <= 100):
            raise ConfigError(f"'iterations' must be an integer in [1, 100], "
                              f"got {self.iterations!r}")
        check_range('max_change', self.max_change, 0.0, 10.0, '', low_open=True)
        check_range('duration_s', self.duration_s, 0.0, 86400.0, 's', low_open=True)
        check_range('sample_rate_hz', self.sample_rate_hz, 1.0, 1000.0, 'Hz')
        check_range('perturbation', self.perturbation, 0.0, 1.0, '', low_open=True)
        check_range('error_bound_m', self.error_bound_m, 0.0, 0.05, 'm')
        check_range('max_saturated_fraction', self.max_saturated_fraction, 0.0, 1.0, '',
                    low_open=True)
        for name, allowed in (('gradient_experiment', GRADIENT_EXPERIMENTS),
                              ('saturated_samples', SATURATED_SAMPLES)):
            if getattr(self, name) not in allowed:
                raise ConfigError(f"'{name}' must be one of {', '.join(allowed)}, "
                                  f"got {getattr(self, name)!r}")

    @property
    def samples(self) -> int:
        return int(round(self.duration_s * self.sample_rate_hz))

    @property
    def normal_reference(self) -> Reference:
        return self.reference or Reference('stairs', self.target_m, self.duration_s / 4.0)

    @property
    def bound_m(self) -> float:
        return self.error_bound_m or max(3.0 * self.target_m, 1e-3)


@dataclass(frozen=True)
class Request:
    """One experiment to run: reference, gains, and what it is for."""

    kind: str              # 'normal', 'gradient' or 'final'
    iteration: int
    reference: Reference
    gains: Gains
    label: str


@dataclass(frozen=True)
class Outcome:
    """What came back: the samples the controller saw, and where they are kept."""

    reference_m: np.ndarray
    measurement_m: np.ndarray
    saturated: np.ndarray
    bag_path: str = ''


@dataclass
class Event:
    """Progress for the user after each experiment."""

    iteration: int
    phase: str
    gains: Gains
    cost_j: float = float('nan')
    gradient: List[float] = field(default_factory=list)
    message: str = ''


class TuningStopped(Exception):
    """The session cannot go on (initial gains unstable, too many retries, IFT refused)."""


def _gains(d) -> Gains:
    return Gains(d['kp'], d['ki'], d['kd'])


class Tuner:
    def __init__(self, settings: TuningSettings, config: PidConfig, state: dict = None):
        if abs(config.period_s * settings.sample_rate_hz - 1.0) > 1e-9:
            raise ConfigError(f"the controller's period {config.period_s:g} s does not match "
                              f"'sample_rate_hz' {settings.sample_rate_hz:g} Hz")
        self.settings, self.config = settings, config
        self.state = state or {
            'version': STATE_VERSION, 'settings': _settings_dict(settings),
            'iteration': 0, 'gains': asdict(settings.initial),
            'step_sizes': asdict(settings.step_sizes), 'last_good': None,
            'history': [], 'final': None}
        if self.state.get('settings') != _settings_dict(settings):
            raise ConfigError('the saved tuning state belongs to other settings '
                              '(target, gains, steps...); remove it or use another state file')

    @property
    def done(self) -> bool:
        return self.state['final'] is not None

    def run(self, run: Callable[[Request], Outcome], save: Callable[[dict], None] = None,
            report: Callable[[Event], None] = None) -> dict:
        """Go on from the present state until the final J is measured; returns the state."""
        s, report = self.settings, report or (lambda event: None)
        while not self.done:
            i, gains = self.state['iteration'], _gains(self.state['gains'])
            final = i >= s.iterations
            normal = run(Request('final' if final else 'normal', i, s.normal_reference, gains,
                                 f'ift_i{i}_{"final" if final else "normal"}'))
            error = normal.measurement_m - normal.reference_m
            cost = 0.5 * float(np.mean(error ** 2))
            why = self._unstable(normal, error) or self._worse(cost)
            if why and self._retreat(why):
                report(Event(i, 'rejected', _gains(self.state['gains']), cost, message=(
                    f'{why}: back to the last good gains plus a halved step '
                    f'(retry {self.state["retries"]})')))
                continue
            if why:
                # No smaller step helped: the last good gains are the result.
                last = self.state['last_good']
                self.state['gains'] = last['gains']
                self.state['final'] = {'gains': last['gains'], 'cost_j': last['cost_j'],
                                       'bag_path': last['bag_path']}
                report(Event(i, 'final', _gains(last['gains']), last['cost_j'], message=(
                    f'{why}, after {self.settings.max_retries} halved steps: '
                    'kept the last good gains')))
                break
            if final:
                self.state['final'] = {'gains': asdict(gains), 'cost_j': cost,
                                       'bag_path': normal.bag_path}
                report(Event(i, 'final', gains, cost, message='final J measured'))
                break
            report(Event(i, 'normal', gains, cost))
            gradient_bag, y2 = self._gradient(run, i, gains, normal, error)
            use = ~normal.saturated if s.saturated_samples == 'exclude' else None
            try:
                step = gauss_newton_step(gains, self.config, error, y2,
                                         StepSizes(**self.state['step_sizes']),
                                         s.max_change, use)
            except IftError as err:
                raise TuningStopped(f'iteration {i}: {err}') from err
            self.state['history'].append({
                'iteration': i, 'gains': asdict(gains), 'cost_j': cost,
                'gradient': step.gradient.tolist(), 'hessian': step.hessian.tolist(),
                'step': step.step.tolist(), 'limit_factor': step.limit_factor,
                'saturated_fraction': float(np.mean(normal.saturated)),
                'bags': [normal.bag_path, gradient_bag]})
            self.state['last_good'] = {'gains': asdict(gains), 'step': step.step.tolist(),
                                       'cost_j': cost, 'bag_path': normal.bag_path}
            self.state['gains'] = asdict(step.gains)
            self.state['iteration'] = i + 1
            self.state['retries'] = 0
            report(Event(i, 'gradient', step.gains, cost, step.gradient.tolist(),
                         f'step scaled by {step.limit_factor:.3g} (100% rule)'
                         if step.limit_factor < 1.0 else ''))
            if save:
                save(self.state)
        if save:
            save(self.state)
        return self.state

    def _gradient(self, run, i, gains, normal: Outcome, error):
        """Run the gradient experiment; returns (its bag, y2)."""
        s = self.settings
        if s.gradient_experiment == 'standard':
            levels = -error
        else:
            levels = normal.reference_m - s.perturbation * error
        reference = Reference('levels', hold_s=1.0 / s.sample_rate_hz, levels_m=tuple(levels))
        out = run(Request('gradient', i, reference, gains, f'ift_i{i}_gradient'))
        y2 = out.measurement_m
        if s.gradient_experiment == 'perturbation':
            y2 = (y2 - normal.measurement_m) / s.perturbation
        return out.bag_path, y2

    def _unstable(self, normal: Outcome, error) -> str:
        s = self.settings
        worst = float(np.max(np.abs(error))) if np.all(np.isfinite(error)) else float('inf')
        if worst > s.bound_m:
            return f'|error| reached {worst * 1e3:.3g} mm (bound {s.bound_m * 1e3:.3g} mm)'
        saturated = float(np.mean(normal.saturated))
        if saturated > s.max_saturated_fraction:
            return (f'output saturated {saturated:.0%} of the time '
                    f'(bound {s.max_saturated_fraction:.0%})')
        return ''

    def _worse(self, cost: float) -> str:
        last = self.state['last_good']
        if self.settings.reject_cost_increase and last is not None and cost > last['cost_j']:
            return f'J rose to {cost:.4g} m^2 from {last["cost_j"]:.4g} m^2'
        return ''

    def _retreat(self, why: str) -> bool:
        """Back to the last good gains plus a halved step; False when the retries are used
        up. Unstable initial gains end the session."""
        last = self.state['last_good']
        if last is None:
            raise TuningStopped(f'the initial gains are unstable: {why}')
        retries = self.state.get('retries', 0) + 1
        if retries > self.settings.max_retries:
            return False
        self.state['retries'] = retries
        step = 0.5 ** retries * np.array(last['step'])
        rho = np.array([last['gains'][k] for k in ('kp', 'ki', 'kd')])
        self.state['gains'] = asdict(Gains(*np.maximum(rho + step, 0.0)))
        self.state['step_sizes'] = asdict(StepSizes(**self.state['step_sizes']).scaled(0.5))
        return True

    def table_row(self) -> dict:
        """Table 2.3's columns for this target (after the session is done)."""
        if not self.done:
            raise TuningStopped('the session has not measured its final J yet')
        initial = self.state['history'][0]['cost_j']
        final = self.state['final']
        return {'target_m': self.settings.target_m, **final['gains'],
                'cost_j_initial': initial, 'cost_j_final': final['cost_j'],
                'improvement_percent': 100.0 * (1.0 - final['cost_j'] / initial)}


def _settings_dict(settings: TuningSettings) -> dict:
    d = asdict(settings)
    d['reference'] = settings.normal_reference.as_dict()
    return json.loads(json.dumps(d))     # plain JSON types, as it comes back from the file


def save_state(path, state: dict):
    """Write atomically: a kill mid-write leaves the previous state, never half a file."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + '.tmp')
    tmp.write_text(json.dumps(state, indent=1) + '\n')
    with open(tmp, 'rb') as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load_state(path) -> Optional[dict]:
    path = pathlib.Path(path)
    if not path.exists():
        return None
    try:
        state = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ConfigError(f'{path}: not a tuning state file ({err})') from None
    if not isinstance(state, dict) or state.get('version') != STATE_VERSION:
        raise ConfigError(f'{path}: not a tuning state file of version {STATE_VERSION}')
    return state
