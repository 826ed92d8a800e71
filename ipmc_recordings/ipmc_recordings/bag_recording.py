"""A Recording read from an experiment bag, or written into one (pure: rosbags only).

Live bags (the recorder's, from plant_sim or the driver): the actuator state at t_k reports
the voltage held since t_k-1, so the voltage held from t_k on (the Recording's convention,
as in the CSV format) is that of the state k+1; the command is the one answering state k.
The current of state k was read before the command answering it: `current_sampled` is
'before_switch'.
Imported bags (import_csv) are written in the Recording's own convention and say so in their
metadata (a `recording:` section: the CSV's YAML, and `source_sha256`), so that exporting
one gives back the numbers it was imported from.
"""
from dataclasses import replace
import datetime
import pathlib

import numpy as np
from rosbags.highlevel import AnyReader
import yaml

from ipmc_common.geometry import Geometry

from .bags import BagError, ExperimentBagWriter, ExperimentData, read_experiment
from .recording import DeviceRecording, Recording, RecordingInfo

STATE, COMMAND, CONTROL, EXTRA = ('/actuator_state', '/voltage_command', '/controller_state',
                                  '/recording/extra')
DEVICE_STATE, DEVICE_COMMAND = '/device_state', '/device_command'
TOPIC_TYPES = {STATE: 'ipmc_interfaces/msg/ActuatorState',
               COMMAND: 'ipmc_interfaces/msg/VoltageCommand',
               CONTROL: 'ipmc_interfaces/msg/ControllerState',
               EXTRA: 'std_msgs/msg/Float64MultiArray'}


def _by_sequence(columns: dict, sequences: np.ndarray, name: str) -> np.ndarray:
    """columns[name] at each of `sequences` (NaN where the topic has no such sequence)."""
    out = np.full(sequences.size, np.nan)
    if columns and name in columns:
        where = {int(s): i for i, s in enumerate(columns['sequence'])}
        for i, s in enumerate(sequences):
            j = where.get(int(s))
            if j is not None:
                out[i] = columns[name][j]
    return out


def _plant_section(meta: dict) -> dict:
    """The plant_sim section of the run's config files, merged in order ({} when none)."""
    merged = {}
    for text in (meta.get('config_files') or {}).values():
        doc = yaml.safe_load(text) or {}
        merged.update(((doc.get('plant_sim') or {}).get('ros__parameters')) or {})
    return merged


def read_bag_recording(path) -> Recording:
    """The recording an experiment bag holds (live or imported)."""
    return recording_of(read_experiment(path), path)


def metadata_of(data: ExperimentData) -> dict:
    """The experiment description of a bag as a mapping ({} when it has none)."""
    try:
        meta = yaml.safe_load(data.metadata) if data.metadata else {}
    except yaml.YAMLError:
        return {}
    return meta if isinstance(meta, dict) else {}


def is_device_run(data: ExperimentData) -> bool:
    """Whether a bag holds a device of several strips (a DeviceRecording), not one strip."""
    return DEVICE_STATE in data.topics and STATE not in data.topics


def recording_of(data: ExperimentData, path) -> Recording:
    """The recording of a bag already read (read_experiment), for callers that also want
    its other topics."""
    meta = metadata_of(data)
    states = data.topics.get(STATE)
    if not states and is_device_run(data):
        raise BagError(f"'{path}' is a run of a device of several strips (a stepper motor), "
                       'not one strip: read it with device_recording_of')
    if not states:
        raise BagError(f"'{path}' holds no actuator states")
    order = np.argsort(states['sequence'], kind='stable')
    state = {k: v[order] for k, v in states.items()}
    seq = state['sequence']
    imported = isinstance(meta.get('recording'), dict)
    command = _by_sequence(data.topics.get(COMMAND), seq, 'voltage')
    if imported:
        voltage = state['applied_voltage']
        t0_ns = _epoch_ns(meta['recording'].get('started_at', ''))
        time_s = (state['stamp_ns'] - t0_ns) * 1e-9       # exact to the nanosecond
    else:
        voltage = np.append(state['applied_voltage'][1:], np.nan)   # held from t_k on
        time_s = state['stamp_s'] - state['stamp_s'][0]
    signals = dict(voltage_command_v=command, voltage_v=voltage, current_a=state['current'],
                   displacement_m=state['displacement'], force_n=state['force'],
                   reference_m=_by_sequence(data.topics.get(CONTROL), seq, 'reference'))
    if 'joint_angle' in state:
        signals['joint_angle_rad'] = state['joint_angle']
    extra = _extra(path) if imported and EXTRA in data.topics else {}
    return Recording.of(time_s, _info(path, meta), extra, **signals)


