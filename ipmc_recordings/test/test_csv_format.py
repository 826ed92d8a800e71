"""The CSV import format ipmc-csv-1: every error named by file and line, nothing dropped, and
CSV -> bag -> CSV giving back the same numbers."""
import math
import pathlib
import re

from ipmc_recordings.bag_recording import read_bag_recording, write_recording_bag
from ipmc_recordings.bags import typestore_with
from ipmc_recordings.csv_format import read_csv_recording, write_csv_recording
import numpy as np
import pytest
import yaml

from ipmc_common.errors import ConfigError

REPO = pathlib.Path(__file__).resolve().parents[2]
SHARE = REPO / 'ros2_ws' / 'install' / 'ipmc_interfaces' / 'share' / 'ipmc_interfaces'

YAML = {'recording': {
    'format': 'ipmc-csv-1', 'sample_rate_hz': 100.0,
    'geometry': {'length_total_m': 0.024, 'length_clamped_m': 0.005, 'width_m': 0.010,
                 'thickness_m': 0.0007},
    'laser_position_m': 0.017, 'condition': 'free', 'medium': 'water',
    'started_at': '2026-12-01T10:15:00Z', 'description': '3 V step, sample B'}}
HEADER = 'time_s,voltage_command_v,current_a,displacement_m,force_n,temperature_c'


def rows(n=6):
    return [f'{0.01 * k:.2f},3.0,{1e-3 * (6 - k):g},{1e-5 * k:g},,{21.5 + 0.1 * k:g}'
            for k in range(n)]


def write(tmp_path, lines=None, header=HEADER, **changes):
    """NAME.yaml and NAME.csv in tmp_path; `changes` edit recording: (None deletes a key)."""
    document = yaml.safe_load(yaml.safe_dump(YAML))
    for key, value in changes.items():
        if value is None:
            del document['recording'][key]
        else:
            document['recording'][key] = value
    (tmp_path / 'step.yaml').write_text(yaml.safe_dump(document, sort_keys=False))
    (tmp_path / 'step.csv').write_text('\n'.join([header] + (rows() if lines is None
                                                             else lines)) + '\n')
    return tmp_path / 'step'


def test_a_valid_recording_reads_with_its_metadata(tmp_path):
    recording, warnings = read_csv_recording(write(tmp_path))
    assert len(recording) == 6
    np.testing.assert_array_equal(recording.time_s, [0.0, 0.01, 0.02, 0.03, 0.04, 0.05])
    np.testing.assert_array_equal(recording.voltage_command_v, 3.0)
    assert np.isnan(recording.voltage_v).all()            # the logger never measured it
    np.testing.assert_array_equal(recording.input_voltage_v, 3.0)  # so the command is input
    assert np.isnan(recording.force_n).all()               # empty cells: not measured
    assert not recording.measured('force_n') and recording.measured('current_a')
    np.testing.assert_allclose(recording.extra['temperature_c'], 21.5 + 0.1 * np.arange(6))
    assert warnings == [f"'{tmp_path / 'step.csv'}': unknown column 'temperature_c' kept"]
    info = recording.info
    assert (info.condition, info.medium, info.laser_position_m) == ('free', 'water', 0.017)
    assert info.geometry.length_beam_m == pytest.approx(0.019)
    assert info.started_at == '2026-12-01T10:15:00Z' and len(info.source_sha256) == 64


@pytest.mark.parametrize('lines, message', [
    (rows(3) + ['0.03,3.0,abc,0.0,,21'], r"step.csv', line 5: column 'current_a' is not a "
                                         r"number: 'abc'"),
    (rows(3) + ['0.02,3.0,0.001,0.0,,21'], r"step.csv', line 5: time_s must increase "
                                           r"strictly, got 0.02 after 0.02"),
    (rows(2) + ['0.02,3.0,0.001,nan,,21'], r"step.csv', line 4: 'displacement_m' is "
                                           r"required, got 'nan'"),
    (rows(2) + ['0.02,,0.001,0.0,,21'], r"step.csv', line 4: no voltage"),
    (rows(2) + ['0.02,3.0,0.001'], r"step.csv', line 4: 3 cells, the header has 6"),
    ([], r"step.csv': no samples after the header"),
])
def test_a_bad_row_is_named_by_its_line(tmp_path, lines, message):
    with pytest.raises(ConfigError, match=message):
        read_csv_recording(write(tmp_path, lines))


