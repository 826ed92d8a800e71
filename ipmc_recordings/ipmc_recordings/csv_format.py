"""The CSV import format `ipmc-csv-1` (a contract: lab loggers write it), read and written
(pure). A recording is two files with the same stem:

NAME.csv: a header row of column names, then one row per sample, SI units, comma-separated.
  Required: time_s, current_a, displacement_m (laser reading, perpendicular to the
  undeformed strip, positive for bending under positive voltage), and at least one of
  voltage_v (measured at the strip) and voltage_command_v (what the driver was told).
  Optional: force_n (on a stop at the tip, +y), joint_angle_rad, reference_m. Other columns
  are kept and reported. NaN (or an empty cell) in an optional column: not measured.
  A voltage on a row is the one held from that row's time to the next row's (what a logger
  that samples just after the driver's update sees); it is the model's input over that
  interval.
NAME.yaml:
  recording:
    format: ipmc-csv-1
    csv: NAME.csv                 # optional, default: the same stem
    sample_rate_hz: 100.0         # nominal; the time column is the truth
    geometry: {length_total_m: .., length_clamped_m: .., width_m: .., thickness_m: ..}
    laser_position_m: 0.017       # from the clamp edge, along the undeformed strip
    condition: free               # free | blocked | joint | stepper
    medium: water                 # water | air
    started_at: "2026-12-01T10:15:00Z"   # optional (ISO 8601)
    description: "3 V step, sample B"    # optional
    current_sampled: after_switch        # optional: after_switch (default) | before_switch

`ipmc-csv-2` (a device of several strips, the stepper motor; also a contract): the same
NAME.yaml keys with `format: ipmc-csv-2`, `actuators: N` (the strips) and optionally
`program:` (the stepper program that drove it: actuator_count, voltage_v, step_time_s,
pause_s, steps, pair_angle_rad, settle_s, strips_by_step); NAME.csv has time_s, angle_rad
(the mechanism's angle from the run's start [rad]) and for each strip j = 0..N-1 the
columns voltage_command_v_j, voltage_v_j, current_a_j, displacement_m_j, force_n_j (the
tip's push on the mechanism [N]), any of them NaN where not measured. Its reader and
writer are read_device_csv / write_device_csv; read_csv_recording reads ipmc-csv-1 and
names the other reader for a file of ipmc-csv-2 (csv_format_of tells which a file is).

Bad input raises ConfigError naming the file and the line (row) and what is wrong; gaps
longer than 1.5 sample periods are returned as warnings (with where). Nothing is dropped or
interpolated.
"""
import csv
from dataclasses import asdict, replace
import datetime
import hashlib
import math
import pathlib
from typing import List, Tuple

import numpy as np
import yaml

from ipmc_common.errors import ConfigError
from ipmc_common.geometry import Geometry

from .recording import (
    CONDITIONS,
    CURRENT_SAMPLING,
    MEDIA,
    SIGNALS,
    DeviceRecording,
    Recording,
    RecordingInfo,
)

FORMAT = 'ipmc-csv-1'
DEVICE_FORMAT = 'ipmc-csv-2'
DEVICE_KEYS = {'actuators', 'program'}
# ipmc-csv-2's columns: these, then STRIP_COLUMNS with _0, _1, ... per strip.
DEVICE_COLUMNS = ('time_s', 'angle_rad')
STRIP_COLUMNS = DeviceRecording.STRIP_SIGNALS
REQUIRED = ('time_s', 'current_a', 'displacement_m')
VOLTAGES = ('voltage_v', 'voltage_command_v')
COLUMNS = ('time_s',) + SIGNALS
_KEYS = {'format', 'csv', 'sample_rate_hz', 'geometry', 'laser_position_m', 'condition',
         'medium', 'started_at', 'description', 'current_sampled'}
_REQUIRED_KEYS = ('format', 'sample_rate_hz', 'geometry', 'laser_position_m', 'condition',
                  'medium')
GAP_PERIODS = 1.5


def files_of(path) -> Tuple[pathlib.Path, pathlib.Path]:
    """(NAME.yaml, NAME.csv) of a stem, or of either file's path."""
    path = pathlib.Path(path)
    stem = path.with_suffix('') if path.suffix in ('.csv', '.yaml') else path
    return stem.with_suffix('.yaml'), stem.with_suffix('.csv')


def _line_of(text: str, key: str) -> str:
    """' (line N)' of a key under recording:, for messages; '' when not found."""
    try:
        root = yaml.compose(text)
        for k, v in root.value:
            if k.value == 'recording':
                for kk, _ in v.value:
                    if kk.value == key:
                        return f', line {kk.start_mark.line + 1}'
    except (yaml.YAMLError, AttributeError, TypeError, ValueError):
        pass
    return ''