def device_recording_of(data: ExperimentData, path) -> DeviceRecording:
    """The run of a device of several strips in a bag already read (the recorder's kind
    "device": /device_state and /device_command), in the Recording's conventions."""
    meta = metadata_of(data)
    states = data.topics.get(DEVICE_STATE)
    if not states:
        raise BagError(f"'{path}' holds no device states")
    order = np.argsort(states['sequence'], kind='stable')
    state = {k: v[order] for k, v in states.items()}
    seq = state['sequence']
    strips = state['applied_voltage'].shape[1]
    command = np.full((seq.size, strips), np.nan)
    commands = data.topics.get(DEVICE_COMMAND) or {}
    if commands:
        row_of = {int(s): i for i, s in enumerate(commands['sequence'])}
        for i, s in enumerate(seq):
            j = row_of.get(int(s))
            if j is not None:
                command[i] = commands['voltages'][j]
    # A state at t_k reports the voltages held since t_k-1: those held from t_k on are the
    # next state's.
    voltage = np.vstack([state['applied_voltage'][1:], np.full((1, strips), np.nan)])
    info = _info(path, meta)
    return DeviceRecording(state['stamp_s'] - state['stamp_s'][0], command, voltage,
                           state['current'], state['displacement'], state['force'],
                           state['angle'], replace(info, condition='stepper'),
                           dict(meta.get('program') or {}))


def _started_at(meta: dict) -> str:
    """When a live experiment began: the runner's `started_at`, or for bags of before it
    the UTC time its experiment id begins with (YYYYmmddTHHMMSS); '' when neither."""
    if meta.get('started_at'):
        return str(meta['started_at'])
    try:
        when = datetime.datetime.strptime(str(meta.get('experiment_id', ''))[:15],
                                          '%Y%m%dT%H%M%S')
    except ValueError:
        return ''
    return when.replace(tzinfo=datetime.timezone.utc).isoformat()