@pytest.mark.parametrize('header, message', [
    ('time_s,voltage_command_v,displacement_m', r"line 1: missing required column "
                                                r"'current_a'"),
    ('time_s,current_a,displacement_m', r'line 1: needs a voltage column'),
    ('time_s,voltage_v,current_a,current_a,displacement_m', r'line 1: a column name appears '
                                                           r'twice'),
])
def test_a_bad_header_is_named(tmp_path, header, message):
    with pytest.raises(ConfigError, match=message):
        read_csv_recording(write(tmp_path, ['0.0,1.0,0.0,0.0,0.0'][:0], header=header))


@pytest.mark.parametrize('changes, message', [
    ({'laser_position_m': None}, r"missing key 'recording.laser_position_m'"),
    ({'format': 'ipmc-csv-2'}, r"line 4: 'recording.format' must be 'ipmc-csv-1'"),
    ({'geometry': {'length_total_m': 0.024, 'length_clamped_m': 0.030, 'width_m': 0.01,
                   'thickness_m': 0.0007}}, r"'recording.geometry' is out of range"),
    ({'geometry': {'length_total_m': 0.024}}, r"'recording.geometry' must be a mapping of "
                                              r'exactly'),
    ({'laser_position_m': 0.05}, r"'recording.laser_position_m' must be in \(0, L_B = "
                                 r'0.019\] m'),
    ({'condition': 'clamped'}, r"'recording.condition' must be one of free, blocked"),
    ({'sample_rate_hz': -5}, r"'recording.sample_rate_hz' must be in \(0, 1e6\] Hz"),
    ({'started_at': 'yesterday'}, r"'recording.started_at' must be an ISO 8601 time"),
    ({'gain': 3}, r"'recording.gain' is not a key of ipmc-csv-1"),
    ({'current_sampled': 'later'}, r"'recording.current_sampled' must be one of after_switch, "
                                   r'before_switch'),
])
def test_a_bad_metadata_key_is_named(tmp_path, changes, message):
    with pytest.raises(ConfigError, match=r"step.yaml'.*" + message) as raised:
        read_csv_recording(write(tmp_path, **changes))
    line = re.search(r'line (\d+)', str(raised.value))
    if line:                               # the line named is the key's own
        key = re.search(r"'recording\.(\w+)'", str(raised.value)).group(1)
        text = (tmp_path / 'step.yaml').read_text().splitlines()[int(line.group(1)) - 1]
        assert text.strip().startswith(f'{key}:')


def test_a_gap_is_a_warning_with_where_and_nothing_is_filled_in(tmp_path):
    lines = rows(3) + ['0.05,3.0,0.001,0.0,,21', '0.06,3.0,0.001,0.0,,21']
    recording, warnings = read_csv_recording(write(tmp_path, lines))
    assert len(recording) == 5                              # no sample interpolated
    gaps = [w for w in warnings if ': a gap of' in w]
    assert gaps == [f"'{tmp_path / 'step.csv'}', line 5: a gap of 0.03 s (3.0 periods) "
                    'before t = 0.05 s']


@pytest.fixture(scope='module')
def store():
    if not SHARE.exists():
        pytest.skip('workspace not built (ros2_ws/setup.sh)')
    return typestore_with([SHARE])


