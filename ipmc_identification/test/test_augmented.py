"""The augmentations of a diagnosed model file, applied sample by sample by the simulated rig
(model/augmented.py), against the diagnosis library's own whole-recording forms
(diagnosis/augmentations.py), and against simulate's whole-run form
(model/augmented.py: simulate_augmented): implementations of each equation that must
agree."""
import math
import pathlib

from ipmc_recordings.recording import Recording, RecordingInfo
import numpy as np
import pytest
import yaml

from ipmc_common.errors import ConfigError
from ipmc_common.geometry import Geometry
from ipmc_identification.calibration.predictions import RecordingModel
from ipmc_identification.diagnosis.augmentations import LIBRARY
from ipmc_identification.diagnosis.nominal import NominalRun
from ipmc_sim import inputs
from ipmc_sim.model.augmented import (
    OPTIONAL,
    AugmentationEntry,
    SampleAugmentations,
    augmentation_from_mapping,
    augmentations_from_list,
    load_model,
    simulate_augmented,
)
from ipmc_sim.model.driver import dead_band
from ipmc_sim.model.parameters import load_parameters, parameters_to_mapping
from ipmc_sim.model.plant import Plant
from ipmc_sim.model.sensor import LaserSensor
from ipmc_sim.rig import SimulatedRig, rig_from_settings

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config'
GEOMETRY = Geometry(0.024, 0.005, 0.010, 0.0007)
LASER_M, PERIOD = 0.017, 0.1
CASES = {   # library key -> parameter values
    'dehydration_drift': (2e-3, 20.0, 1.1),
    'dehydration_drift/through the polymer': (2e-3, 20.0, 1.1, 0.8),
    'direction_asymmetry/by voltage sign': (1.0, 0.6),
    'direction_asymmetry/by bending direction': (1.2, 0.7),
    'electrode_resistance_strain/resistance in proportion to strain': (300.0, 0.5, 0.7),
    'electrode_resistance_strain/paths lost exponentially with strain': (300.0, 0.5, 0.7),
    'electrolysis_current/linear above its onset': (0.01, 1.5),
    'electrolysis_current/Tafel kinetics behind a resistance': (0.05, 0.12, 1e-4),
    'beam_inertia': (0.8, 0.3),
    'sensor_delay/transport delay': (0.25,),
    'sensor_delay/first-order lag': (0.25,),
    'driver_current_limit/hard limit': (0.2,),    # the stair's steps draw up to 0.5 A
    'driver_current_limit/output resistance': (2.0,),   # 0.5 A: 1 V less at the strip
    'driver_dead_band': (0.4, 0.1),     # width, knee [V]
}


def _rig_recording(params, entries):
    """A stair step with both signs, driven through the rig, as a recording."""
    v = inputs.Stairs((2.0, -2.5, 3.0, 0.0, -1.0), 6.0).sample(30.0, 1.0 / PERIOD)
    # Extrapolating, as the diagnosis's runs do: a current-limited driver may hold more
    # than the command (against a charged strip's discharge), so both have the same rails.
    plant = Plant(GEOMETRY, params, sensor=LaserSensor(LASER_M, 0.0), allow_extrapolation=True)
    rig = SimulatedRig(plant, PERIOD, augmentations=SampleAugmentations(entries))
    samples = [rig.sample] + [rig.advance((vk,)) for vk in v[:-1]]
    info = RecordingInfo(condition='free', sample_rate_hz=1.0 / PERIOD, geometry=GEOMETRY,
                         laser_position_m=LASER_M, current_sampled='before_switch')
    # The command only, as many loggers record: a driver's sag is then not in the input.
    recording = Recording.of(np.arange(v.size) * PERIOD, info, voltage_command_v=v,
                             current_a=np.array([s.current_a for s in samples]),
                             displacement_m=np.array([s.displacement_m for s in samples]))
    return v, RecordingModel.of('rig', recording)


