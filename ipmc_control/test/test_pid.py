"""The discrete PID against hand-computed sequences, anti-windup and bumpless changes."""
import math

import numpy as np
import pytest

from ipmc_control.errors import ConfigError
from ipmc_control.pid import Gains, Pid, PidConfig


def test_pi_sequence_matches_the_difference_equation():
    # u_k = Kp e_k + Ki T sum_{j<k} e_j, written out for a constant error.
    pid = Pid(Gains(1000.0, 500.0, 0.0), PidConfig(period_s=0.1, output_min_v=-10.0,
                                                   output_max_v=10.0))
    outs = [pid.update(1e-3, 0.0).output_v for _ in range(4)]
    assert outs == pytest.approx([1.0 + 0.05 * k for k in range(4)], rel=1e-12)


def test_derivative_acts_on_the_filtered_measurement():
    T, tau, kd = 0.1, 0.05, 100.0   # |D| stays inside the 3 V limits
    pid = Pid(Gains(0.0, 0.0, kd), PidConfig(period_s=T, derivative_filter_s=tau))
    ys = [0.0, 1e-3, 3e-3, 3e-3]
    v, prev, expected = 0.0, None, []
    for y in ys:
        if prev is not None:
            v = (tau * v + y - prev) / (tau + T)
        prev = y
        expected.append(-kd * v)
    assert [pid.update(0.0, y).output_v for y in ys] == pytest.approx(expected, rel=1e-12)
    # A reference step does not kick the output when D is on the measurement.
    pid = Pid(Gains(0.0, 0.0, kd), PidConfig(period_s=T))
    pid.update(0.0, 0.0)
    assert pid.update(5e-3, 0.0).output_v == 0.0


@pytest.mark.parametrize('scheme', ['clamping', 'back_calculation'])
def test_anti_windup_limits_the_integral_while_saturated(scheme):
    cfg = PidConfig(period_s=0.1, output_min_v=-3.0, output_max_v=3.0, anti_windup=scheme,
                    tracking_time_s=0.5)
    pid = Pid(Gains(1000.0, 500.0, 0.0), cfg)
    for _ in range(200):                 # 20 s at a 5 mm error: far into saturation
        out = pid.update(5e-3, 0.0)
        assert out.saturated and out.output_v == 3.0
    # Without anti-windup the integral would be Ki T sum e = 500 * 0.1 * 200 * 5e-3 = 50 V.
    assert pid.integral_v < 3.0
    # When the error reverses, the output leaves saturation at once.
    assert pid.update(0.0, 1e-3).output_v < 3.0


def test_without_anti_windup_the_integral_winds_up_as_the_difference_equation_says():
    pid = Pid(Gains(1000.0, 500.0, 0.0), PidConfig(period_s=0.1, anti_windup='none'))
    for _ in range(200):
        assert pid.update(5e-3, 0.0).output_v == 3.0
    assert pid.integral_v == pytest.approx(500 * 0.1 * 200 * 5e-3)      # 50 V
    # Reversed, the error must first unwind it: the output stays at the limit.
    assert pid.update(0.0, 1e-3).output_v == 3.0


def test_gain_change_is_bumpless():
    # Two controllers see the same samples; one switches Kp, Ki. On the next sample with the
    # same error both give the same output: the integrator absorbed the change.
    cfg = PidConfig(period_s=0.1, output_min_v=-10.0, output_max_v=10.0)
    kept, switched = (Pid(Gains(1000.0, 500.0, 50.0), cfg) for _ in range(2))
    for y in (0.0, 2e-4, 4e-4, 5e-4):
        kept.update(1e-3, y)
        switched.update(1e-3, y)
    switched.set_gains(Gains(3000.0, 2000.0, 50.0))
    assert switched.update(1e-3, 5e-4).output_v == pytest.approx(
        kept.update(1e-3, 5e-4).output_v, rel=1e-12)
    # ... and afterwards the new gains act: a new error moves it by Kp_new, not Kp_old.
    assert switched.update(1e-3, 4e-4).output_v - kept.update(1e-3, 4e-4).output_v == \
        pytest.approx((3000.0 - 1000.0) * 1e-4 + (2000.0 - 500.0) * 0.1 * 5e-4, rel=1e-9)


def test_lost_reading_holds_zero_and_spares_the_integrator():
    pid = Pid(Gains(1000.0, 500.0, 0.0))
    pid.update(1e-3, 0.0)
    before = pid.integral_v
    out = pid.update(1e-3, math.nan)
    assert out.output_v == 0.0 and pid.integral_v == before


