"""The `run_experiment:` section of an experiment parameter file, validated (pure).

    run_experiment:
      ros__parameters:
        reference: {kind: stairs, amplitude_m: 1.0e-3, hold_s: 15.0}
        duration_s: 60.0
        sample_rate_hz: 10.0
        mode: pid            # or gain_scheduled
        kp: 1000.0           # V/m
        ki: 500.0            # V/(m s)
        kd: 0.0              # V s/m
        label: pid_stairs_1mm
"""
from dataclasses import dataclass

from ipmc_common.checks import check_range
from ipmc_common.parameter_files import section

from .errors import ConfigError
from .node_settings import measured_signal
from .pid import GAIN_LIMIT
from .reference import Reference
from .signals import SIGNALS, check_reference, gain_units

SECTION = 'run_experiment'
_KEYS = {'reference', 'duration_s', 'sample_rate_hz', 'mode', 'kp', 'ki', 'kd', 'label'}
_REFERENCE_KEYS = {'kind', 'amplitude_m', 'hold_s', 'frequency_hz', 'levels_m'}


@dataclass(frozen=True)
class GoalSpec:
    reference: Reference
    duration_s: float
    sample_rate_hz: float
    mode: str
    kp: float
    ki: float
    kd: float
    label: str


def section_with_named_entries(document, name: str, list_key: str, keys, entry: str):
    """A section whose `list_key` lists names that are keys of the same section, each with
    a mapping of its own (rcl parameter files allow no list of mappings). Returns the
    checked mapping and the names."""
    head = document.get(name) if isinstance(document, dict) else None
    params = head.get('ros__parameters') if isinstance(head, dict) else None
    names = params.get(list_key) if isinstance(params, dict) else None
    if not (isinstance(names, list) and names and all(isinstance(n, str) for n in names)):
        raise ConfigError(f"'{name}.{list_key}' must be a non-empty list of names, each "
                          f'with its own mapping of {entry}')
    return section(document, name, set(keys) | {list_key} | set(names)), names


def reference_from_dict(ref) -> Reference:
    if not isinstance(ref, dict):
        raise ConfigError("'reference' must be a mapping with 'kind' and its fields")
    unknown = sorted(set(ref) - _REFERENCE_KEYS)
    if unknown:
        raise ConfigError(f"unknown key(s) in 'reference': {', '.join(unknown)} "
                          f"(accepted: {', '.join(sorted(_REFERENCE_KEYS))})")
    return Reference(ref.get('kind', ''), ref.get('amplitude_m', 0.0),
                     ref.get('hold_s', 15.0), ref.get('frequency_hz', 0.0),
                     tuple(ref.get('levels_m', ())))


def load_goal(document) -> GoalSpec:
    """The section's goal; the reference and the gains in the unit of the signal the
    document's controller measures (signals.py)."""
    params = section(document, SECTION, _KEYS)
    signal = measured_signal(document)
    reference = check_reference(reference_from_dict(params.get('reference')), signal)
    units = gain_units(SIGNALS[signal].unit)
    mode = params.get('mode', 'pid')
    if mode not in ('pid', 'gain_scheduled'):
        raise ConfigError(f"'mode' must be pid or gain_scheduled, got {mode!r}")
    label = params.get('label', '')
    if not isinstance(label, str):
        raise ConfigError(f"'label' must be a string, got {label!r}")
    return GoalSpec(
        reference,
        check_range('duration_s', params.get('duration_s', 60.0), 0.0, 86400.0, 's',
                    low_open=True),
        check_range('sample_rate_hz', params.get('sample_rate_hz', 10.0), 1.0, 1000.0, 'Hz'),
        mode,
        *(check_range(k, params.get(k, default), 0.0, GAIN_LIMIT, units[k])
          for k, default in (('kp', 1000.0), ('ki', 500.0), ('kd', 0.0))),
        label)
