"""An IFT tuning session (chapter section 2.4.4): experiments in, gains out, pure.

`Tuner` decides which experiment comes next and what follows from its data; whoever runs
the experiments (the ift_supervisor node through the node graph, or an in-process loop in
tests and studies) passes in a function `run(request) -> LoopRecord`. The session state
(tuning_state.TuningState) is saved after every completed iteration, so a killed supervisor
resumes there.

Per iteration i (gains rho_i):
  normal experiment (reference r)  -> J_i, e = r - y1; checked (acceptance.py);
  gradient experiment (reference e) -> y2;  rho_{i+1} from ift.gauss_newton_step.
After the last iteration one more normal experiment measures the final J (Table 2.3).
A normal experiment that is unusable (unstable, or its J rose) takes the step back by the
rule acceptance.py shares with online IFT; once its retries are used up, the last good
gains are the result.
"""
from dataclasses import asdict, dataclass, field
import json
from typing import Callable, List, Optional

from ipmc_common.checks import check_range

from .acceptance import TuningStopped, retry, why_unusable
from .cost import tracking_cost
from .errors import ConfigError
from .ift import IftError, StepSizes, gauss_newton_step
from .loop_record import LoopRecord
from .pid import Gains, PidConfig
from .reference import Reference
from .signals import SIGNALS, check_reference, check_within, signal_named
from .tuning_state import FinalRun, Iteration, TuningState

__all__ = ['TuningSettings', 'Request', 'Event', 'Tuner', 'TuningStopped']

GRADIENT_EXPERIMENTS = ('standard', 'perturbation')
SATURATED_SAMPLES = ('use', 'exclude')


@dataclass(frozen=True)
class TuningSettings:
    """What a user sets for one tuning run (units in the names; on a joint's angle the
    target, the bound and the gains are per radian, signals.py)."""

    target_m: float = 1e-3
    iterations: int = 5
    initial: Gains = Gains(1000.0, 500.0, 0.0)
    step_sizes: StepSizes = StepSizes()
    max_change: float = 1.0              # the chapter's 100% rule
    duration_s: float = 60.0
    sample_rate_hz: float = 10.0
    reference: Optional[Reference] = None   # None: the chapter's stair step at target_m
    # 'standard': reference e = r - y1 (chapter); 'perturbation': r + delta e, y2 taken as
    # (y2' - y1) / delta, the loop linearised along the normal run (docs/ift-note.md).
    gradient_experiment: str = 'standard'
    perturbation: float = 0.1
    saturated_samples: str = 'use'       # or 'exclude' from the gradient and R
    error_bound_m: float = 0.0           # 0: 3 x target (at least 1 mm, or 1 mrad)
    max_saturated_fraction: float = 0.5
    # Not in the chapter: a step that raises J is also taken back (halved and retried), so
    # the J history only falls (saturation and noise can make a Gauss-Newton step overshoot).
    reject_cost_increase: bool = True
    max_retries: int = 3
    # Not in the chapter: lambda [m^2/V^2] of Hjalmarsson's J = 1/(2N) sum(e^2 + lambda u^2),
    # which makes a chattering voltage cost; 0 (default): the chapter's eq. 2.15.
    effort_weight: float = 0.0
    # What the loop controls (the controller's measured_signal, not a key of the tune:
    # section: the loaders and the supervisor take it from the controller).
    signal: str = 'displacement'

    def __post_init__(self):
        signal_named(self.signal)
        if not self.target_m > 0.0:
            raise ConfigError(f"'target_m' must be > 0 {self.unit}, got {self.target_m!r}")
        check_within('target_m', self.target_m, self.signal)
        if not (isinstance(self.iterations, int) and 1 <= self.iterations <= 100):
            raise ConfigError(f"'iterations' must be an integer in [1, 100], "
                              f"got {self.iterations!r}")
        check_range('max_change', self.max_change, 0.0, 10.0, '', low_open=True)
        check_range('duration_s', self.duration_s, 0.0, 86400.0, 's', low_open=True)
        check_range('sample_rate_hz', self.sample_rate_hz, 1.0, 1000.0, 'Hz')
        check_range('perturbation', self.perturbation, 0.0, 1.0, '', low_open=True)
        if self.error_bound_m < 0.0:
            raise ConfigError(f"'error_bound_m' must be >= 0 {self.unit}, got "
                              f'{self.error_bound_m!r}')
        check_within('error_bound_m', self.error_bound_m, self.signal)
        if self.reference is not None:
            check_reference(self.reference, self.signal)
        check_range('effort_weight', self.effort_weight, 0.0, 1e-3, 'm^2/V^2')
        check_range('max_saturated_fraction', self.max_saturated_fraction, 0.0, 1.0, '',
                    low_open=True)
        for name, allowed in (('gradient_experiment', GRADIENT_EXPERIMENTS),
                              ('saturated_samples', SATURATED_SAMPLES)):
            if getattr(self, name) not in allowed:
                raise ConfigError(f"'{name}' must be one of {', '.join(allowed)}, "
                                  f"got {getattr(self, name)!r}")

    @property
    def unit(self) -> str:
        """Of the target, the error and the bound: m, or rad (J in its square)."""
        return SIGNALS[self.signal].unit

    @property
    def samples(self) -> int:
        return int(round(self.duration_s * self.sample_rate_hz))

    def criterion(self, record: LoopRecord) -> float:
        """What the session minimises over one experiment: J of eq. 2.15, plus
        lambda/(2N) sum u^2 with an effort weight [m^2]."""
        if not self.effort_weight:
            return record.cost_j
        return record.cost_j + self.effort_weight * tracking_cost(record.output_v)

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