@pytest.mark.parametrize('key', CASES)
def test_the_rig_applies_each_augmentation_as_the_diagnosis_fits_it(params, key):
    aug = LIBRARY[key]
    values = CASES[key]
    entry = AugmentationEntry(aug.name, aug.parameters_of(values), aug.variant)
    v, with_it = _rig_recording(params, (entry,))
    _, without = _rig_recording(params, ())
    run = NominalRun(with_it, params, 0.0)
    expected = dict(run.channels)
    expected.update(aug.apply(run, np.array(values)))
    for channel in aug.channels:
        if channel not in with_it.measured:
            continue
        got = with_it.measured[channel]
        np.testing.assert_allclose(got, expected[channel], rtol=1e-6,
                                   atol=1e-9 * np.max(np.abs(got)), err_msg=channel)
        # and it changed the reading, by more than a rounding error
        change = np.max(np.abs(got - without.measured[channel]))
        assert change > 0.01 * np.max(np.abs(got)), channel


def test_the_nominal_runs_voltage_is_the_one_it_simulates(params):
    # Worked out without the run (an augmentation on another voltage does not pay for it),
    # it must be what the run applied. (The rails, 10 V, are beyond where the model holds.)
    v = np.r_[np.linspace(-3.0, 3.0, 50), np.zeros(10)]
    info = RecordingInfo(condition='free', sample_rate_hz=1.0 / PERIOD, geometry=GEOMETRY,
                         laser_position_m=LASER_M)
    model = RecordingModel.of('rails', Recording.of(np.arange(v.size) * PERIOD, info,
                                                    voltage_v=v, displacement_m=0.0 * v))
    run = NominalRun(model, params, 0.0)
    np.testing.assert_array_equal(run.voltage_v, run.result.voltage_v)


@pytest.mark.parametrize('key', CASES)
def test_a_whole_run_gets_what_the_rig_gives_sample_by_sample(params, key):
    # simulate's form (the batch circuit, coupling and beam, the laser path run over the
    # series) against the rig's (model/held_sample.py, one held sample at a time).
    aug = LIBRARY[key]
    entry = AugmentationEntry(aug.name, aug.parameters_of(CASES[key]), aug.variant)
    extra = SampleAugmentations((entry,))
    v = inputs.Stairs((2.0, -2.5, 3.0, 0.0, -1.0), 6.0).sample(30.0, 1.0 / PERIOD)
    plant = Plant(GEOMETRY, params, sensor=LaserSensor(LASER_M, 0.0), allow_extrapolation=True)
    rig = SimulatedRig(plant, PERIOD, augmentations=extra)
    samples = [rig.sample] + [rig.advance((vk,)) for vk in v[:-1]]
    whole = simulate_augmented(plant, v, PERIOD, extra)
    plain = plant.simulate(v, PERIOD)
    # The rig reads at t_k what was held over the sample before: the voltage held, the
    # current at its end (before the switch), the reading and the tip angle at t_k.
    pairs = {'voltage': ([s.applied_voltage_v for s in samples[1:]], whole.voltage_v[:-1],
                         plain.voltage_v[:-1]),
             'current': ([s.current_a for s in samples[1:]], whole.current_before_switch_a[1:],
                         plain.current_before_switch_a[1:]),
             'reading': ([s.displacement_m for s in samples], whole.sensor_m, plain.sensor_m),
             'tip angle': ([s.tip_angle_rad for s in samples], whole.tip_angle_rad,
                           plain.tip_angle_rad)}
    changed = []
    for name, (rig_values, batch, nominal) in pairs.items():
        rig_values = np.array(rig_values)
        np.testing.assert_allclose(batch, rig_values, rtol=1e-6,
                                   atol=1e-9 * np.max(np.abs(rig_values)), err_msg=name)
        if np.max(np.abs(batch - nominal)) > 0.01 * np.max(np.abs(batch)):
            changed.append(name)
    assert changed, 'the augmentation changed nothing the rig reports'
    np.testing.assert_allclose(whole.power_w, whole.voltage_v * whole.current_a)
    assert np.array_equal(whole.clipped, whole.voltage_v != v)


