"""Discrete PID controller for the IPMC loop (chapter Fig. 2.20), pure and clock-free.

    u_k = sat(P_k + I_k + D_k),   e_k = r_k - y_k,   P_k = Kp e_k
    I_{k+1} = I_k + Ki T e_k                        (+ anti-windup, below)
    D_k = -Kd v_k,  v_k = (tau v_{k-1} + y_k - y_{k-1}) / (tau + T)   (derivative on measurement)

T is the sample period, tau the derivative filter time constant (0: plain backward
difference). With `derivative_on='error'`, v_k filters e_k instead and D_k = +Kd v_k (the
one-degree-of-freedom form of Fig. 2.20 that IFT's eq. 2.20 assumes).

Anti-windup, as control_toolbox offers it:
- 'clamping': the integrator stops while the output is saturated and the error would drive it
  further into saturation;
- 'back_calculation': I_{k+1} += (T / T_t) (u_k - (P_k + I_k + D_k)), tracking time T_t;
- 'none': the integrator keeps integrating while the output is saturated (the textbook PID
  of Fig. 2.20, which winds up: overshoot after a long saturation).

The integral is stored in volts, so Ki changes do not bump the output; on any gain change the
integrator is also re-based so that the output computed from the last sample is unchanged
(bumpless parameter change).

The limit may also sit in the actuator (a driver's clamp below the controller's, a slew
limit): `update` takes the voltage the actuator reports applying for the previous output.
A driver board's report may lag the command by a sample or two (its serial round trip):
an applied voltage within the range of the last 1 + `report_lag_samples` outputs is such a
report, not a limit. When it fell outside, short of the previous output, the previous
sample counts as saturated
(`PidOutput.previous_limited`) and its anti-windup is applied after the fact: clamping takes
back that sample's increment if it pushed further into the limit; back-calculation tracks the
applied voltage.
"""
from collections import deque
from dataclasses import dataclass
import math

from ipmc_common.checks import check_range

from .errors import ConfigError

GAIN_LIMIT = 1e6   # largest accepted gain, in its unit (V/m, V/(m s), V s/m)
ANTI_WINDUP = ('clamping', 'back_calculation', 'none')
DERIVATIVE_ON = ('measurement', 'error')
REPORT_LAG_LIMIT = 10   # samples


@dataclass(frozen=True)
class Gains:
    """Kp [V/m], Ki [V/(m s)], Kd [V s/m]."""

    kp: float
    ki: float
    kd: float

    def __post_init__(self):
        for name, unit in (('kp', 'V/m'), ('ki', 'V/(m s)'), ('kd', 'V s/m')):
            object.__setattr__(self, name,
                               check_range(name, getattr(self, name), 0.0, GAIN_LIMIT, unit))


@dataclass(frozen=True)
class PidConfig:
    period_s: float = 0.1
    output_min_v: float = -3.0
    output_max_v: float = 3.0
    anti_windup: str = 'clamping'
    tracking_time_s: float = 1.0
    derivative_filter_s: float = 0.0
    derivative_on: str = 'measurement'
    report_lag_samples: int = 2

    def __post_init__(self):
        check_range('period_s', self.period_s, 0.0, 10.0, 's', low_open=True)
        check_range('output_min_v', self.output_min_v, -10.0, 10.0, 'V')
        check_range('output_max_v', self.output_max_v, self.output_min_v, 10.0, 'V',
                    low_open=True)
        check_range('tracking_time_s', self.tracking_time_s, 0.0, 1e3, 's', low_open=True)
        check_range('derivative_filter_s', self.derivative_filter_s, 0.0, 1e3, 's')
        check_range('report_lag_samples', self.report_lag_samples, 0, REPORT_LAG_LIMIT,
                    'samples')
        if self.report_lag_samples != int(self.report_lag_samples):
            raise ConfigError(f"'report_lag_samples' must be a whole number of samples, got "
                              f'{self.report_lag_samples!r}')
        for name, allowed in (('anti_windup', ANTI_WINDUP), ('derivative_on', DERIVATIVE_ON)):
            if getattr(self, name) not in allowed:
                raise ConfigError(f"'{name}' must be one of {', '.join(allowed)}, "
                                  f"got {getattr(self, name)!r}")


def config_from_parameters(params: dict) -> PidConfig:
    """PidConfig from the controller node's parameters (rate_hz [Hz], output_min_v, ...);
    missing ones take the node's defaults. For tools that run the controller offline."""
    return PidConfig(period_s=1.0 / params.get('rate_hz', 10.0),
                     output_min_v=params.get('output_min_v', -3.0),
                     output_max_v=params.get('output_max_v', 3.0),
                     anti_windup=params.get('anti_windup', 'clamping'),
                     tracking_time_s=params.get('tracking_time_s', 1.0),
                     derivative_filter_s=params.get('derivative_filter_s', 0.0),
                     derivative_on=params.get('derivative_on', 'measurement'),
                     report_lag_samples=params.get('report_lag_samples', 2))