@pytest.mark.parametrize('kwargs, message', [
    ({'kp': -1.0, 'ki': 0.0, 'kd': 0.0}, r"'kp' must be in \[0, 1e\+06\] V/m, got -1.0"),
    ({'kp': 1.0, 'ki': math.inf, 'kd': 0.0}, r"'ki' must be in .* V/\(m s\)"),
    ({'kp': 1.0, 'ki': 0.0, 'kd': 'a'}, r"'kd' must be in .* V s/m"),
])
def test_bad_gains_are_named(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Gains(**kwargs)


def test_bad_config_is_named():
    with pytest.raises(ConfigError, match="'output_max_v' must be in"):
        PidConfig(output_min_v=1.0, output_max_v=0.5)
    with pytest.raises(ConfigError, match="'anti_windup' must be one of clamping"):
        PidConfig(anti_windup='off')


class ClampedRig:
    """A first-order plant behind an actuator that clamps at 0.5 V; with `reports` it says
    what it applied (as ActuatorState.applied_voltage does)."""

    def __init__(self, reports: bool, limit_v=0.5, lag=0):
        from linear_rig import LinearRig
        self.plant, self.limit_v, self.reports = LinearRig(), limit_v, reports
        self.applied = [0.0] * (1 + lag)        # the report lags the command by `lag` samples

    @property
    def sample(self):
        from types import SimpleNamespace
        reading = SimpleNamespace(displacement_m=self.plant.y)
        if self.reports:
            reading.applied_voltage_v = self.applied[0]
        return reading

    def advance(self, voltages_v):
        (u,) = voltages_v
        applied = min(max(u, -self.limit_v), self.limit_v)
        self.applied = self.applied[1:] + [applied]
        self.plant.advance((applied,))
        return self.sample


@pytest.mark.parametrize('anti_windup', ['clamping', 'back_calculation'])
def test_a_clamp_in_the_actuator_is_saturation_and_stops_the_windup(anti_windup):
    """The controller's limit is 3 V, the actuator's 0.5 V. Told what was applied, the PID
    counts the clipped samples as saturated and its integrator stays near what 0.5 V
    needs; blind to it, it winds up until its own 3 V limit stops it."""
    from ipmc_control.closed_loop import run_loop
    config = PidConfig(period_s=0.1, anti_windup=anti_windup)
    r = np.full(300, 1e-3)            # 1 mm: beyond what 0.5 V reaches (b/(1-a) 0.5 V = 0.5 mm)
    seen, blind = Pid(Gains(1000.0, 500.0, 0.0), config), Pid(Gains(1000.0, 500.0, 0.0), config)
    record = run_loop(ClampedRig(reports=True), seen, r)
    unseen = run_loop(ClampedRig(reports=False), blind, r)
    assert record.saturated_fraction > 0.9 and unseen.saturated_fraction < 0.9
    assert abs(seen.integral_v) < 0.6            # about the 0.5 V the plant gets, less Kp e
    assert blind.integral_v > 2.0                # wound up against a limit it cannot see


@pytest.mark.parametrize('lag', [1, 2])
def test_a_report_that_lags_the_command_is_not_a_limit_and_a_clamp_still_is(lag):
    """A board that reports what it applied one or two samples late (a serial round trip):
    with nothing clamped no sample is saturated, where comparing each report with the
    previous output alone (report_lag_samples 0) calls most of a changing output cut short;
    behind a 0.5 V clamp the samples are saturated all the same and the integrator stays
    near what 0.5 V needs."""
    from ipmc_control.closed_loop import run_loop
    t = np.arange(300) * 0.1
    r = 4e-4 * np.sin(2 * np.pi * 0.1 * t)          # outputs within +-3 V, never constant
    for window, expected in ((2, 0.0), (0, 0.5)):
        config = PidConfig(period_s=0.1, report_lag_samples=window)
        record = run_loop(ClampedRig(True, limit_v=10.0, lag=lag), Pid(Gains(1000.0, 500.0,
                                                                         0.0), config), r)
        if expected == 0.0:
            assert record.saturated_fraction == 0.0
        else:
            assert record.saturated_fraction > expected
    pid = Pid(Gains(1000.0, 500.0, 0.0), PidConfig(period_s=0.1))
    record = run_loop(ClampedRig(True, lag=lag), pid, np.full(300, 1e-3))
    assert record.saturated_fraction > 0.9 and abs(pid.integral_v) < 0.6
