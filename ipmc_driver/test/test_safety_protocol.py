"""The safety layer with a hand-driven steady clock, and the line protocol's parsing."""
import math

import pytest

from ipmc_driver import protocol
from ipmc_driver.errors import ConfigError, TransportError
from ipmc_driver.safety import SafetyLayer


def layer(**kw):
    args = dict(hard_limit_v=3.0, clamp_v=2.5, slew_rate_v_per_s=10.0, watchdog_s=0.3)
    args.update(kw)
    return SafetyLayer(**args)


def test_clamp_and_slew():
    s = layer()
    s.command(5.0, 0.0)
    assert s.output(0.0) == 0.0                     # no time has passed: no change yet
    assert s.output(0.1) == pytest.approx(1.0)      # 10 V/s for 0.1 s
    s.command(5.0, 0.2)
    assert s.output(0.2) == pytest.approx(2.0)
    s.command(5.0, 0.3)
    assert s.output(0.3) == pytest.approx(2.5)      # the clamp, not 5 V
    s.command(-5.0, 0.35)
    assert s.output(0.4) == pytest.approx(1.5)      # slewing down at 10 V/s


def test_clamp_can_never_exceed_the_hard_limit():
    s = layer()
    with pytest.raises(ConfigError,
                       match=r"'clamp_v' must be in \(0, 3\] V \(hard limit\), got 3.5"):
        s.set_clamp(3.5)
    with pytest.raises(ConfigError, match="'clamp_v'"):
        layer(clamp_v=4.0)
    with pytest.raises(ConfigError, match=r"'hard_limit_v' must be in \(0, 10\] V"):
        layer(hard_limit_v=20.0)


def test_watchdog_goes_to_zero_on_a_stale_command():
    s = layer(slew_rate_v_per_s=1e6)
    s.output(0.0)                                   # the sampling clock starts
    s.command(2.0, 0.0)
    assert s.output(0.1) == 2.0 and not s.stale
    assert s.output(0.29) == 2.0
    assert s.output(0.31) == 0.0 and s.stale       # 0.31 s without a command > 0.3 s
    s.command(1.0, 0.4)
    assert s.output(0.41) == 1.0 and not s.stale


def test_non_finite_command_gives_zero_and_a_fault():
    s = layer(slew_rate_v_per_s=1e6)
    s.output(0.0)
    s.command(2.0, 0.0)
    assert s.output(0.1) == 2.0
    fault = s.command(math.nan, 0.15)
    assert 'non-finite' in fault
    assert s.output(0.2) == 0.0


def test_zero_is_immediate():
    s = layer()
    s.command(2.0, 0.0)
    s.output(1.0)
    s.zero()
    assert s.output_v == 0.0 and s.output(1.01) == 0.0


def test_protocol_parsing():
    assert protocol.parse_ok('OK 1.5') == 1.5
    m = protocol.parse_meas(protocol.format_meas(protocol.Measurement(1e-3, 0.02, 1.0)))
    assert (m.displacement_m, m.current_a, m.applied_voltage_v) == (1e-3, 0.02, 1.0)
    assert math.isnan(protocol.parse_meas('MEAS nan 0.0 0.0').displacement_m)
    with pytest.raises(TransportError, match='expected "OK <volts>"'):
        protocol.parse_ok('MEAS 1 2 3')
    with pytest.raises(TransportError, match='not a number'):
        protocol.parse_meas('MEAS x 2 3')


def test_a_board_of_several_channels_reads_them_all_in_one_line():
    readings = [protocol.Measurement(1e-3, 0.02, 3.0), protocol.Measurement(float('nan'), -0.01,
                                                                            -3.0)]
    line = protocol.format_meas(readings, 0.785)
    assert line.startswith('MEAS ') and line.endswith(' ANGLE 0.785\n')
    back, angle = protocol.parse_meas_channels(line, 2)
    assert angle == 0.785 and back[0] == readings[0]
    assert math.isnan(back[1].displacement_m) and back[1].applied_voltage_v == -3.0
    # No encoder: the angle is NaN, "not measured".
    _, angle = protocol.parse_meas_channels(protocol.format_meas(readings), 2)
    assert math.isnan(angle)
    assert protocol.set_line([1.5, -3.0]) == b'SET 1.5 -3.0\n'
    assert protocol.set_line(1.5) == b'SET 1.5\n'
    assert protocol.parse_ok_channels('OK 1.5 -3.0', 2) == (1.5, -3.0)
    assert protocol.parse_channels('CHANNELS 4') == 4
    with pytest.raises(TransportError, match='3 numbers for each of 2 channels'):
        protocol.parse_meas_channels('MEAS 1 2 3', 2)
    with pytest.raises(TransportError, match='"OK" and 2 voltages'):
        protocol.parse_ok_channels('OK 1.5', 2)