@dataclass(frozen=True)
class PidOutput:
    output_v: float        # after saturation [V]
    unsaturated_v: float   # P + I + D before saturation [V]
    saturated: bool        # limited by the controller's own output limits
    error_m: float         # control error e = r - y [m]
    previous_limited: bool = False   # the actuator applied less than the previous output


class Pid:
    def __init__(self, gains: Gains, config: PidConfig = PidConfig()):
        self.gains = gains
        self.config = config
        self.reset()

    def reset(self):
        """Back to rest: no integral, no derivative history."""
        self.integral_v = 0.0
        self._filtered = 0.0       # v_k of the derivative filter [m/s]
        self._previous = None      # y_{k-1} (or e_{k-1}) [m]
        self._last = None          # (e_k, v_k) of the last update, for bumpless changes
        self._recent = deque(maxlen=1 + int(self.config.report_lag_samples))  # u_k-1, ...
        self._last_output = None   # (u, integrator increment) of the last update

    def _proportional_and_derivative(self, gains: Gains, error: float, filtered: float):
        sign = -1.0 if self.config.derivative_on == 'measurement' else 1.0
        return gains.kp * error + sign * gains.kd * filtered

    # An applied voltage within this of the output is the output [V].
    LIMITED_TOLERANCE_V = 1e-6

    def _actuator_limited(self, applied_previous_v: float) -> bool:
        """Anti-windup after the fact for a previous output the actuator cut short."""
        if self._last_output is None or not math.isfinite(applied_previous_v):
            return False
        output, increment = self._last_output
        shortfall = output - applied_previous_v
        tolerance = self.LIMITED_TOLERANCE_V * max(1.0, abs(output))
        if min(self._recent) - tolerance <= applied_previous_v <= max(self._recent) + tolerance:
            return False                       # it applied a recent output
        if self.config.anti_windup == 'clamping':
            if increment * shortfall > 0:      # it pushed further into the actuator's limit
                self.integral_v -= increment
        elif self.config.anti_windup == 'back_calculation':
            self.integral_v -= (self.config.period_s / self.config.tracking_time_s) * shortfall
        self._last_output = None               # taken care of
        return True

    def update(self, reference_m: float, measurement_m: float,
               applied_previous_v: float = math.nan) -> PidOutput:
        """u_k from r_k and y_k; `applied_previous_v`: what the actuator applied of u_k-1 [V]
        (NaN: not known)."""
        cfg, g = self.config, self.gains
        previous_limited = self._actuator_limited(applied_previous_v)
        if not (math.isfinite(reference_m) and math.isfinite(measurement_m)):
            # A lost reading must not reach the integrator; hold 0 V for this sample.
            self._last_output = None
            self._recent.append(0.0)
            return PidOutput(0.0, 0.0, False, float('nan'), previous_limited)
        T = cfg.period_s
        error = reference_m - measurement_m
        signal = measurement_m if cfg.derivative_on == 'measurement' else error
        if self._previous is None and cfg.derivative_on == 'error':
            # The 1-DOF PID starts from rest (e = 0 before the first sample), as the linear
            # controller that IFT differentiates does; a measurement derivative has no kick.
            self._previous = 0.0
        if self._previous is not None:
            tau = cfg.derivative_filter_s
            self._filtered = (tau * self._filtered + signal - self._previous) / (tau + T)
        self._previous = signal
        unsaturated = self._proportional_and_derivative(g, error, self._filtered) + self.integral_v
        output = min(max(unsaturated, cfg.output_min_v), cfg.output_max_v)
        saturated = output != unsaturated
        increment = g.ki * T * error
        if cfg.anti_windup == 'clamping':
            if saturated and increment * (unsaturated - output) > 0:
                increment = 0.0
        elif cfg.anti_windup == 'back_calculation':
            increment += (T / cfg.tracking_time_s) * (output - unsaturated)
        self.integral_v += increment
        self._last = (error, self._filtered)
        self._last_output = (output, increment)
        self._recent.append(output)
        return PidOutput(output, unsaturated, saturated, error, previous_limited)

    def set_gains(self, gains: Gains):
        """New gains from the next sample on, re-basing the integrator so that the output for
        the last sample's error and derivative would be the same under the new gains."""
        if self._last is not None:
            error, filtered = self._last
            before = self._proportional_and_derivative(self.gains, error, filtered)
            after = self._proportional_and_derivative(gains, error, filtered)
            self.integral_v += before - after
        self.gains = gains
