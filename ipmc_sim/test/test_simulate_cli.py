"""The simulate CLI: experiment validation, outputs, and nothing written on bad input."""
import csv
import json
import pathlib
import re
import shutil

import numpy as np
import pytest
import yaml

from ipmc_sim.cli import simulate
from ipmc_sim.experiment import load_experiment
from ipmc_sim.model.errors import ConfigError

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config'



@pytest.fixture
def experiment_dir(tmp_path):
    (tmp_path / 'materials').mkdir()
    shutil.copy(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml', tmp_path / 'materials')
    return tmp_path


def write(folder, **overrides):
    doc = yaml.safe_load((CONFIG / 'simulate_step_3v.yaml').read_text())
    p = doc['simulate']['ros__parameters']
    p.update(duration_s=5.0, output_rate_hz=20.0)
    for key, value in overrides.items():
        section, _, name = key.partition('__')
        if name:
            p[section][name] = value
        elif value is None:
            del p[section]
        else:
            p[section] = value
    path = folder / 'exp.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def test_outputs_match_the_model(experiment_dir, plant, tmp_path):
    out = tmp_path / 'out'
    assert simulate.main(['--config', str(write(experiment_dir)), '--out', str(out)]) == 0
    summary = json.loads((out / 'summary.json').read_text())
    direct = plant.simulate(np.full(100, 3.0), 0.05, blocked_force=True)
    assert summary['samples'] == 100
    assert summary['peak_current_a'] == pytest.approx(direct.current_a.max(), rel=1e-12)
    assert summary['final_tip_displacement_m'] == pytest.approx(direct.tip_displacement_m[-1],
                                                                rel=1e-12)
    assert summary['peak_blocked_force_n'] == pytest.approx(direct.blocked_force_n.max(),
                                                            rel=1e-12)
    assert summary['energy_j'] == pytest.approx(direct.energy_j, rel=1e-12)
    with (out / 'signals.csv').open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 100
    assert float(rows[-1]['current_a']) == pytest.approx(direct.current_a[-1], rel=1e-12)
    assert (out / 'signals.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert not list(out.glob('*.partial'))


@pytest.mark.parametrize('overrides, message', [
    ({'duration_sec': 5.0}, r"unknown key\(s\) \['duration_sec'\]"),
    ({'geometry__length_clamped_m': 0.03}, r"'length_clamped_m' must be in \(0, length_total_m"),
    ({'geometry__width_m': -0.01}, r"'width_m' must be in \(0, 1\] m"),
    ({'output_rate_hz': 'fast'}, r"'output_rate_hz' must be a number in Hz, got 'fast'"),
    ({'input__kind': 'ramp'}, r"'input.kind' must be one of"),
    ({'input__amplitud_v': 1.0}, r"unknown key\(s\) \['input.amplitud_v'\]"),
    ({'laser__position_m': 0.05}, r"'laser.position_m' must be in \(0, 0.019\] m"),
    ({'input__amplitude_v': 3.3}, r"'voltage' must be in \[-3, 3\] V"),
    ({'blocked_force': 'yes'}, r"'blocked_force' must be true or false, got 'yes'"),
    ({'parameters_file': 'missing.yaml'}, r'cannot read parameter file'),
])
def test_bad_experiment_stops_before_writing(experiment_dir, tmp_path, capsys, overrides,
                                             message):
    out = tmp_path / 'out'
    code = simulate.main(['--config', str(write(experiment_dir, **overrides)), '--out', str(out)])
    assert code == 2
    assert not out.exists()

    assert re.search(message, capsys.readouterr().err)


def test_recorded_input_is_held(experiment_dir):
    (experiment_dir / 'rec.csv').write_text('time_s,voltage_v\n0.0,0.5\n1.0,-1.0\n2.5,2.0\n')
    path = write(experiment_dir, input={'kind': 'recorded', 'file': 'rec.csv'})
    v = load_experiment(path).command()
    t = np.arange(100) / 20.0
    np.testing.assert_array_equal(v, np.where(t < 1.0, 0.5, np.where(t < 2.5, -1.0, 2.0)))
    (experiment_dir / 'rec.csv').write_text('time_s,voltage_v\n0.0,0.5\n0.0,1.0\n')
    with pytest.raises(ConfigError, match='time_s must be strictly increasing'):
        load_experiment(path)
    cases = [('time_s,voltage_v\n0.0,0.5\n1.0,1.0,7\n', r'line 3: 3 cells, the header has 2'),
             ('time_s,voltage_v\n0.0,0.5\n1.0\n', r'line 3: 1 cells, the header has 2'),
             ('time_s,voltage_v\n0.0,abc\n', r"line 2: non-numeric time_s or voltage_v"),
             (b'\xff\xfe\x00\x01', 'is not a CSV text file')]
    for text, message in cases:
        target = experiment_dir / 'rec.csv'
        target.write_bytes(text) if isinstance(text, bytes) else target.write_text(text)
        with pytest.raises(ConfigError, match=message):
            load_experiment(path)


def test_other_signal_kinds(experiment_dir):
    stairs = load_experiment(write(experiment_dir, input={
        'kind': 'stairs', 'levels_v': [1.0, -2.0], 'step_duration_s': 2.0})).command()
    assert stairs[0] == 1.0 and stairs[40] == -2.0 and stairs[-1] == -2.0
    pulses = load_experiment(write(experiment_dir, input={
        'kind': 'pulse_train', 'amplitude_v': 3.0, 'period_s': 2.0, 'width_s': 0.5,
        'bipolar': True})).command()
    assert pulses[0] == 3.0 and pulses[15] == 0.0 and pulses[40] == -3.0 and pulses[80] == 3.0


def _with_model_file(folder, entries):
    """The experiment's material file turned into a diagnose model.yaml with `entries`."""
    material = folder / 'materials' / 'nafion_pt_table_2_2.yaml'
    doc = yaml.safe_load(material.read_text())
    doc['augmentations'] = entries
    (folder / 'materials' / 'model.yaml').write_text(yaml.safe_dump(doc))
    return write(folder, parameters_file='materials/model.yaml')


def test_a_diagnosed_model_file_is_simulated_with_its_physics(experiment_dir, plant, tmp_path):
    # Electrolysis: G_F (|V| - V_d) more current on the 3 V step, bending nothing.
    conductance, onset = 0.01, 1.5
    config = _with_model_file(experiment_dir, [{'name': 'electrolysis_current', 'parameters': {
        'conductance_s': conductance, 'decomposition_voltage_v': onset}}])
    out = tmp_path / 'out'
    assert simulate.main(['--config', str(config), '--out', str(out)]) == 0
    summary = json.loads((out / 'summary.json').read_text())
    direct = plant.simulate(np.full(100, 3.0), 0.05, blocked_force=True)
    faradaic = conductance * (3.0 - onset)
    assert summary['augmentations'] == ['electrolysis_current']
    assert summary['final_current_a'] == pytest.approx(direct.current_a[-1] + faradaic,
                                                       rel=1e-12)
    assert summary['energy_j'] == pytest.approx(direct.energy_j + 3.0 * faradaic * 5.0,
                                                rel=1e-12)
    assert summary['final_tip_displacement_m'] == pytest.approx(
        direct.tip_displacement_m[-1], rel=1e-12)


def test_a_bad_augmentation_stops_simulate_before_writing(experiment_dir, tmp_path, capsys):
    config = _with_model_file(experiment_dir, [{'name': 'electrolysis_current', 'parameters': {
        'conductance_s': -1.0, 'decomposition_voltage_v': 1.5}}])
    out = tmp_path / 'out'
    assert simulate.main(['--config', str(config), '--out', str(out)]) == 2
    assert 'augmentations[0].parameters.conductance_s must be in [0, 10]' in \
        capsys.readouterr().err
    assert not out.exists()


def test_a_laser_delay_delays_the_reading_and_is_named_when_there_is_no_laser(
        experiment_dir, tmp_path, capsys):
    entries = [{'name': 'sensor_delay', 'parameters': {'delay_s': 0.5}}]
    config = _with_model_file(experiment_dir, entries)
    doc = yaml.safe_load(config.read_text())
    doc['simulate']['ros__parameters'].pop('laser', None)
    config.write_text(yaml.safe_dump(doc))
    assert simulate.main(['--config', str(config), '--out', str(tmp_path / 'no_laser')]) == 0
    assert 'sensor_delay act(s) on the laser reading only' in capsys.readouterr().err
    # With a laser the reading is the quasi-static one 0.5 s (10 samples at 20 Hz) late.
    config = _with_model_file(experiment_dir, entries)
    doc = yaml.safe_load(config.read_text())
    doc['simulate']['ros__parameters']['laser'] = {'position_m': 0.015}
    config.write_text(yaml.safe_dump(doc))
    assert simulate.main(['--config', str(config), '--out', str(tmp_path / 'laser')]) == 0
    assert capsys.readouterr().err == ''
    with (tmp_path / 'laser' / 'signals.csv').open() as f:
        rows = list(csv.DictReader(f))
    exp = load_experiment(config)
    plain = exp.plant().simulate(exp.command(), 0.05)
    reading = np.array([float(r['sensor_displacement_m']) for r in rows])
    np.testing.assert_allclose(reading[10:], plain.sensor_m[:-10], rtol=1e-9)
    assert np.all(reading[:10] == plain.sensor_m[0])