def _info(yaml_path: pathlib.Path, csv_sha256: str, fmt: str = FORMAT):
    """(RecordingInfo, the CSV's path, the recording: mapping) of NAME.yaml in format
    `fmt` (ipmc-csv-1, or ipmc-csv-2 with its own keys)."""
    keys, required = (_KEYS, _REQUIRED_KEYS) if fmt == FORMAT else (
        _KEYS | DEVICE_KEYS, _REQUIRED_KEYS + ('actuators',))
    try:
        text = yaml_path.read_text()
        document = yaml.safe_load(text)
    except OSError as err:
        raise ConfigError(f"cannot read '{yaml_path}': {err.strerror}") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"'{yaml_path}' is not valid YAML: {err}") from err
    if not isinstance(document, dict) or not isinstance(document.get('recording'), dict):
        raise ConfigError(f"'{yaml_path}' must hold a 'recording:' mapping")
    r = document['recording']

    def bad(key, what):
        return ConfigError(f"'{yaml_path}'{_line_of(text, key)}: 'recording.{key}' {what}")
    if r.get('format') != fmt:
        other = r.get('format')
        hint = {FORMAT: ' (a recording of one strip: read_csv_recording)',
                DEVICE_FORMAT: ' (a device of several strips: read_device_csv)'}.get(other, '')
        raise bad('format', f'must be {fmt!r}, got {other!r}{hint}')
    unknown = sorted(set(r) - keys)
    if unknown:
        raise bad(unknown[0], f'is not a key of {fmt} (accepted: {", ".join(sorted(keys))})')
    for key in required:
        if key not in r:
            raise ConfigError(f"'{yaml_path}': missing key 'recording.{key}'")
    rate = r['sample_rate_hz']
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0 < rate <= 1e6:
        raise bad('sample_rate_hz', f'must be in (0, 1e6] Hz, got {rate!r}')
    g = r['geometry']
    names = ('length_total_m', 'length_clamped_m', 'width_m', 'thickness_m')
    if not isinstance(g, dict) or set(g) != set(names):
        raise bad('geometry', f'must be a mapping of exactly {", ".join(names)} [m], got {g!r}')
    try:
        geometry = Geometry(**g)
    except ConfigError as err:
        raise bad('geometry', f'is out of range: {err}') from err
    laser = r['laser_position_m']
    if (isinstance(laser, bool) or not isinstance(laser, (int, float))
            or not 0 < laser <= geometry.length_beam_m):
        raise bad('laser_position_m', f'must be in (0, L_B = {geometry.length_beam_m:g}] m, '
                  f'got {laser!r}')
    r = {'current_sampled': 'after_switch', **r}
    for key, allowed in (('condition', CONDITIONS), ('medium', MEDIA),
                         ('current_sampled', CURRENT_SAMPLING)):
        if r[key] not in allowed:
            raise bad(key, f'must be one of {", ".join(allowed)}, got {r[key]!r}')
    started = r.get('started_at', '')
    if started:
        try:
            datetime.datetime.fromisoformat(str(started).replace('Z', '+00:00'))
        except ValueError:
            raise bad('started_at', f'must be an ISO 8601 time, got {started!r}') from None
    description = r.get('description', '')
    if not isinstance(description, str):
        raise bad('description', f'must be text, got {description!r}')
    csv_name = r.get('csv', yaml_path.with_suffix('.csv').name)
    if not isinstance(csv_name, str) or not csv_name:
        raise bad('csv', f'must be a file name, got {csv_name!r}')
    info = RecordingInfo(condition=r['condition'], medium=r['medium'],
                         sample_rate_hz=float(rate), geometry=geometry,
                         laser_position_m=float(laser), started_at=str(started or ''),
                         description=description, source='csv',
                         source_file=str(yaml_path.parent / csv_name), source_sha256=csv_sha256,
                         current_sampled=r['current_sampled'])
    return info, yaml_path.parent / csv_name, r