@pytest.mark.parametrize('variant', ['resistance in proportion to strain',
                                     'paths lost exponentially with strain'])
def test_a_blocked_strip_cracks_by_its_own_strain_in_the_library_and_in_simulate(params,
                                                                                 variant):
    # The library on a blocked recording and simulate's blocked force, with the blocked
    # strain ratio r: the two agree, and r acts on the force only.
    aug = LIBRARY[f'electrode_resistance_strain/{variant}']
    v = inputs.Stairs((2.0, -2.5, 3.0, 0.0, -1.0), 6.0).sample(30.0, 1.0 / PERIOD)
    t = np.arange(v.size) * PERIOD
    info = RecordingInfo(condition='blocked', sample_rate_hz=1.0 / PERIOD, geometry=GEOMETRY)
    model = RecordingModel.of('blocked', Recording.of(t, info, voltage_v=v,
                                                      force_n=np.zeros(v.size)))
    run = NominalRun(model, params, 0.0)
    plant = Plant(GEOMETRY, params, sensor=LaserSensor(LASER_M, 0.0), allow_extrapolation=True)
    forces, readings = {}, {}
    for ratio in (1.0, 0.4):
        values = (300.0, ratio, 0.7)
        extra = SampleAugmentations((AugmentationEntry(aug.name, aug.parameters_of(values),
                                                       aug.variant),))
        whole = simulate_augmented(plant, v, PERIOD, extra, blocked_force=True)
        library = aug.apply(run, np.array(values))['force_n']
        # The library's force comes from its tabulated F(M) (error below 1e-10 of F).
        np.testing.assert_allclose(whole.blocked_force_n[model.grid_index], library,
                                   rtol=1e-6, atol=1e-9 * np.max(np.abs(library)))
        forces[ratio], readings[ratio] = library, whole.sensor_m
    assert np.max(np.abs(forces[0.4])) > 1.02 * np.max(np.abs(forces[1.0]))   # less lost
    np.testing.assert_array_equal(readings[0.4], readings[1.0])                # free: same


def test_a_model_file_from_before_the_blocked_ratio_loads_with_ratio_one():
    # ... and from before the current share, with the stress alone lowered (share 0).
    entry = augmentation_from_mapping({'name': 'electrode_resistance_strain',
                                       'variant': 'resistance in proportion to strain',
                                       'parameters': {'strain_sensitivity': 50.0}}, 'old')
    assert entry.values == {'strain_sensitivity': 50.0, 'blocked_strain_ratio': 1.0,
                            'current_share': 0.0}


def test_a_model_file_from_before_the_tafel_form_loads_as_the_linear_branch():
    entry = augmentation_from_mapping({'name': 'electrolysis_current', 'parameters': {
        'conductance_s': 0.01, 'decomposition_voltage_v': 1.5}}, 'old')
    assert entry.variant == 'linear above its onset'
    assert entry['tafel_slope_v'] == 0.0


@pytest.mark.parametrize('key', LIBRARY)
def test_whatever_diagnose_can_fit_a_model_file_accepts(key):
    # Every library member at both ends of its fitting range loads as a model file entry
    # (with the values of what it does not fit that keep the physics as fitted).
    aug = LIBRARY[key]
    for values in (aug.low, aug.high):
        entry = augmentation_from_mapping({'name': aug.name, 'variant': aug.variant,
                                           'parameters': aug.parameters_of(values)}, key)
        assert entry.values == {**OPTIONAL.get(aug.name, {}), **aug.parameters_of(values)}


