"""Conversions between ipmc_interfaces messages and the pure control types. Messages come
in and go out as arguments (duck-typed), so this module imports no ROS itself."""
from .loop_record import LoopRecord
from .reference import Reference
from .tuning_file import TuneSpec, settings_from_dict


def reference_from_msg(spec) -> Reference:
    """ReferenceSpec -> Reference; raises ConfigError naming the bad field."""
    return Reference(spec.kind, spec.amplitude_m, spec.hold_s, spec.frequency_hz,
                     tuple(spec.levels_m))


def reference_to_msg(reference: Reference, spec):
    spec.kind = reference.kind
    spec.amplitude_m = float(reference.amplitude_m)
    spec.hold_s = float(reference.hold_s)
    spec.frequency_hz = float(reference.frequency_hz)
    spec.levels_m = [float(v) for v in reference.levels_m]
    return spec


_TUNE_FIELDS = ('target_m', 'duration_s', 'sample_rate_hz', 'iterations', 'max_change',
                'gradient_experiment', 'perturbation', 'saturated_samples', 'error_bound_m',
                'max_saturated_fraction', 'reject_cost_increase', 'effort_weight')


def tune_goal_from_spec(spec, goal):
    """Fill a Tune.Goal from a tuning_file.TuneSpec."""
    s = spec.settings
    for name in _TUNE_FIELDS:
        setattr(goal, name, getattr(s, name))
    for k in ('kp', 'ki', 'kd'):
        setattr(goal, k, float(getattr(s.initial, k)))
        setattr(goal, f'step_size_{k}', float(getattr(s.step_sizes, k)))
    if s.reference is not None:
        reference_to_msg(s.reference, goal.reference)
    goal.state_file, goal.label = spec.state_file, spec.label
    goal.online_every, goal.online_periods = spec.online_every, spec.online_periods
    return goal


def tune_spec_from_goal(goal, signal: str = 'displacement'):
    """Tune.Goal -> TuneSpec for a loop on `signal` (the controller's measured_signal: the
    goal's unit); raises ConfigError naming the bad field."""
    params = {name: getattr(goal, name) for name in _TUNE_FIELDS}
    params['iterations'] = int(goal.iterations)
    for k in ('kp', 'ki', 'kd'):
        params[k] = getattr(goal, k)
        params[f'step_size_{k}'] = getattr(goal, f'step_size_{k}')
    if goal.reference.kind:
        params['reference'] = reference_from_msg(goal.reference).as_dict()
    return TuneSpec(settings_from_dict(params, signal), goal.state_file, goal.label,
                    int(goal.online_every), int(goal.online_periods))


def record_to_msg(record: LoopRecord, msg):
    """Fill an ExperimentSamples message from a LoopRecord."""
    msg.time_s = record.time_s.tolist()
    msg.reference_m = record.reference_m.tolist()
    msg.measurement_m = record.measurement_m.tolist()
    msg.output_v = record.output_v.tolist()
    msg.saturated = record.saturated.tolist()
    return msg


def record_from_msg(msg, bag_path: str = '') -> LoopRecord:
    """ExperimentSamples -> LoopRecord (bag_path: where the experiment is kept)."""
    return LoopRecord(list(msg.time_s), list(msg.reference_m), list(msg.measurement_m),
                      list(msg.output_v), list(msg.saturated), bag_path)