def read_csv_recording(path) -> Tuple[Recording, List[str]]:
    """The recording of NAME.yaml and its CSV, and the warnings (gaps, unknown columns)."""
    yaml_path, _ = files_of(path)
    info, csv_path, _ = _info(yaml_path, '')
    info, header, lines = _table(info, csv_path)
    for name in REQUIRED:
        if name not in header:
            raise ConfigError(f"'{csv_path}', line 1: missing required column '{name}' "
                              f'(header: {", ".join(header)})')
    if not any(v in header for v in VOLTAGES):
        raise ConfigError(f"'{csv_path}', line 1: needs a voltage column, voltage_v or "
                          'voltage_command_v')
    warnings = [f"'{csv_path}': unknown column '{h}' kept" for h in header if h not in COLUMNS]
    column = _numbers(csv_path, header, lines)
    for name in REQUIRED:
        bad = np.flatnonzero(~np.isfinite(column[name]))
        if bad.size:
            raise ConfigError(f"'{csv_path}', line {bad[0] + 2}: '{name}' is required, got "
                              f'{lines[bad[0] + 1][header.index(name)]!r}')
    volts = np.full(len(lines) - 1, np.nan)
    for v in VOLTAGES:
        if v in column:
            volts = np.where(np.isfinite(volts), volts, column[v])
    bad = np.flatnonzero(~np.isfinite(volts))
    if bad.size:
        raise ConfigError(f"'{csv_path}', line {bad[0] + 2}: no voltage (voltage_v or "
                          'voltage_command_v) at this sample')
    t = column['time_s']
    warnings += _time_checked(csv_path, t, info.sample_rate_hz)
    signals = {name: column[name] for name in SIGNALS if name in column}
    extra = {h: column[h] for h in header if h not in COLUMNS}
    return Recording.of(t, info, extra, **signals), warnings


def _table(info, csv_path):
    """(info with the CSV's sha256, header, rows) of a CSV file, or a ConfigError naming it."""
    try:
        raw = csv_path.read_bytes()
        lines = list(csv.reader(raw.decode().splitlines()))
    except OSError as err:
        raise ConfigError(f"cannot read '{csv_path}': {err.strerror}") from err
    except (UnicodeDecodeError, csv.Error) as err:
        raise ConfigError(f"'{csv_path}' is not a CSV text file ({err})") from err
    info = replace(info, source_sha256=hashlib.sha256(raw).hexdigest())
    if not lines:
        raise ConfigError(f"'{csv_path}', line 1: no header row")
    header = [h.strip() for h in lines[0]]
    if len(set(header)) != len(header):
        raise ConfigError(f"'{csv_path}', line 1: a column name appears twice: {header}")
    return info, header, lines


def _numbers(csv_path, header, lines) -> dict:
    """The columns by name, NaN for empty cells, or a ConfigError naming the line."""
    values = np.full((len(lines) - 1, len(header)), np.nan)
    for row, cells in enumerate(lines[1:]):
        number = row + 2
        if len(cells) != len(header):
            raise ConfigError(f"'{csv_path}', line {number}: {len(cells)} cells, the header "
                              f'has {len(header)}')
        for col, cell in enumerate(cells):
            text = cell.strip()
            if text == '':
                continue                            # not measured
            try:
                values[row, col] = float(text)
            except ValueError:
                raise ConfigError(f"'{csv_path}', line {number}: column '{header[col]}' is "
                                  f'not a number: {text!r}') from None
    if values.shape[0] == 0:
        raise ConfigError(f"'{csv_path}': no samples after the header")
    return {h: values[:, i] for i, h in enumerate(header)}


def _time_checked(csv_path, t, sample_rate_hz: float) -> List[str]:
    """The gaps of a time column as warnings, or a ConfigError where it does not increase."""
    steps = np.diff(t)
    back = np.flatnonzero(~(steps > 0))
    if back.size:
        k = back[0] + 1
        raise ConfigError(f"'{csv_path}', line {k + 2}: time_s must increase strictly, got "
                          f'{float(t[k])!r} after {float(t[k - 1])!r}')
    period = 1.0 / sample_rate_hz
    return [f"'{csv_path}', line {k + 3}: a gap of {steps[k]:g} s ({steps[k] / period:.1f} "
            f'periods) before t = {t[k + 1]:g} s'
            for k in np.flatnonzero(steps > GAP_PERIODS * period)]


