"""Voltage driver between the command and the IPMC electrodes."""
from dataclasses import dataclass
import math

import numpy as np

from . import kernels
from .circuit import steady_conductivity_constants
from .errors import ConfigError, ModelError


@dataclass(frozen=True)
class VoltageDriver:
    """An ideal voltage source with symmetric output limits [V].

    Commands beyond +/- limit_v are clipped, as a real amplifier's rails would; the result
    reports which samples were clipped.
    """

    limit_v: float = 10.0

    def __post_init__(self):
        if not (isinstance(self.limit_v, (int, float)) and math.isfinite(self.limit_v)
                and self.limit_v > 0):
            raise ConfigError(f"'limit_v' must be in (0, inf) V, got {self.limit_v!r}")

    def apply(self, command_v: np.ndarray):
        """(applied voltage [V], clipped mask)."""
        command_v = np.asarray(command_v, dtype=float)
        if not np.all(np.isfinite(command_v)):
            k = int(np.flatnonzero(~np.isfinite(command_v))[0])
            raise ConfigError(f"'voltage' command must be finite, got {float(command_v[k])!r} "
                              f"at sample {k}")
        applied = np.clip(command_v, -self.limit_v, self.limit_v)
        return applied, applied != command_v


def dead_band(voltage_v, width_v: float, knee_v: float = 0.0):
    """The voltage across the strip behind a dead band of +-width_v [V]: 0 within it, moved
    toward 0 by width_v beyond (a Hammerstein input dead zone: a driver stage that passes
    nothing below its threshold, or an overpotential at the clamp contacts; the J of the
    chapter's rig cannot tell the two apart, docs/chapter-case.md).

    knee_v [V] > 0 rounds the knee at |V| = width_v over about +-knee_v, as a diode's or an
    electrode reaction's onset is: the hyperbola (x + sqrt(x^2 + knee^2)) / 2 of
    x = |V| - width_v, whose asymptotes are the sharp band's two lines, less its value at
    0 V so that 0 V stays 0 V (far beyond the knee the strip then sees |V| - width_v less
    about knee^2 / (4 width_v))."""
    voltage_v = np.asarray(voltage_v, dtype=float)
    x = np.abs(voltage_v) - width_v
    if knee_v == 0.0:
        return np.sign(voltage_v) * np.maximum(x, 0.0)
    at_zero = 0.5 * (math.hypot(width_v, knee_v) - width_v)
    return np.sign(voltage_v) * (0.5 * (x + np.hypot(x, knee_v)) - at_zero)


ITERATIONS = 60            # of the bracketing solve, at most
CURRENT_TOLERANCE = 1e-9   # of the limit: the current at the solved voltage


def current_limited_voltage(command_v: np.ndarray, switch_current, limit_a: float,
                            rail_v: float) -> np.ndarray:
    """The voltage [V] a driver that limits its current to limit_a [A] holds over each
    sample: the command where the current at the switch stays within the limit, else the
    voltage within +-rail_v at which it is +-limit_a. `switch_current(voltage, index)`
    gives the strip's current at the switch of the samples `index` for those voltages.
    It rises with the voltage, so the answer lies between the command and the rail on the
    far side (increasing_root)."""
    command = np.atleast_1d(np.asarray(command_v, dtype=float))
    out = command.copy()
    current = switch_current(command, np.arange(command.size))
    over = np.flatnonzero(np.abs(current) > limit_a)
    if over.size == 0:
        return out
    rising = current[over] > 0
    target = np.where(rising, limit_a, -limit_a)
    out[over] = increasing_root(lambda v: switch_current(v, over) - target,
                                np.where(rising, -rail_v, command[over]),
                                np.where(rising, command[over], rail_v), limit_a)
    return out


