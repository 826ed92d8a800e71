"""The safety layer every backend sits behind (pure; time comes in from a steady clock).

- clamp: commands are limited to +/- clamp_v, and clamp_v can never exceed the hard limit
  fixed when the layer is built;
- slew-rate limit: the output moves toward the target by at most slew_rate_v_per_s per second;
- watchdog: with no fresh command for watchdog_s the target becomes 0 V;
- a non-finite command sets the target to 0 V and is reported as a fault;
- `zero()`: 0 V at once, not slewed (deactivate, shutdown, errors).
"""
import math
from typing import Optional

from .errors import ConfigError


def _check(name, value, low, high, unit):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and low < value <= high):
        raise ConfigError(f"'{name}' must be in ({low:g}, {high:g}] {unit}, got {value!r}")
    return float(value)


class SafetyLayer:
    def __init__(self, hard_limit_v: float, clamp_v: float, slew_rate_v_per_s: float,
                 watchdog_s: float):
        self.hard_limit_v = _check('hard_limit_v', hard_limit_v, 0.0, 10.0, 'V')
        self.set_clamp(clamp_v)
        self.slew_rate_v_per_s = _check('slew_rate_v_per_s', slew_rate_v_per_s, 0.0, 1e6, 'V/s')
        self.watchdog_s = _check('watchdog_s', watchdog_s, 0.0, 60.0, 's')
        self.target_v = 0.0
        self.output_v = 0.0
        self.last_command_s: Optional[float] = None
        self.last_output_s: Optional[float] = None
        self.stale = True

    def set_clamp(self, clamp_v: float):
        self.clamp_v = _check('clamp_v', clamp_v, 0.0, self.hard_limit_v, 'V (hard limit)')

    def command(self, voltage_v: float, now_s: float) -> Optional[str]:
        """Take a new command; returns a fault description, or None."""
        self.last_command_s = now_s
        if not math.isfinite(voltage_v):
            self.target_v = 0.0
            return f'non-finite voltage command {voltage_v!r}: 0 V'
        self.target_v = min(max(voltage_v, -self.clamp_v), self.clamp_v)
        return None

    def output(self, now_s: float) -> float:
        """The voltage to apply at now_s [s, steady clock]."""
        self.stale = self.last_command_s is None or now_s - self.last_command_s > self.watchdog_s
        target = 0.0 if self.stale else self.target_v
        dt = 0.0 if self.last_output_s is None else max(0.0, now_s - self.last_output_s)
        step = self.slew_rate_v_per_s * dt
        self.output_v = min(max(target, self.output_v - step), self.output_v + step)
        self.last_output_s = now_s
        return self.output_v

    def zero(self):
        """0 V now, and forget the last command (the watchdog must see a fresh one)."""
        self.target_v = self.output_v = 0.0
        self.last_command_s = None
