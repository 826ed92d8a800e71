"""The device layer: both one-strip devices behind one interface, picked by name, and the
bad input each refuses (a wrong count of voltages, a device or key that does not exist)."""
import math

import numpy as np
import pytest

from ipmc_common.errors import ConfigError
from ipmc_sim.devices.device import ActuatorReading, Device, DeviceSample, checked_voltages
from ipmc_sim.devices.first_order import FirstOrderDelayRig
from ipmc_sim.devices.registry import DEVICES, device_from_settings, device_settings
from ipmc_sim.rig import SimulatedRig

FIRST_ORDER = {'device': 'first_order_delay', 'gain_m_per_v': 1e-3, 'time_constant_s': 0.5,
               'sample_rate_hz': 10.0, 'laser_resolution_m': 0.0}


@pytest.fixture(scope='module')
def cantilever():
    return device_from_settings({'parameters_file': 'config/materials/'
                                 'nafion_pt_table_2_2.yaml'})


def test_the_setting_names_the_device_built(cantilever):
    assert isinstance(cantilever, SimulatedRig) and isinstance(cantilever, Device)
    first_order = device_from_settings(FIRST_ORDER)
    assert isinstance(first_order, FirstOrderDelayRig) and isinstance(first_order, Device)
    assert set(DEVICES) == {'cantilever', 'first_order_delay', 'rotary_joint', 'stepper_motor'}
    # The plant node's table: `device`, then the device's own keys and no other's.
    table = device_settings('first_order_delay')
    assert 'gain_m_per_v' in table and 'laser_position_m' not in table
    assert 'laser_position_m' in device_settings() and 'gain_m_per_v' not in device_settings()


def test_a_one_strip_device_reads_as_its_strip(cantilever):
    cantilever.reset()
    sample = cantilever.advance([2.0])
    assert (sample.sequence, len(sample.actuators)) == (cantilever.sequence, 1)
    assert sample.applied_voltage_v == sample.actuators[0].applied_voltage_v == 2.0
    assert sample.displacement_m == sample.actuators[0].displacement_m > 0.0
    assert math.isnan(sample.angle_rad) and math.isnan(sample.actuators[0].force_n)
    # The first-order yardstick after one period of a 1 V step: G (1 - exp(-T / tau)).
    rig = device_from_settings(FIRST_ORDER)
    y = rig.advance((1.0,)).displacement_m
    assert y == pytest.approx(1e-3 * (1 - math.exp(-0.1 / 0.5)), rel=1e-12)
    assert math.isnan(rig.sample.current_a)          # it has no circuit: not measured


def test_several_strips_are_read_by_index_not_as_one():
    strips = tuple(ActuatorReading(v, 0.0, 0.0, 0.0) for v in (1.0, -1.0))
    sample = DeviceSample(3, 0.3, strips, angle_rad=0.5)
    assert [a.applied_voltage_v for a in sample.actuators] == [1.0, -1.0]
    with pytest.raises(ConfigError, match='has 2 actuators: read actuators'):
        _ = sample.displacement_m


@pytest.mark.parametrize('voltages, message', [
    ((1.0, 2.0), "'voltages' must hold 1 voltage"),
    ((), "'voltages' must hold 1 voltage"),
    (1.0, "'voltages' must be a sequence of 1"),
    ((math.nan,), r"'voltages\[0\]' must be finite"),
])
def test_a_wrong_count_of_voltages_is_refused_and_nothing_moves(cantilever, voltages,
                                                                message):
    cantilever.reset()
    before = cantilever.sample
    with pytest.raises(ConfigError, match=message):
        cantilever.advance(voltages)
    assert cantilever.sample == before and cantilever.sequence == before.sequence


def test_an_unknown_device_or_a_key_of_another_is_refused():
    with pytest.raises(ConfigError, match="'device' must be one of cantilever, "
                                          'first_order_delay, rotary_joint'):
        device_from_settings({'device': 'stepper'})
    with pytest.raises(ConfigError, match="'laser_position_m': not a setting of this device"):
        device_from_settings({**FIRST_ORDER, 'laser_position_m': 0.02})
    with pytest.raises(ConfigError, match="'time_constant_s' must be in"):
        device_from_settings({**FIRST_ORDER, 'time_constant_s': 0.0})


def test_voltages_are_checked_one_per_actuator():
    assert checked_voltages(np.array([1, 2]), 2) == (1.0, 2.0)
    with pytest.raises(ConfigError, match=r"'voltages\[1\]' must be finite"):
        checked_voltages([0.0, math.inf], 2)