@dataclass
class Event:
    """Progress for the user after each experiment."""

    iteration: int
    phase: str             # 'normal', 'gradient', 'rejected' or 'final'
    gains: Gains           # for the next experiment
    cost_j: float = float('nan')
    gradient: List[float] = field(default_factory=list)
    message: str = ''


def settings_json(settings: TuningSettings) -> dict:
    """The settings as plain JSON types, as they come back from a state file."""
    d = asdict(settings)
    d['reference'] = settings.normal_reference.as_dict()
    return json.loads(json.dumps(d))


def tracking_costs(first: LoopRecord, final: LoopRecord) -> dict:
    """eq. 2.15's J [m^2] of a session's first and final normal experiments: what the
    chapter's Table 2.3 reports, the criterion itself when there is no effort weight."""
    return {'tracking_cost_j_initial': first.cost_j, 'tracking_cost_j_final': final.cost_j}


class Tuner:
    def __init__(self, settings: TuningSettings, config: PidConfig,
                 state: Optional[TuningState] = None):
        if abs(config.period_s * settings.sample_rate_hz - 1.0) > 1e-9:
            raise ConfigError(f"the controller's period {config.period_s:g} s does not match "
                              f"'sample_rate_hz' {settings.sample_rate_hz:g} Hz")
        self.settings, self.config = settings, config
        self.state = state or TuningState(settings_json(settings), settings.initial,
                                          settings.step_sizes)
        if self.state.settings != settings_json(settings):
            raise ConfigError('the saved tuning state belongs to other settings '
                              '(target, gains, steps...); remove it or use another state file')

    @property
    def done(self) -> bool:
        return self.state.done

    def run(self, run: Callable[[Request], LoopRecord],
            save: Callable[[TuningState], None] = None,
            report: Callable[[Event], None] = None) -> TuningState:
        """Go on from the present state until the final J is measured; returns the state."""
        s, st = self.settings, self.state
        save, report = save or (lambda state: None), report or (lambda event: None)
        while not st.done:
            i, gains = st.iteration, st.gains
            final = i >= s.iterations
            normal = self._run(run, Request('final' if final else 'normal', i,
                                            s.normal_reference, gains,
                                            f'ift_i{i}_{"final" if final else "normal"}'))
            cost, last = s.criterion(normal), st.last_good
            why = why_unusable(s, normal, last.cost_j if last else None)
            if why:
                if last is None:
                    raise TuningStopped(f'the initial gains are unstable: {why}')
                st.retries += 1
                again = retry(last.gains, last.step, st.retries, st.step_sizes, s.max_retries)
                if again:
                    st.gains, st.step_sizes = again
                    report(Event(i, 'rejected', st.gains, cost, message=(
                        f'{why}: back to the last good gains plus a halved step '
                        f'(retry {st.retries})')))
                    continue
                # No smaller step helped: the last good gains are the result.
                st.gains = last.gains
                st.final = FinalRun(last.gains, last.cost_j, last.normal)
                report(Event(i, 'final', last.gains, last.cost_j, message=(
                    f'{why}, after {s.max_retries} halved steps: kept the last good gains')))
                break
            if final:
                st.final = FinalRun(gains, cost, normal)
                report(Event(i, 'final', gains, cost, message='final J measured'))
                break
            report(Event(i, 'normal', gains, cost))
            gradient, u_gradient = self._gradient(run, i, gains, normal)
            use = ~normal.saturated if s.saturated_samples == 'exclude' else None
            try:
                step = gauss_newton_step(gains, self.config, normal.error_m, gradient,
                                         st.step_sizes, s.max_change, use, s.effort_weight,
                                         normal.output_v, u_gradient)
            except IftError as err:
                raise TuningStopped(f'iteration {i}: {err}') from err
            st.history.append(Iteration(
                i, gains, cost, step.gradient.tolist(), step.hessian.tolist(),
                step.step.tolist(), step.limit_factor, normal.saturated_fraction,
                [normal.bag_path, st.bags[-1]], normal))
            st.gains, st.iteration, st.retries = step.gains, i + 1, 0
            report(Event(i, 'gradient', step.gains, cost, step.gradient.tolist(),
                         f'step scaled by {step.limit_factor:.3g} (100% rule)'
                         if step.limit_factor < 1.0 else ''))
            save(st)
        save(st)
        return st

    def _run(self, run, request: Request) -> LoopRecord:
        record = run(request)
        self.state.bags.append(record.bag_path)
        return record

    def _gradient(self, run, i, gains, normal: LoopRecord):
        """Run the gradient experiment; returns y2 (eq. 2.20's T (r - y1)) and its voltage
        u2 (what the effort weight's gradient needs)."""
        s, e = self.settings, normal.error_m
        if s.gradient_experiment == 'standard':
            levels = e
        else:
            levels = normal.reference_m + s.perturbation * e
        reference = Reference('levels', hold_s=1.0 / s.sample_rate_hz, levels_m=tuple(levels))
        out = self._run(run, Request('gradient', i, reference, gains, f'ift_i{i}_gradient'))
        if s.gradient_experiment == 'perturbation':
            return ((out.measurement_m - normal.measurement_m) / s.perturbation,
                    (out.output_v - normal.output_v) / s.perturbation)
        return out.measurement_m, out.output_v

    def table_row(self) -> dict:
        """Table 2.3's columns for this target (after the session is done)."""
        if not self.done:
            raise TuningStopped('the session has not measured its final J yet')
        first, final = self.state.history[0], self.state.final
        return {'target_m': self.settings.target_m, **asdict(final.gains),
                'cost_j_initial': first.cost_j, 'cost_j_final': final.cost_j,
                'improvement_percent': 100.0 * (1.0 - final.cost_j / first.cost_j),
                **tracking_costs(first.normal, final.normal)}
