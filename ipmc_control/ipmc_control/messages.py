"""Conversions between ipmc_interfaces messages and the pure control types (ROS-facing)."""
from .reference import Reference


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