def test_no_augmentation_leaves_the_rig_as_it_was(params):
    plant = Plant(GEOMETRY, params, sensor=LaserSensor(LASER_M, 0.0))
    a, b = SimulatedRig(plant, PERIOD), SimulatedRig(plant, PERIOD, augmentations=None)
    for vk in (1.0, 2.0, -3.0, 0.5):
        assert a.advance((vk,)) == b.advance((vk,))


def _model_file(tmp_path, params, entries, name='model.yaml'):
    mapping = parameters_to_mapping(params, 'test')
    mapping['augmentations'] = entries
    path = tmp_path / name
    path.write_text(yaml.safe_dump(mapping, sort_keys=False))
    return path


def test_a_model_file_drives_the_rig_and_only_the_rig(params, tmp_path):
    path = _model_file(tmp_path, params, [
        {'name': 'direction_asymmetry', 'variant': 'by bending direction',
         'parameters': {'gain_positive': 1.0, 'gain_negative': 0.5},
         'std_error': {'gain_positive': 0.0, 'gain_negative': None}}])
    loaded, entries = load_model(path)
    assert loaded == params and entries[0].variant == 'by bending direction'
    assert math.isnan(entries[0].std_error['gain_negative'])
    rig = rig_from_settings({'parameters_file': str(path)})
    up = [rig.advance((1.0,)).displacement_m for _ in range(100)][-1]
    rig.reset()
    down = [rig.advance((-1.0,)).displacement_m for _ in range(100)][-1]
    assert down / up == pytest.approx(-0.5, rel=0.02)       # 3 um laser steps on ~1 mm
    with pytest.raises(ConfigError, match='applied by simulate and the simulated rig only'):
        load_parameters(path)
    # A mode or a delay set twice (by the file and by the rig's settings) is refused.
    both = _model_file(tmp_path, params, [{'name': 'beam_inertia', 'parameters': {
        'frequency_hz': 2.0, 'damping_ratio': 0.2}}], 'mode.yaml')
    with pytest.raises(ConfigError, match="beam_inertia augmentation and 'beam_dynamics"):
        rig_from_settings({'parameters_file': str(both), 'beam_dynamics': 'first_mode'})


@pytest.mark.parametrize('entries, message', [
    ([{'name': 'magic', 'parameters': {}}], r"augmentations\[0\].name: unknown augmentation "
                                            r"'magic'; accepted: dehydration_drift"),
    ([{'name': 'direction_asymmetry', 'parameters': {'gain_positive': 1, 'gain_negative': 1}}],
     r"augmentations\[0\].variant: direction_asymmetry needs one of 'by voltage sign'"),
    ([{'name': 'electrolysis_current', 'variant': 'Butler', 'parameters': {
        'conductance_s': 0.01, 'decomposition_voltage_v': 1.5}}],
     r"augmentations\[0\].variant: electrolysis_current needs one of 'linear above its "
     r"onset', 'Tafel kinetics behind a resistance', got 'Butler'"),
    ([{'name': 'sensor_delay', 'parameters': {'delay_s': -0.1}}],
     r"augmentations\[0\].parameters.delay_s must be in \[0, 10\], got -0.1"),
    ([{'name': 'sensor_delay', 'parameters': {'delay': 0.1}}],
     r"augmentations\[0\].parameters: sensor_delay takes exactly \['delay_s', 'lag_s'\]"),
    ([{'name': 'sensor_delay', 'parameters': {'delay_s': 0.1}}] * 2,
     r"\['sensor_delay'\] given more than once"),
    ({'name': 'sensor_delay'}, "'augmentations' must be a list"),
])
def test_bad_augmentations_are_named(entries, message):
    with pytest.raises(ConfigError, match=message):
        augmentations_from_list(entries, 'model.yaml')