def _write_table(csv_path, names, columns):
    """The CSV file: a header row, then a row per sample, every number in full precision."""
    with open(csv_path, 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(names)
        for row in zip(*columns):
            writer.writerow([_cell(v) for v in row])


def _cell(value: float) -> str:
    return 'nan' if not math.isfinite(value) else repr(float(value))


def write_csv_recording(recording: Recording, path) -> Tuple[pathlib.Path, pathlib.Path]:
    """NAME.csv and NAME.yaml of `recording` (signals never measured are left out, numbers
    in full precision, so reading them back gives the same numbers)."""
    yaml_path, csv_path = files_of(path)
    info = recording.info
    if info.geometry is None or info.laser_position_m is None:
        raise ConfigError('the recording has no strip geometry or laser position: '
                          f'{FORMAT} needs both')
    names = ['time_s'] + [n for n in SIGNALS if n in ('current_a', 'displacement_m')
                          or recording.measured(n)]
    if not any(v in names for v in VOLTAGES):
        names.append('voltage_command_v')
    columns = [recording.time_s] + [getattr(recording, n) for n in names[1:]]
    names += list(recording.extra)
    columns += list(recording.extra.values())
    _write_table(csv_path, names, columns)
    document = {'recording': {
        'format': FORMAT, 'csv': csv_path.name, 'sample_rate_hz': info.sample_rate_hz,
        'geometry': asdict(info.geometry),
        'laser_position_m': info.laser_position_m, 'condition': info.condition,
        'medium': info.medium}}
    if info.started_at:
        document['recording']['started_at'] = info.started_at
    if info.description:
        document['recording']['description'] = info.description
    if info.current_sampled != 'after_switch':
        document['recording']['current_sampled'] = info.current_sampled
    yaml_path.write_text(yaml.safe_dump(document, sort_keys=False))
    return yaml_path, csv_path


def csv_format_of(path) -> str:
    """The `recording.format` NAME.yaml names ('' when it names none)."""
    yaml_path, _ = files_of(path)
    try:
        document = yaml.safe_load(yaml_path.read_text())
    except (OSError, yaml.YAMLError):
        return ''
    r = document.get('recording') if isinstance(document, dict) else None
    return str(r.get('format', '')) if isinstance(r, dict) else ''


def read_device_csv(path) -> Tuple[DeviceRecording, List[str]]:
    """The device run of NAME.yaml (ipmc-csv-2) and its CSV, and the warnings (gaps,
    unknown columns)."""
    yaml_path, _ = files_of(path)
    info, csv_path, r = _info(yaml_path, '', DEVICE_FORMAT)
    strips = r['actuators']
    if isinstance(strips, bool) or not isinstance(strips, int) or not 1 <= strips <= 64:
        raise ConfigError(f"'{yaml_path}'{_line_of(yaml_path.read_text(), 'actuators')}: "
                          f"'recording.actuators' must be the number of strips, 1 to 64, got "
                          f'{strips!r}')
    program = r.get('program', {})
    if not isinstance(program, dict):
        raise ConfigError(f"'{yaml_path}': 'recording.program' must be a mapping, got "
                          f'{program!r}')
    info, header, lines = _table(info, csv_path)
    wanted = list(DEVICE_COLUMNS) + [f'{name}_{j}' for j in range(strips)
                                     for name in STRIP_COLUMNS]
    for name in wanted:
        if name not in header:
            raise ConfigError(f"'{csv_path}', line 1: missing column '{name}' of "
                              f'{DEVICE_FORMAT} for {strips} strips')
    warnings = [f"'{csv_path}': unknown column '{h}' ignored" for h in header
                if h not in wanted]
    column = _numbers(csv_path, header, lines)
    t = column['time_s']
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ConfigError(f"'{csv_path}', line {bad[0] + 2}: 'time_s' is required")
    warnings += _time_checked(csv_path, t, info.sample_rate_hz)
    per_strip = {name: np.column_stack([column[f'{name}_{j}'] for j in range(strips)])
                 for name in STRIP_COLUMNS}
    return DeviceRecording(t, angle_rad=column['angle_rad'], info=info, program=program,
                           **per_strip), warnings


def write_device_csv(recording: DeviceRecording, path) -> Tuple[pathlib.Path, pathlib.Path]:
    """NAME.csv and NAME.yaml (ipmc-csv-2) of a device run, every column in full precision:
    reading them back gives the same numbers."""
    yaml_path, csv_path = files_of(path)
    info = recording.info
    if info.geometry is None or info.laser_position_m is None:
        raise ConfigError('the recording has no strip geometry or laser position: '
                          f'{DEVICE_FORMAT} needs both')
    names = list(DEVICE_COLUMNS) + [f'{name}_{j}' for j in range(recording.actuator_count)
                                    for name in STRIP_COLUMNS]
    columns = [recording.time_s, recording.angle_rad] + [
        getattr(recording, name)[:, j] for j in range(recording.actuator_count)
        for name in STRIP_COLUMNS]
    _write_table(csv_path, names, columns)
    document = {'recording': {
        'format': DEVICE_FORMAT, 'csv': csv_path.name, 'actuators': recording.actuator_count,
        'sample_rate_hz': info.sample_rate_hz, 'geometry': asdict(info.geometry),
        'laser_position_m': info.laser_position_m, 'condition': info.condition,
        'medium': info.medium, 'current_sampled': info.current_sampled}}
    if info.started_at:
        document['recording']['started_at'] = info.started_at
    if info.description:
        document['recording']['description'] = info.description
    if recording.program:
        document['recording']['program'] = dict(recording.program)
    yaml_path.write_text(yaml.safe_dump(document, sort_keys=False))
    return yaml_path, csv_path
