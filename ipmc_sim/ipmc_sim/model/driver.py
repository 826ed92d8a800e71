"""Voltage driver between the command and the IPMC electrodes."""
from dataclasses import dataclass
import math

import numpy as np

from .errors import ConfigError
from .runs import Runs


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
    far side; found there by regula falsi with the Illinois step (bracketed, superlinear)."""
    command = np.atleast_1d(np.asarray(command_v, dtype=float))
    out = command.copy()
    current = switch_current(command, np.arange(command.size))
    over = np.flatnonzero(np.abs(current) > limit_a)
    if over.size == 0:
        return out
    rising = current[over] > 0
    target = np.where(rising, limit_a, -limit_a)
    # f = I - target: f(low) <= 0 <= f(high).
    low = np.where(rising, -rail_v, command[over])
    high = np.where(rising, command[over], rail_v)
    f_low = switch_current(low, over) - target
    f_high = switch_current(high, over) - target
    f_low, f_high = np.minimum(f_low, 0.0), np.maximum(f_high, 0.0)   # a rail it cannot pass
    side = np.zeros(over.size)                       # +1: high moved last, -1: low
    x = high
    for _ in range(ITERATIONS):
        span = f_high - f_low
        x = np.where(span > 0, (low * f_high - high * f_low) / np.where(span > 0, span, 1.0),
                     0.5 * (low + high))
        f = switch_current(x, over) - target
        if np.all(np.abs(f) <= CURRENT_TOLERANCE * limit_a):
            break
        up = f > 0
        # Illinois: when the same end moves twice, halve the other end's f.
        f_low = np.where(up & (side > 0), 0.5 * f_low, f_low)
        f_high = np.where(~up & (side < 0), 0.5 * f_high, f_high)
        high, f_high = np.where(up, x, high), np.where(up, f, f_high)
        low, f_low = np.where(up, low, x), np.where(up, f_low, f)
        side = np.where(up, 1.0, -1.0)
    out[over] = x
    return out


# The current-limit solve over a run stops when the held voltage has settled to
# LIMIT_TOLERANCE_V: each pass takes a share off what is left (at 100 Hz, a 3 V step of the
# identification sample limited at 0.3 A: 0.33 V at the first pass, 5e-8 V at the eighth; at
# 10 Hz it takes more). The current left unsettled, some 0.2 S times the tolerance, is far
# below a current sensor's 0.2 mA noise and below what the diagnosis's finite differences
# resolve.
LIMIT_PASSES = 40
LIMIT_TOLERANCE_V = 1e-10


def current_limited_input(plant, voltage_v: np.ndarray, sample_period_s: float,
                          limit_a: float, where=None, states=None) -> np.ndarray:
    """The voltage [V] held over each sample of a run from rest by a driver that limits its
    current to limit_a [A] (current_limited_voltage), at the samples `where` (all when
    None; elsewhere `voltage_v` is held as it is). `states` (optional): the circuit's
    capacitor voltages (clamped, beam), each (2, n + 1), of a run with `voltage_v` held,
    to start from.

    The voltage held at a sample depends on the capacitor voltages there, which depend on
    the voltages held before: each pass solves every sample from the capacitor voltages of
    the last circuit run, then runs the circuit again (the rest of the plant is not needed
    for that), until the voltages stop changing: a voltage held lower charges the
    capacitors less, so later samples draw more."""
    command = np.asarray(voltage_v, dtype=float)
    where = np.arange(command.size) if where is None else np.asarray(where)
    h = sample_period_s

    def circuit_states(voltage):
        circuit = plant.circuit.respond(Runs.of(voltage, h), np.zeros(2), np.zeros(2))
        return circuit.clamped.states, circuit.beam.states
    clamped_x, beam_x = states if states is not None else circuit_states(command)
    voltage = command

    def at_switch(v, index):
        k = where[index]
        return plant.circuit.switch_current(v, clamped_x[:, k], beam_x[:, k])
    for _ in range(LIMIT_PASSES):
        new = command.copy()
        new[where] = current_limited_voltage(command[where], at_switch, limit_a, plant.rail_v)
        settled = np.max(np.abs(new - voltage)) <= LIMIT_TOLERANCE_V
        voltage = new
        if settled:
            break
        clamped_x, beam_x = circuit_states(voltage)
    return voltage