def test_a_plain_material_file_has_no_augmentations():
    params, entries = load_model(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml')
    assert entries == () and params == load_parameters(
        CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml')


def test_a_rounded_knee_is_the_hyperbola_on_the_sharp_bands_lines():
    # Written as the hyperbola it is: y (y - x) = knee^2 / 4 with x = |V| - w, its
    # asymptotes the sharp band's 0 and |V| - w, shifted to 0 V at 0 V; odd in V.
    width, knee = 0.3, 0.08
    v = np.linspace(-3.0, 3.0, 601)
    got = dead_band(v, width, knee)
    assert dead_band(np.array([0.0]), width, knee)[0] == 0.0
    y = np.abs(got) + 0.5 * (np.hypot(width, knee) - width)
    x = np.abs(v) - width
    np.testing.assert_allclose(y * (y - x), knee ** 2 / 4, rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(np.sign(got), np.sign(v))
    assert np.all(np.diff(got) > 0)
    # Never farther than knee / 2 from the sharp band, and knee 0 is the sharp band.
    sharp = np.sign(v) * np.maximum(np.abs(v) - width, 0.0)
    assert np.max(np.abs(got - sharp)) <= knee / 2
    np.testing.assert_array_equal(dead_band(v, width, 0.0), sharp)


def test_a_dead_band_in_a_model_file_runs_the_same_in_simulate_and_in_the_rig(params, tmp_path):
    # Beside the library's form (the tests above): the batch form against the rig's, and
    # both against the plain model given the banded voltage sign(V) (|V| - w), 0 within
    # +-w, written out here, which is what the strip sees.
    width = 0.4
    path = _model_file(tmp_path, params, [{'name': 'driver_dead_band',
                                           'parameters': {'width_v': width}}])
    _, entries = load_model(path)
    extra = SampleAugmentations(entries)
    v = np.r_[inputs.Stairs((2.0, -2.5, 0.3, 3.0, 0.0, -1.0), 5.0).sample(30.0, 1.0 / PERIOD),
              0.35 * np.sin(np.arange(40) * 0.3)]
    plant = Plant(GEOMETRY, params, sensor=LaserSensor(LASER_M, 0.0), allow_extrapolation=True)
    rig = SimulatedRig(plant, PERIOD, augmentations=extra)
    samples = [rig.sample] + [rig.advance((vk,)) for vk in v[:-1]]
    whole = simulate_augmented(plant, v, PERIOD, extra)
    seen = np.where(np.abs(v) <= width, 0.0, v - width * np.sign(v))
    banded = plant.simulate(seen, PERIOD)
    reading = np.array([s.displacement_m for s in samples])
    np.testing.assert_allclose(whole.sensor_m, reading, rtol=1e-6, atol=1e-9 * np.max(reading))
    np.testing.assert_allclose(whole.sensor_m, banded.sensor_m, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(whole.current_a, banded.current_a, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose([s.current_a for s in samples[1:]],
                               whole.current_before_switch_a[1:], rtol=1e-6, atol=1e-12)
    # The driver's output is what both report, and the band changed what the strip did.
    assert np.array_equal(whole.voltage_v, v)
    assert [s.applied_voltage_v for s in samples[1:]] == list(v[:-1])
    assert np.max(np.abs(whole.sensor_m - plant.simulate(v, PERIOD).sensor_m)) > \
        0.05 * np.max(np.abs(whole.sensor_m))
    np.testing.assert_allclose(whole.power_w, whole.voltage_v * whole.current_a)
    # Set twice (file and settings), or with a current limit, it is refused.
    with pytest.raises(ConfigError, match="driver_dead_band and 'dead_band_v' both set"):
        rig_from_settings({'parameters_file': str(path), 'dead_band_v': 0.2})
    limit = (AugmentationEntry('driver_current_limit', {'current_limit_a': 0.2}),)
    with pytest.raises(ConfigError, match='driver_current_limit and .*dead.band together'):
        SampleAugmentations(entries + limit)
    with pytest.raises(ConfigError, match='driver_current_limit and .*dead.band.* together'):
        SimulatedRig(plant, PERIOD, augmentations=SampleAugmentations(limit), dead_band_v=0.2)
