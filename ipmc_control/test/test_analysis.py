"""The figures of analyze and the rows of index, against sums worked out here independently."""
import math

from ipmc_recordings.recording import Recording
import numpy as np
import pytest

from ipmc_control.analysis import analyze_experiment, electrical_energy
from ipmc_control.experiment_index import gaps_of, table_text
from ipmc_control.loop_record import LoopRecord

RATE = 10.0


def first_order_stairs(tau_s=2.0, n=600):
    """r = 1 mm for 30 s then 0; y follows r through exp(-t/tau) from each change."""
    t = np.arange(n) / RATE
    r = np.where(t < 30.0, 1e-3, 0.0)
    y = np.where(t < 30.0, 1e-3 * (1 - np.exp(-t / tau_s)),
                 1e-3 * (1 - np.exp(-30.0 / tau_s)) * np.exp(-(t - 30.0) / tau_s))
    u = 2.0 * np.ones(n)
    return LoopRecord(t, r, y, u, np.zeros(n, bool))


def test_step_figures_of_a_first_order_response():
    loop = first_order_stairs()
    rec = Recording.of(loop.time_s, voltage_v=loop.output_v, current_a=np.full(600, 1e-2),
                       displacement_m=loop.measurement_m, reference_m=loop.reference_m)
    a = analyze_experiment('x', rec, loop)
    assert a.cost_j == pytest.approx(np.sum((loop.reference_m - loop.measurement_m) ** 2)
                                     / 1200, rel=1e-12)
    assert [s.to_m for s in a.steps] == [1e-3, 0.0]
    first = a.steps[0]
    assert first.overshoot_percent == 0.0
    # Into the 5% band at t = tau ln 20 = 5.99 s: the first sample after it is 6.0 s.
    assert first.settling_s == pytest.approx(6.0)
    # Steady-state error: mean e over the last 10% (3 s) of the 30 s segment.
    tail = np.arange(270, 300) / RATE
    assert first.steady_state_error_m == pytest.approx(np.mean(1e-3 * np.exp(-tail / 2.0)),
                                                       rel=1e-9)
    rms = [s.rms_error_m for s in a.segments]
    e = loop.error_m
    assert rms == pytest.approx([np.sqrt(np.mean(e[:300] ** 2)), np.sqrt(np.mean(e[300:] ** 2))])
    assert a.voltage_rms_v == 2.0 and a.voltage_variation_v == 0.0
    # Energy of 2 V and 10 mA held over 599 intervals of 0.1 s.
    assert a.energy_j == pytest.approx(2.0 * 1e-2 * 59.9, rel=1e-12)
    assert a.mean_power_w == pytest.approx(0.02, rel=1e-12)


def test_a_sine_reference_is_cut_into_periods_and_has_no_steps():
    t = np.arange(600) / RATE
    r = 5e-4 * np.sin(2 * math.pi * 0.1 * t)
    y = 0.9 * r
    loop = LoopRecord(t, r, y, 10 * r, np.zeros(600, bool))
    rec = Recording.of(t, voltage_v=loop.output_v, displacement_m=y, reference_m=r)
    meta = {'reference': {'kind': 'sine', 'frequency_hz': 0.1, 'amplitude_m': 5e-4}}
    a = analyze_experiment('s', rec, loop, meta)
    assert a.steps == []
    assert len(a.segments) == 6                     # 60 s of a 10 s period
    for s in a.segments:                            # each period: RMS of 0.1 r = A/(10 sqrt 2)
        assert s.rms_error_m == pytest.approx(5e-5 / math.sqrt(2), rel=1e-6)
    assert a.energy_j is None                       # no current measured
    assert a.as_dict()['energy_j'] is None


def test_an_open_loop_recording_has_no_closed_loop_figures():
    t = np.arange(100) / RATE
    v = np.where(t < 5, 3.0, 0.0)
    i = np.where(t < 5, 0.1, -0.1)
    rec = Recording.of(t, voltage_command_v=v, current_a=i, displacement_m=1e-4 * v)
    a = analyze_experiment('o', rec, None)
    assert a.cost_j is None and a.steps == [] and a.segments == []
    assert a.voltage_peak_v == 3.0 and a.voltage_variation_v == 3.0
    # Intervals 0..48 give 3 V x 0.1 A x 0.1 s; interval 49 (t 4.9 -> 5.0) 3 V x 0 A; after
    # that no voltage: no energy.
    net, into, _ = electrical_energy(rec)
    assert net == pytest.approx(49 * 0.03, rel=1e-12) and into == pytest.approx(net)


def test_gaps_are_intervals_longer_than_one_and_a_half_periods():
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.5, 0.6, 0.7, 1.0, 1.14])
    assert gaps_of(t, RATE) == 2                    # 0.3 -> 0.5 and 0.7 -> 1.0, not 0.14 s
    assert gaps_of(t, 0.0) == 2                     # unknown rate: the median interval, 0.1
    assert gaps_of(t, 2.0) == 0
    text = table_text([{'id': 'a', 'cost_j': None, 'kp': 1000.0}], ('id', 'cost_j', 'kp'))
    assert text.splitlines()[1].split() == ['a', '-', '1000']   # no NaN, no None


def test_chatter_counts_voltage_jumps_and_the_wiggle_about_a_moving_mean():
    # u alternates +-0.6 V about 1 V on every other sample (a jump of 1.2 V each time) for
    # the first half, then is smooth; y carries a +-10 um alternation on a slow ramp.
    n = 400
    t = np.arange(n) / RATE
    alternate = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    u = 1.0 + np.where(np.arange(n) < 200, 0.6 * alternate, 0.0)
    y = 1e-4 * t + 10e-6 * alternate
    loop = LoopRecord(t, np.zeros(n), y, u, np.zeros(n, bool))
    rec = Recording.of(t, voltage_v=u, current_a=np.zeros(n), displacement_m=y)
    a = analyze_experiment('x', rec, loop)
    # 199 of the 399 differences are 1.2 V jumps (the one into the smooth half is 0.6 V).
    assert a.voltage_jump_fraction == pytest.approx(199 / 399)
    # About a 5-sample mean the alternation leaves +-(10 - 2) um: the mean of five
    # alternating samples is +-2 um, the ramp cancels.
    assert a.oscillation_rms_m == pytest.approx(8e-6, rel=1e-6)
    assert analyze_experiment('x', rec, None).voltage_jump_fraction is None
