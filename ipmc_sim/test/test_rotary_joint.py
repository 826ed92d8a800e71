"""The rotary joint (chapter section 2.4.1): friction it must overcome, the angle it settles
at against an independent static balance, its end stops, the load in the laser reading,
and the settings it refuses."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ipmc_common.errors import ConfigError
from ipmc_sim.devices.registry import device_from_settings
from ipmc_sim.devices.rotary_joint import GRAM_FORCE_N

JOINT = {'device': 'rotary_joint', 'parameters_file': 'config/materials/nafion_pt_table_2_2.yaml',
         'sample_rate_hz': 10.0, 'laser_resolution_m': 0.0}
FRICTION_N = 0.084 * GRAM_FORCE_N                 # the chapter's blocking force
LINKAGE_M, CLEARANCE_M = 0.0301, 1e-4


def run(volts, samples, **settings):
    joint = device_from_settings({**JOINT, **settings})
    return joint, [joint.advance((volts,)) for _ in range(samples)]


@pytest.fixture(scope='module')
def three_volts():
    """20 s of a 3 V step on the chapter's joint (35 x 10 x 0.2 mm strip)."""
    return run(3.0, 200)


def test_below_its_friction_the_joint_does_not_move():
    # At 1 V the strip's force on the slot wall (0.075 gf after 20 s) stays below the
    # 0.084 gf the joint needs: the angle stays exactly 0.
    joint, samples = run(1.0, 200)
    assert all(s.angle_rad == 0.0 for s in samples)
    assert 0.0 < samples[-1].actuators[0].force_n < FRICTION_N


def test_the_joint_settles_where_the_strip_no_longer_overcomes_its_friction(three_volts):
    # Independently: the strip's moment from the batch simulation of the same step (the
    # load does not feed back into the circuit), and the angle phi* at which the beam's
    # force at the wall (L_k sin phi + clearance), times cos phi, equals the friction.
    joint, samples = three_volts
    moment = joint.plant.simulate(np.full(len(samples) + 1, 3.0), 0.1).moment_nm[-1]
    beam = joint.plant.beam

    def excess(phi):
        wall = LINKAGE_M * math.sin(phi) + CLEARANCE_M
        return float(beam.force_at_displacement(moment, wall)[0]) * math.cos(phi) - FRICTION_N
    balance = brentq(excess, 0.0, 0.6)
    final = samples[-1]
    # Within 2%: the linkage's inertia carries it a little past the static balance, and
    # within a sample the tip force is the secant through the exact force at the wall.
    assert final.angle_rad == pytest.approx(balance, rel=0.02)
    assert 0.0 < final.actuators[0].force_n * math.cos(final.angle_rad) <= FRICTION_N * 1.02
    angles = np.array([s.angle_rad for s in samples])
    assert np.all(np.diff(angles) >= 0.0)             # a rising step only pushes it on


def test_the_load_of_the_slot_shows_in_the_laser_reading(three_volts):
    joint, samples = three_volts
    free = device_from_settings({k: v for k, v in JOINT.items() if k != 'device'})
    for _ in samples:
        free_sample = free.advance((3.0,))
    assert 0.0 < samples[-1].displacement_m < 0.9 * free_sample.displacement_m


def test_the_joint_never_passes_its_end_stops():
    # A short linkage and 0.04 rad stops, at 5 Hz: 15 s of +3 V drive it onto one stop
    # (free, it would reach 0.05 rad), 30 s of -3 V onto the other.
    joint, up = run(3.0, 75, linkage_length_m=0.01, joint_limit_rad=0.04, sample_rate_hz=5.0)
    down = [joint.advance((-3.0,)) for _ in range(150)]
    angles = np.array([s.angle_rad for s in up + down])
    assert angles.max() == 0.04 and angles.min() == -0.04


@pytest.mark.parametrize('key, value, message', [
    ('joint_limit_rad', 2.0, "'joint_limit_rad' must be in"),
    ('joint_friction_n', -1e-3, "'joint_friction_n' must be in"),
    ('slot_clearance_m', 'wide', "'slot_clearance_m' must be a number"),
    ('gain_m_per_v', 1e-3, "'gain_m_per_v': not a setting of this device"),
])
def test_bad_joint_settings_are_refused_before_anything_moves(key, value, message):
    with pytest.raises(ConfigError, match=message):
        device_from_settings({**JOINT, key: value})