def _epoch_ns(started_at: str) -> int:
    """started_at (ISO 8601) in integer nanoseconds since 1970 (0 when unknown)."""
    if not started_at:
        return 0
    when = datetime.datetime.fromisoformat(str(started_at).replace('Z', '+00:00'))
    if when.tzinfo is None:
        when = when.replace(tzinfo=datetime.timezone.utc)
    delta = when - datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)
    return (delta.days * 86400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1000


def _info(path, meta: dict) -> RecordingInfo:
    if isinstance(meta.get('recording'), dict):
        r = meta['recording']
        return RecordingInfo(condition=r['condition'], medium=r['medium'],
                             sample_rate_hz=float(r['sample_rate_hz']),
                             geometry=Geometry(**r['geometry']),
                             laser_position_m=float(r['laser_position_m']),
                             started_at=str(r.get('started_at', '') or ''),
                             description=r.get('description', ''), source='csv',
                             source_file=str(path), source_sha256=meta.get('source_sha256', ''),
                             current_sampled=r.get('current_sampled', 'after_switch'))
    plant = _plant_section(meta)
    geometry = None
    if {'length_total_m', 'length_clamped_m', 'width_m', 'thickness_m'} <= set(plant):
        geometry = Geometry(plant['length_total_m'], plant['length_clamped_m'],
                            plant['width_m'], plant['thickness_m'])
    closed = {k: meta[k] for k in ('mode', 'gains', 'reference') if k in meta}
    # A strip driving the rotary joint is loaded by its slot: not a free strip to calibrate.
    condition = 'joint' if plant.get('device') == 'rotary_joint' else 'free'
    return RecordingInfo(condition=condition, medium=plant.get('medium', 'water'),
                         sample_rate_hz=float(meta.get('sample_rate_hz', 0.0)),
                         geometry=geometry, laser_position_m=plant.get('laser_position_m'),
                         started_at=_started_at(meta),
                         description=str(meta.get('label', '')),
                         source='plant_sim' if plant else 'driver', source_file=str(path),
                         closed_loop=closed, current_sampled='before_switch')


def _extra(path) -> dict:
    """The other columns of an imported recording (/recording/extra), by name."""
    names, rows = [], []
    with AnyReader([pathlib.Path(path)]) as reader:
        wanted = [c for c in reader.connections if c.topic == EXTRA]
        for connection, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            names = names or [d.label for d in msg.layout.dim]
            rows.append(np.asarray(msg.data, dtype=float))
    values = np.asarray(rows).reshape(len(rows), len(names))
    return {name: values[:, i] for i, name in enumerate(names)}


def write_recording_bag(recording: Recording, path, typestore, metadata: dict):
    """An imported recording as an experiment bag: actuator states (sequence k, stamped at
    started_at + time_s), commands, controller states where there is a reference, the other
    columns on /recording/extra, and `metadata` (YAML) as the experiment's description."""
    t0_ns = _epoch_ns(recording.info.started_at)
    topics = {t: n for t, n in TOPIC_TYPES.items()
              if t != CONTROL or recording.measured('reference_m')}
    if not recording.extra:
        topics.pop(EXTRA)
    writer = ExperimentBagWriter(path, topics, typestore)
    types = typestore.types
    State, Command, Control = (types[TOPIC_TYPES[t]] for t in (STATE, COMMAND, CONTROL))
    Extra = types['std_msgs/msg/Float64MultiArray']
    Header, Time = types['std_msgs/msg/Header'], types['builtin_interfaces/msg/Time']
    Layout, Dim = types['std_msgs/msg/MultiArrayLayout'], types['std_msgs/msg/MultiArrayDimension']
    dims = [Dim(label=name, size=1, stride=1) for name in recording.extra]
    nan = float('nan')
    try:
        for k in range(len(recording)):
            ns = t0_ns + int(round(recording.time_s[k] * 1e9))
            header = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
                            frame_id='ipmc')
            if k == 0:
                writer.write_metadata(ns, yaml.safe_dump(metadata, sort_keys=False))
            writer.write(STATE, ns, typestore.serialize_cdr(State(
                header=header, sequence=k, applied_voltage=float(recording.voltage_v[k]),
                current=float(recording.current_a[k]),
                displacement=float(recording.displacement_m[k]), tip_angle=nan,
                force=float(recording.force_n[k]),
                joint_angle=float(recording.joint_angle_rad[k])), TOPIC_TYPES[STATE]))
            writer.write(COMMAND, ns, typestore.serialize_cdr(Command(
                header=header, sequence=k, voltage=float(recording.voltage_command_v[k]),
                run_id=''), TOPIC_TYPES[COMMAND]))
            if CONTROL in topics:
                r, y = float(recording.reference_m[k]), float(recording.displacement_m[k])
                writer.write(CONTROL, ns, typestore.serialize_cdr(Control(
                    header=header, sequence=k, experiment_sample=k, reference=r,
                    measurement=y, error=r - y, output=float(recording.input_voltage_v[k]),
                    kp=nan, ki=nan, kd=nan, mode='recorded', saturated=False,
                    actuator_limited=False), TOPIC_TYPES[CONTROL]))
            if EXTRA in topics:
                writer.write(EXTRA, ns, typestore.serialize_cdr(Extra(
                    layout=Layout(dim=dims, data_offset=0),
                    data=np.array([recording.extra[n][k] for n in recording.extra])),
                    'std_msgs/msg/Float64MultiArray'))
    finally:
        writer.close()
