"""SimulatedRig, stepped sample by sample, against the batch simulation of the same input."""
import pathlib

import numpy as np
import pytest

from ipmc_common.geometry import Geometry
from ipmc_sim import inputs
from ipmc_sim.model.driver import VoltageDriver
from ipmc_sim.model.errors import ConfigError
from ipmc_sim.model.plant import Plant
from ipmc_sim.model.sensor import LaserSensor
from ipmc_sim.rig import SimulatedRig, rig_from_settings

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config'



def test_rig_readings_equal_the_batch_simulation(params):
    # Samples read at t_k+1 with V_k still held equal the batch output at k+1 wherever the
    # input did not switch there (the batch reports values just after a switch).
    geo = Geometry(0.035, 0.005, 0.010, 0.0002)
    plant = Plant(geo, params, sensor=LaserSensor(0.028))
    v = inputs.Stairs((1.0, -2.0, 3.0, 0.0, 2.0), 1.0).sample(5.0, 10.0)
    batch = plant.simulate(v, 0.1)
    rig = SimulatedRig(plant, 0.1)
    readings = [rig.advance((vk,)) for vk in v[:-1]]
    held = np.flatnonzero(v[1:] == v[:-1]) + 1          # k + 1 with V_k+1 = V_k
    got = np.array([readings[k - 1].displacement_m for k in held])
    np.testing.assert_allclose(got, batch.sensor_m[held], rtol=1e-9, atol=1e-15)
    assert [r.sequence for r in readings] == list(range(1, v.size))
    assert readings[-1].applied_voltage_v == v[-2]


def test_rig_current_is_the_batch_current_before_each_switch(params):
    # The rig reads its current before the next command is applied: at every sample,
    # switches included, that is the batch's current_before_switch_a (which at a switch
    # differs from current_a by the capacitors' charging jump, here up to 0.4 A).
    geo = Geometry(0.024, 0.005, 0.010, 0.0007)
    plant = Plant(geo, params, sensor=LaserSensor(0.017))
    v = np.r_[inputs.Stairs((1.0, -2.0, 3.0, 0.0, 2.0), 1.0).sample(5.0, 10.0),
              2.0 * np.sin(np.arange(30) * 0.3)]
    batch = plant.simulate(v, 0.1)
    rig = SimulatedRig(plant, 0.1)
    currents = [rig.sample.current_a] + [rig.advance((vk,)).current_a for vk in v[:-1]]
    np.testing.assert_allclose(currents, batch.current_before_switch_a, rtol=1e-9,
                               atol=1e-15)
    switched = np.flatnonzero(np.diff(v) != 0) + 1
    assert np.max(np.abs(batch.current_a - batch.current_before_switch_a)[switched]) > 0.1