def output_resistance_voltage(command_v: np.ndarray, switch_current,
                              resistance_ohm: float) -> np.ndarray:
    """The voltage [V] at the strip over each sample behind a driver's output resistance
    resistance_ohm [ohm] (a sense resistor, an amplifier's output stage): v with
    v = command - R I(v), I the strip's current at the switch to v
    (`switch_current(voltage, index)`, as current_limited_voltage's). v + R I(v) rises
    with v, so v lies between command - R I(command) and the command."""
    command = np.atleast_1d(np.asarray(command_v, dtype=float))
    out = command.copy()
    current = switch_current(command, np.arange(command.size))
    some = np.flatnonzero(current != 0.0)
    if resistance_ohm <= 0.0 or some.size == 0:
        return out
    end = command[some] - resistance_ohm * current[some]
    rising = current[some] > 0
    out[some] = increasing_root(
        lambda v: v + resistance_ohm * switch_current(v, some) - command[some],
        np.where(rising, end, command[some]), np.where(rising, command[some], end), 1.0)
    return out


def increasing_root(f, low: np.ndarray, high: np.ndarray, scale: float) -> np.ndarray:
    """Where the rising function f (vectorised) is 0 in [low, high], f(low) <= 0 <= f(high)
    (an end f cannot cross is taken as the answer): regula falsi with the Illinois step
    (bracketed, superlinear), to CURRENT_TOLERANCE of `scale` [f's unit]."""
    f_low, f_high = np.minimum(f(low), 0.0), np.maximum(f(high), 0.0)
    side = np.zeros(np.shape(low))                   # +1: high moved last, -1: low
    x = high
    for _ in range(ITERATIONS):
        span = f_high - f_low
        x = np.where(span > 0, (low * f_high - high * f_low) / np.where(span > 0, span, 1.0),
                     0.5 * (low + high))
        fx = f(x)
        if np.all(np.abs(fx) <= CURRENT_TOLERANCE * scale):
            break
        up = fx > 0
        # Illinois: when the same end moves twice, halve the other end's f.
        f_low = np.where(up & (side > 0), 0.5 * f_low, f_low)
        f_high = np.where(~up & (side < 0), 0.5 * f_high, f_high)
        high, f_high = np.where(up, x, high), np.where(up, fx, f_high)
        low, f_low = np.where(up, low, x), np.where(up, f_low, fx)
        side = np.where(up, 1.0, -1.0)
    return x


def current_driven_input(plant, voltage_v: np.ndarray, sample_period_s: float,
                         limit_a: float = math.inf, resistance_ohm: float = 0.0,
                         where=None) -> np.ndarray:
    """The voltage [V] held over each sample of a run from rest by a driver whose output
    depends on its current: behind an output resistance resistance_ohm [ohm]
    (output_resistance_voltage), then within a current limit limit_a [A]
    (current_limited_voltage), at the samples `where` (all when None; elsewhere
    `voltage_v` is held as it is).

    The voltage held at a sample depends on the capacitor voltages there, which depend on
    the voltages held before: one compiled pass (kernels.driver_run) solves each sample
    from the capacitor voltages the samples before left, then carries the circuit over the
    sample at the voltage found (the rest of the plant is not needed for that). Raises
    ModelError where a section's eigenvalues at a voltage held are not real."""
    command = np.asarray(voltage_v, dtype=float)
    limited = np.ones(command.size, bool) if where is None else np.zeros(command.size, bool)
    if where is not None:
        limited[np.asarray(where, dtype=int)] = True
    circuit = plant.circuit
    bad, voltage = kernels.driver_run(
        command, limited, np.stack([circuit.clamped.coefficients(), circuit.beam.coefficients()]),
        steady_conductivity_constants(plant.params), float(limit_a), float(resistance_ohm),
        float(plant.rail_v), float(sample_period_s), CURRENT_TOLERANCE, ITERATIONS)
    if bad >= 0:
        raise ModelError(f'electrode section: eigenvalues not real and distinct at '
                         f'|V| = {abs(voltage[bad]):g} V (sample {bad}, current-driven)')
    return voltage
