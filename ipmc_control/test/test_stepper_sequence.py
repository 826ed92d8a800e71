"""The stepper motor's program, its missed-step judgement and the dry run that refuses a
program the motor's model says will not turn (chapter section 2.3)."""
import math

import pytest

from ipmc_common.errors import ConfigError
from ipmc_control.stepper_run import StepperProgramError, checked_program, run_program
from ipmc_control.stepper_sequence import (
    MISSED_STEP_TOLERANCE_RAD,
    program_from_settings,
    push_order,
    step_outcomes,
)
from ipmc_sim.devices.registry import device_from_settings

MOTOR_2 = {'device': 'stepper_motor', 'laser_resolution_m': 0.0}
MOTOR_4 = {**MOTOR_2, 'actuator_count': 4}


@pytest.fixture(scope='module')
def two():
    return device_from_settings(MOTOR_2)


@pytest.fixture(scope='module')
def four():
    return device_from_settings(MOTOR_4)


@pytest.mark.parametrize('count, pair_deg, even, odd', [
    (2, 135, {0}, {1}),
    (4, 135, {0, 3}, {1, 2}),    # the second pair 135 deg on: layer 0's strip is odd
    (4, 90, {0, 2}, {1, 3}),
    (4, 45, {0, 3}, {1, 2}),
])
def test_each_step_is_pushed_by_a_strip_whose_pin_waits(count, pair_deg, even, odd):
    # By hand from the layout: layer 1's pins are 45 deg on from layer 0's, so strip 1
    # finds its pin one step after strip 0; a strip 135 deg round finds layer 0's pins as
    # strip 1 does, layer 1's as strip 0 does (90 deg: as the first pair's own).
    order = push_order(8, count, math.radians(pair_deg))
    assert set(order[0::2]) == even and set(order[1::2]) == odd
    # None twice in a row, and each as often as the others.
    assert all(a != b for a, b in zip(order, order[1:]))
    assert all(order.count(j) == 8 // count for j in range(count))


def test_the_program_holds_a_push_then_a_return_then_rest():
    program = program_from_settings({'actuator_count': 2, 'step_time_s': 8.0,
                                     'pause_s': 8.0, 'steps': 3, 'voltage_v': 2.5})
    assert [p.strip for p in program.pushes] == [0, 1, 0]
    assert [p.start_s for p in program.pushes] == [0.0, 16.0, 32.0]
    assert program.voltages_at(0.0) == (2.5, 0.0)
    assert program.voltages_at(7.9) == (2.5, 0.0)
    assert program.voltages_at(8.0) == (-2.5, 0.0)       # strip 0 returns, the pause
    assert program.voltages_at(16.0) == (0.0, 2.5)
    assert program.voltages_at(24.0) == (0.0, -2.5)
    assert program.voltages_at(33.0) == (2.5, 0.0)
    assert program.duration_s == pytest.approx(32.0 + 16.0 + 2.0)
    assert program.target_angle_rad == pytest.approx(math.radians(135.0))


def test_a_target_angle_is_a_whole_number_of_steps():
    program = program_from_settings({'target_angle_rad': math.radians(90.0)})
    assert len(program.pushes) == 2
    with pytest.raises(ConfigError, match=r"'target_angle_rad' must be a positive multiple "
                                          r'of 45 deg.*got 100 deg \(nearest: 90 deg\)'):
        program_from_settings({'target_angle_rad': math.radians(100.0)})
    with pytest.raises(ConfigError, match="'actuator_count' must be 2 or 4"):
        program_from_settings({'actuator_count': 3})


def test_a_step_that_stops_short_is_missed():
    program = program_from_settings({'steps': 3, 'step_time_s': 1.0, 'settle_s': 0.0})
    times = [0.5 * k for k in range(13)]                     # step ends at 1, 2 and 4 s
    short = math.radians(45.0) - 2 * MISSED_STEP_TOLERANCE_RAD
    angles = [0.0, 0.3, math.radians(45.5), math.radians(45.5), math.radians(45.5) + short]
    angles += [angles[-1]] * (len(times) - len(angles))
    outcomes = step_outcomes(program, times, angles)
    assert [o.made for o in outcomes] == [True, False, False]
    assert math.degrees(outcomes[0].turned_rad) == pytest.approx(45.5)
    assert outcomes[1].turned_rad == pytest.approx(short)


def test_the_dry_run_passes_the_chapters_programs(two, four):
    _, run = checked_program({'actuator_count': 2, 'pause_s': 8.0}, two)
    assert run.turned and math.degrees(run.angles_rad[-1]) == pytest.approx(360.0, abs=2.0)
    _, run = checked_program({'actuator_count': 4}, four)
    assert run.turned and len(run.outcomes) == 8
    # No pause with four strips: the turn takes half the two-strip motor's time.
    assert run.program.duration_s < 0.6 * (8 * 16.0 + 18.0)


def test_the_dry_run_refuses_two_strips_without_a_pause(two):
    with pytest.raises(StepperProgramError, match=r"step 3 \(strip 0\) turned the shaft "
                                                  r".* of 45 deg.*'pause_s' lets it come home"):
        checked_program({'actuator_count': 2}, two)


def test_the_dry_run_names_the_return_time_when_a_long_push_clashes(four):
    # 10 s pushes bend a strip so far that its return (5.3 s under -3 V) outlasts the
    # next push's approach: its next pin reaches it. 8 s works.
    with pytest.raises(StepperProgramError) as refused:
        checked_program({'actuator_count': 4, 'step_time_s': 10.0}, four)
    text = str(refused.value)
    assert 'a pin reached a strip still in its path' in text
    assert "needs 5.3 s under -3 V" in text and "'step_time_s' that turn it" in text
    assert ': 8 s' in text


def test_a_program_for_another_motor_is_refused(two):
    with pytest.raises(ConfigError, match='drives 4 strips, the motor has 2'):
        run_program(program_from_settings({'actuator_count': 4}), two)