def test_reset_restarts_rest_with_fresh_noise_but_not_the_sequence(params):
    settings = {'parameters_file': str(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml'),
                'laser_noise_m': 5e-6, 'seed': 3}
    rig = rig_from_settings(settings)
    first = np.array([rig.advance((2.0,)).displacement_m for _ in range(20)])
    rig.reset()
    assert rig.sequence == 20 and rig.sample.applied_voltage_v == 0.0
    again = np.array([rig.advance((2.0,)).displacement_m for _ in range(20)])
    # Same physics (the means agree within the noise), independent noise (IFT needs it)...
    assert abs(np.mean(again - first)) < 5 * 5e-6 * np.sqrt(2 / 20)
    assert np.std(again - first) > 5e-6        # sqrt(2) x 5 um if independent, 0 if not
    # ... and a new rig with the same seed replays the same series of experiments.
    replay = rig_from_settings(settings)
    assert [replay.advance((2.0,)).displacement_m for _ in range(20)] == list(first)
    replay.reset()
    assert [replay.advance((2.0,)).displacement_m for _ in range(20)] == list(again)


def test_current_noise_is_white_of_its_deviation_and_leaves_the_laser_as_it_was(params):
    # The same experiment on the same seed with and without 0.2 mA of current noise (the
    # rig's, issue 11): the difference of the currents is the noise alone. 2000 samples
    # put its standard deviation within 1.6% (sigma / sqrt(2N)) of 0.2 mA and its mean
    # within 4.5 uA (sigma / sqrt(N)); 10% and 4 of those leave room for one draw.
    settings = {'parameters_file': str(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml'),
                'laser_noise_m': 5e-6, 'seed': 3}
    plain, noisy = rig_from_settings(settings), rig_from_settings({**settings,
                                                                   'current_noise_a': 2e-4})
    v = np.tile(np.repeat([2.0, -1.0, 0.0, 3.0], 25), 20)
    a = [plain.advance((vk,)) for vk in v]
    b = [noisy.advance((vk,)) for vk in v]
    noise = np.array([y.current_a - x.current_a for x, y in zip(a, b)])
    assert abs(np.std(noise) / 2e-4 - 1.0) < 0.1
    assert abs(np.mean(noise)) < 4 * 2e-4 / np.sqrt(v.size)
    # white: the lag-1 autocorrelation within 4 / sqrt(N) of 0
    assert abs(np.corrcoef(noise[1:], noise[:-1])[0, 1]) < 4 / np.sqrt(v.size)
    assert [x.displacement_m for x in a] == [y.displacement_m for y in b]
    with pytest.raises(ConfigError, match=r"'current_noise_a' must be in \[0, 1\]"):
        rig_from_settings({**settings, 'current_noise_a': -1e-3})


def test_rig_settings_are_checked():
    with pytest.raises(ConfigError, match='unknown rig setting.*lazer'):
        rig_from_settings({'lazer_position_m': 0.01})
    with pytest.raises(ConfigError, match="'medium' must be one of water, air"):
        rig_from_settings({'medium': 'oil'})
    with pytest.raises(ConfigError, match=r"'dead_band_v' must be in \[0, 1\.5\) V \(below the "
                       r"driver limit\), got 1.5"):
        rig_from_settings({'dead_band_v': 1.5, 'driver_limit_v': 1.5})


def test_a_dead_band_rig_moves_as_the_plain_rig_on_the_command_less_the_band(params):
    # Behind a 0.3 V dead band the strip sees sign(V) (|V| - 0.3) (0 within +-0.3 V), which
    # a rig without it is given directly; the dead-band rig still reports the driver output,
    # so a controller does not take the band for a limit. Beyond the rails, the rails' 3 V.
    geo = Geometry(0.035, 0.005, 0.010, 0.0002)
    def rig(band):
        return SimulatedRig(Plant(geo, params, driver=VoltageDriver(3.0),
                                  sensor=LaserSensor(0.028)), 0.1, dead_band_v=band)
    banded, plain = rig(0.3), rig(0.0)
    commands = np.r_[np.full(10, 0.25), np.full(10, 1.3), np.full(10, -2.0), np.full(5, -0.1),
                     np.full(10, 2.9)]
    seen = np.where(np.abs(commands) <= 0.3, 0.0, commands - 0.3 * np.sign(commands))
    got = [banded.advance((v,)) for v in commands]
    want = [plain.advance((v,)).displacement_m for v in seen]
    assert [s.displacement_m for s in got[:10]] == [0.0] * 10       # no motion within the band
    np.testing.assert_allclose([s.displacement_m for s in got], want, rtol=1e-12, atol=0.0)
    assert [s.applied_voltage_v for s in got] == list(commands)
    assert abs(want[19]) > 1e-4                                       # it does move beyond it
    assert rig(0.3).advance((5.0,)).applied_voltage_v == 3.0


@pytest.mark.parametrize('volts', [2.0, -1.5, 0.0, -0.0, 5.0, -7.0, 3.05, np.float64(1.25)])
def test_a_float_command_takes_the_same_sample_as_the_array_checked_one(params, volts):
    # hold_sample's plain-float path for a finite command (clipped to the driver's 3.4 V,
    # within or beyond the identified 3 V) against the array path it skips (an array
    # command takes it): the same state and outputs to the last bit.
    from ipmc_sim.model.held_sample import hold_sample
    from ipmc_sim.model.plant import PlantState
    plant = Plant(Geometry(0.035, 0.005, 0.010, 0.0002), params, driver=VoltageDriver(3.4),
                  allow_extrapolation=True)
    state = hold_sample(plant, PlantState(), 1.0, 0.3).state
    fast, plain = hold_sample(plant, state, volts, 0.1), hold_sample(plant, state,
                                                                      np.array(volts), 0.1)
    assert (fast.voltage_v, fast.current_a, fast.stress_pa, fast.moment_nm) == \
        (plain.voltage_v, plain.current_a, plain.stress_pa, plain.moment_nm)
    for a, b in zip((fast.state.clamped_v, fast.state.beam_v, fast.state.coupling),
                    (plain.state.clamped_v, plain.state.beam_v, plain.state.coupling)):
        assert np.array_equal(a, b)


def test_a_command_the_checks_refuse_is_refused_on_the_float_path_too(params):
    from ipmc_sim.model.errors import ExtrapolationError
    from ipmc_sim.model.held_sample import hold_sample
    from ipmc_sim.model.plant import PlantState
    plant = Plant(Geometry(0.035, 0.005, 0.010, 0.0002), params, driver=VoltageDriver(5.0))
    with pytest.raises(ConfigError, match="'voltage' command must be finite"):
        hold_sample(plant, PlantState(), float('nan'), 0.1)
    with pytest.raises(ExtrapolationError, match="'voltage' must be in \\[-3, 3\\] V"):
        hold_sample(plant, PlantState(), 4.0, 0.1)       # beyond Table 2.2's 3 V