def random_recording(tmp_path):
    """A recording with every kind of cell: measured and NaN voltages, force with holes,
    numbers that need all 17 digits, an unknown column."""
    rng = np.random.default_rng(7)
    n = 200
    t = np.cumsum(rng.uniform(0.009, 0.011, n))
    columns = {'time_s': t, 'voltage_v': rng.uniform(-3, 3, n),
               'voltage_command_v': rng.uniform(-3, 3, n), 'current_a': rng.normal(0, 1e-2, n),
               'displacement_m': rng.normal(0, 1e-3, n), 'force_n': rng.normal(0, 1e-3, n),
               'joint_angle_rad': rng.normal(0, 1, n), 'reference_m': rng.normal(0, 1e-3, n),
               'humidity': rng.uniform(0, 1, n)}
    columns['voltage_v'][::7] = math.nan
    columns['force_n'][::3] = math.nan
    lines = [','.join(repr(float(columns[c][k])) for c in columns) for k in range(n)]
    return write(tmp_path, lines, header=','.join(columns)), columns


def test_csv_to_bag_to_csv_gives_the_same_numbers(tmp_path, store):
    stem, columns = random_recording(tmp_path)
    recording, _ = read_csv_recording(stem)
    write_recording_bag(recording, tmp_path / 'bag', store, {'recording': YAML['recording'],
                                                            'source_sha256': 'x'})
    back = read_bag_recording(tmp_path / 'bag')
    assert back.info.source == 'csv' and back.info.geometry == recording.info.geometry
    for name, values in columns.items():
        got = back.extra[name] if name == 'humidity' else getattr(back, name)
        # The time column goes through the header stamps, integer nanoseconds after
        # started_at (so within 0.5 ns); everything else is a float64 carried bit for bit.
        if name == 'time_s':
            np.testing.assert_allclose(got, values, rtol=0, atol=1e-9)
        else:
            np.testing.assert_array_equal(got, values)
    write_csv_recording(back, tmp_path / 'again')
    again, _ = read_csv_recording(tmp_path / 'again')
    for name in columns:
        if name != 'humidity':
            np.testing.assert_array_equal(getattr(again, name), getattr(back, name))
    assert yaml.safe_load((tmp_path / 'again.yaml').read_text())['recording']['geometry'] \
        == YAML['recording']['geometry']


def test_import_csv_refuses_bad_input_before_writing_anything(tmp_path, capsys):
    from ipmc_recordings.cli import import_csv
    good = write(tmp_path)
    bad_dir = tmp_path / 'bad'
    bad_dir.mkdir()
    bad = write(bad_dir, rows(2) + ['0.02,3.0,oops,0.0,,21'])
    assert import_csv.main([str(good), str(bad), '--out', str(tmp_path / 'bags')]) == 2
    assert "line 4: column 'current_a' is not a number: 'oops'" in capsys.readouterr().err
    assert not (tmp_path / 'bags').exists()            # not even the good one


def test_import_then_export_gives_back_the_csv_numbers(tmp_path, store):
    from ipmc_recordings.cli import export_csv, import_csv
    stem, _ = random_recording(tmp_path)
    assert import_csv.main([str(stem), '--out', str(tmp_path / 'bags')]) == 0
    assert export_csv.main([str(tmp_path / 'bags' / 'step'), '--out',
                            str(tmp_path / 'out' / 'step')]) == 0
    original, _ = read_csv_recording(stem)
    exported, _ = read_csv_recording(tmp_path / 'out' / 'step')
    assert exported.info.source_sha256 != '' and exported.info.started_at == \
        original.info.started_at
    np.testing.assert_allclose(exported.time_s, original.time_s, rtol=0, atol=1e-9)
    for name in ('voltage_v', 'voltage_command_v', 'current_a', 'displacement_m', 'force_n',
                 'joint_angle_rad', 'reference_m'):
        np.testing.assert_array_equal(getattr(exported, name), getattr(original, name))
    np.testing.assert_array_equal(exported.extra['humidity'], original.extra['humidity'])


