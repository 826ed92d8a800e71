"""The stepper motor (chapter section 2.3): 45 degrees per pulse, a turn with two strips and
pauses, four strips turning without pause and colliding when the pairs are too close, the
drive voltage below which friction holds the shaft, and the layouts it refuses.

The programs are ipmc_control's (stepper_sequence.py), built here by hand so that this
package's tests depend on nothing above it: each strip +3 V for its push, -3 V as long for
its return."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ipmc_sim.devices.registry import device_from_settings
from ipmc_sim.devices.stepper_motor import (
    GRAM_FORCE_N,
    STEP_RAD,
    StepperLayoutError,
    shaft_from_settings,
)
from ipmc_sim.rig import rig_from_settings

MOTOR = {'device': 'stepper_motor', 'laser_resolution_m': 0.0}
# One strip of the motor, as its settings table builds it (STEPPER_RIG_SETTINGS).
STRIP = {'parameters_file': 'config/materials/nafion_pt_chapter_rig.yaml',
         'laser_position_m': 0.020, 'laser_resolution_m': 0.0}
PUSH_S = 8.0


def run(motor, order, pause_s, voltage_v=3.0):
    """Strip order[k] pushes step k, PUSH_S + pause_s after the last; the shaft angle
    sampled at the start of each step and at the end of the last return."""
    motor.reset()
    period = motor.sample_period_s
    angles = []
    starts = [k * (PUSH_S + pause_s) for k in range(len(order))]
    end = starts[-1] + 2 * PUSH_S
    for i in range(round(end / period)):
        t = i * period
        volts = [0.0] * motor.actuator_count
        for start, j in zip(starts, order):
            if start <= t < start + PUSH_S:
                volts[j] = voltage_v
            elif start + PUSH_S <= t < start + 2 * PUSH_S:
                volts[j] = -voltage_v
        if any(abs(t - s) < 1e-9 for s in starts[1:]):
            angles.append(motor.sample.angle_rad)
        motor.advance(volts)
    angles.append(motor.sample.angle_rad)
    steps = np.diff([0.0] + angles)
    return np.degrees(steps), motor


@pytest.fixture(scope='module')
def two_strips():
    return device_from_settings(MOTOR)


@pytest.fixture(scope='module')
def four_strips():
    return device_from_settings({**MOTOR, 'actuator_count': 4})


def test_a_pulse_turns_the_shaft_45_degrees(two_strips):
    steps, motor = run(two_strips, [0], pause_s=0.0)
    # The pin leaves the path at its far end and the shaft coasts half a degree on.
    assert steps[0] == pytest.approx(45.0, abs=1.0)
    assert motor.shaft.clashes == 0


def test_two_strips_turn_360_degrees_with_pauses_and_stall_without(two_strips):
    steps, motor = run(two_strips, [0, 1] * 4, pause_s=PUSH_S)
    assert np.all(np.abs(steps - 45.0) < 1.0) and sum(steps) == pytest.approx(360.0, abs=1.5)
    assert (motor.shaft.clashes, motor.shaft.collisions) == (0, 0)
    # Without the pause a strip pushes straight after its own return, still bent back,
    # and cannot carry its pin through: the motor stalls at that step (Fig. 2.14's pause).
    steps, _ = run(two_strips, [0, 1] * 2, pause_s=0.0)
    assert abs(steps[0] - 45.0) < 1.0 and abs(steps[1] - 45.0) < 1.0
    assert steps[2] < 42.0 and steps[3] < 1.0


def test_four_strips_135_degrees_apart_turn_without_pause(four_strips):
    # Each pair finds its pins where the other would: strips 0 and 3 on even steps, 1 and
    # 2 on odd ones, every step starting as the last ends (Fig. 2.18).
    steps, motor = run(four_strips, [0, 1, 3, 2] * 2, pause_s=0.0)
    assert np.all(np.abs(steps - 45.0) < 1.0)
    assert (motor.shaft.clashes, motor.shaft.collisions) == (0, 0)


@pytest.mark.parametrize('pair_deg, order', [(45, [0, 1, 3, 2]), (90, [0, 1, 2, 3])])
def test_pairs_under_135_degrees_apart_collide(pair_deg, order):
    # The same strips and pulses with the pairs closer: a strip bent 59 degrees forward
    # reaches the next one on its layer, which rests 29 or more degrees back.
    motor = device_from_settings({**MOTOR, 'actuator_count': 4,
                                  'pair_angle_rad': math.radians(pair_deg)})
    steps, motor = run(motor, order * 2, pause_s=0.0)
    assert motor.shaft.collisions > 0


def drive_torque_nm(settings, voltage_v, push_s):
    """Independently of the shaft: the first pin's resisting place and arm, and the strip's
    force on a stop there after push_s at voltage_v (the beam model, from rest)."""
    shaft = shaft_from_settings({}, 2e-4)
    psi = shaft.half_angle_rad - STEP_RAD            # where the first pin waits
    place = shaft.radius_m * math.sin(psi) + shaft.rest_offset_m
    rig = rig_from_settings(settings)
    for _ in range(round(push_s / rig.sample_period_s)):
        held, _ = rig.hold(voltage_v)
    force = rig.plant.beam.tip_force_at(rig.strip_moment(held), place)
    return force * shaft.radius_m * math.cos(psi), shaft.static_nm


def test_below_the_drive_voltage_friction_holds_the_shaft(two_strips):
    # The voltage at which the strip's torque on the first pin after a push equals the
    # static friction torque (0.27 gf at 1 mm).
    drive = brentq(lambda v: np.subtract(*drive_torque_nm(STRIP, v, PUSH_S)), 0.3, 3.0,
                   xtol=1e-4)
    assert 0.5 < drive < 3.0
    steps, motor = run(two_strips, [0], pause_s=0.0, voltage_v=0.97 * drive)
    assert steps[0] == 0.0                          # never broke away
    steps, _ = run(two_strips, [0], pause_s=0.0, voltage_v=1.03 * drive)
    assert steps[0] > 0.0


def test_a_stronger_friction_stops_the_step_short():
    motor = device_from_settings({**MOTOR, 'friction_static_n': 0.5 * GRAM_FORCE_N,
                                  'friction_dynamic_n': 0.45 * GRAM_FORCE_N})
    steps, _ = run(motor, [0], pause_s=0.0)
    assert steps[0] < 42.0                          # the pin never leaves the path


@pytest.mark.parametrize('settings, message', [
    ({'tip_path_radius_m': 3e-3}, r"'tip_path_radius_m' must be in \(3.536, 4.619\) mm"),
    ({'tip_path_radius_m': 6e-3}, 'misses the pin circle'),
    ({'actuator_count': 3}, "'actuator_count' must be 2 or 4"),
    ({'actuator_count': 4, 'pair_angle_rad': math.radians(100.0)}, 'multiple of 45 deg'),
    ({'actuator_count': 4, 'pair_angle_rad': 0.0}, 'puts the second pair on the first'),
    ({'friction_dynamic_n': 0.3 * GRAM_FORCE_N}, "'friction_dynamic_n'.*at most"),
])
def test_a_layout_that_cannot_turn_is_refused_with_the_field(settings, message):
    with pytest.raises(StepperLayoutError, match=message):
        device_from_settings({**MOTOR, **settings})
