"""The `tune:` section of a parameter file: one IFT session's settings, validated (pure).

    tune:
      ros__parameters:
        target_m: 1.5e-3          # m
        iterations: 5
        kp: 1000.0                # initial gains: V/m, V/(m s), V s/m
        ki: 500.0
        kd: 0.0
        step_size_kp: 1.0         # gamma of eq. 2.17
        step_size_ki: 1.0
        step_size_kd: 0.5
        label: ift_1p5mm
        online_every: 0           # online IFT: every k-th period a gradient experiment
        online_periods: 0

Every key is optional (defaults: the chapter's, TuningSettings); `reference` as in
run_experiment (default: the stair step at target_m).
"""
from dataclasses import dataclass, fields, replace

from .errors import ConfigError
from .experiment_file import reference_from_dict, section
from .ift import StepSizes
from .node_settings import measured_signal
from .pid import Gains
from .tuning import TuningSettings

SECTION = 'tune'
_SETTINGS = ({f.name for f in fields(TuningSettings)}
             - {'initial', 'step_sizes', 'reference', 'signal'})
_KEYS = _SETTINGS | {'kp', 'ki', 'kd', 'step_size_kp', 'step_size_ki', 'step_size_kd',
                     'reference', 'state_file', 'label', 'online_every', 'online_periods'}


@dataclass(frozen=True)
class TuneSpec:
    settings: TuningSettings
    state_file: str = ''
    label: str = ''
    online_every: int = 0       # 0: offline session; k >= 2: online, every k-th period
    online_periods: int = 0


def settings_from_dict(params: dict, signal: str = 'displacement') -> TuningSettings:
    """TuningSettings from flat keys (as in the YAML and the Tune goal), for a loop on
    `signal` (signals.py: the unit of the target, the bound and the gains)."""
    defaults = TuningSettings()
    for name in ('gradient_experiment', 'saturated_samples'):
        if name in params and not isinstance(params[name], str):
            raise ConfigError(f"'{name}' must be a string, got {params[name]!r}")
    if 'reject_cost_increase' in params and not isinstance(params['reject_cost_increase'],
                                                           bool):
        raise ConfigError("'reject_cost_increase' must be true or false")
    if 'iterations' in params and isinstance(params['iterations'], bool):
        raise ConfigError("'iterations' must be an integer in [1, 100]")
    settings = {k: params[k] for k in _SETTINGS if k in params}
    initial = Gains(*(params.get(k, getattr(defaults.initial, k)) for k in ('kp', 'ki', 'kd')))
    steps = StepSizes(*(params.get(f'step_size_{k}', getattr(defaults.step_sizes, k))
                        for k in ('kp', 'ki', 'kd')))
    reference = (reference_from_dict(params['reference']) if params.get('reference')
                 else None)
    return replace(defaults, **settings, initial=initial, step_sizes=steps, reference=reference,
                   signal=signal)


def load_tune(document) -> TuneSpec:
    """The section's session, in the unit of the signal the document's controller
    measures."""
    params = section(document, SECTION, _KEYS)
    for name in ('state_file', 'label'):
        if not isinstance(params.get(name, ''), str):
            raise ConfigError(f"'{name}' must be a string, got {params[name]!r}")
    online = []
    for name in ('online_every', 'online_periods'):
        value = params.get(name, 0)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"'{name}' must be an integer >= 0, got {value!r}")
        online.append(value)
    return TuneSpec(settings_from_dict(params, measured_signal(document)),
                    params.get('state_file', ''),
                    params.get('label', ''), *online)