def test_when_the_current_was_sampled_is_kept_through_import_and_export(tmp_path, store):
    from ipmc_recordings.cli import export_csv, import_csv
    assert read_csv_recording(write(tmp_path))[0].info.current_sampled == 'after_switch'
    stem = write(tmp_path, current_sampled='before_switch')
    assert import_csv.main([str(stem), '--out', str(tmp_path / 'bags')]) == 0
    assert read_bag_recording(tmp_path / 'bags' / 'step').info.current_sampled == \
        'before_switch'
    assert export_csv.main([str(tmp_path / 'bags' / 'step'), '--out',
                            str(tmp_path / 'out' / 'step')]) == 0
    assert read_csv_recording(tmp_path / 'out' / 'step')[0].info.current_sampled == \
        'before_switch'


def device_run(strips=2, samples=5):
    """A hand-made run of a device of several strips, with NaN where a strip's laser had
    no reading and the last sample's held voltage unknown (as a live bag gives them)."""
    from ipmc_recordings.recording import DeviceRecording, RecordingInfo

    from ipmc_common.geometry import Geometry

    rng = np.random.default_rng(3)
    grid = rng.normal(size=(samples, strips))
    displacement = 1e-3 * grid
    displacement[2, 1] = np.nan
    voltage = 3.0 * np.sign(grid)
    voltage[-1] = np.nan
    info = RecordingInfo(condition='stepper', sample_rate_hz=10.0,
                         geometry=Geometry(0.035, 0.005, 0.010, 0.0002), laser_position_m=0.02,
                         started_at='2026-12-25T10:00:00+00:00', current_sampled='before_switch')
    return DeviceRecording(0.1 * np.arange(samples), 3.0 * np.sign(grid), voltage,
                           0.01 * grid, displacement, np.abs(grid) * 1e-4,
                           np.cumsum(np.abs(grid[:, 0])), info,
                           {'actuator_count': strips, 'steps': 2, 'step_time_s': 8.0})


def test_a_device_run_round_trips_through_ipmc_csv_2(tmp_path):
    from ipmc_recordings.csv_format import csv_format_of, read_device_csv, write_device_csv

    run = device_run()
    write_device_csv(run, tmp_path / 'motor')
    assert csv_format_of(tmp_path / 'motor.yaml') == 'ipmc-csv-2'
    back, warnings = read_device_csv(tmp_path / 'motor')
    assert warnings == []
    for name in ('time_s', 'angle_rad') + run.STRIP_SIGNALS:
        assert np.array_equal(getattr(back, name), getattr(run, name), equal_nan=True), name
    assert (back.program, back.info.condition, back.info.current_sampled) == (
        run.program, 'stepper', 'before_switch')
    header = (tmp_path / 'motor.csv').read_text().splitlines()[0].split(',')
    assert header[:2] == ['time_s', 'angle_rad'] and 'displacement_m_1' in header
    # The one-strip reader names the other for it; ipmc-csv-1 files still read as before.
    with pytest.raises(ConfigError, match="got 'ipmc-csv-2' .*read_device_csv"):
        read_csv_recording(tmp_path / 'motor')


@pytest.mark.parametrize('change, message', [
    (lambda doc, csv: doc['recording'].update(actuators=0), "'recording.actuators' must be"),
    (lambda doc, csv: doc['recording'].pop('actuators'), "missing key 'recording.actuators'"),
    (lambda doc, csv: doc['recording'].update(actuators=3), "missing column 'voltage_command_v_2'"),
    (lambda doc, csv: doc['recording'].update(strips=2), "'recording.strips' is not a key of "
                                                          'ipmc-csv-2'),
])
def test_a_bad_device_recording_is_named(tmp_path, change, message):
    from ipmc_recordings.csv_format import read_device_csv, write_device_csv

    yaml_path, csv_path = write_device_csv(device_run(), tmp_path / 'motor')
    doc = yaml.safe_load(yaml_path.read_text())
    change(doc, csv_path)
    yaml_path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=message):
        read_device_csv(tmp_path / 'motor')
