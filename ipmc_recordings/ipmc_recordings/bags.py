"""Experiment bags: rosbag2 directories in MCAP storage (pure; no rclpy).

Writing goes through rosbags (metadata.yaml, embedded ros2msg schemas, QoS metadata). Two
additions for a rig that can lose power or be killed:
- `ExperimentBagWriter.flush()` closes the pending MCAP chunk and flushes the file, so at most
  the messages since the last flush are lost if the process dies;
- `recover()` rebuilds a complete bag from what such a death leaves behind (an MCAP file
  without summary and no metadata.yaml), keeping every complete chunk.

Reading (`read_experiment`) uses rosbags' AnyReader, so anything here reads what ros2 bag and
other MCAP tools read.
"""
from dataclasses import dataclass
import pathlib
import struct
from typing import Dict, Iterable

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

METADATA_TOPIC = '/experiment/metadata'
_MCAP_MAGIC = b'\x89MCAP0\r\n'
_NO_TIME = QosTime(sec=0, nsec=0)


class BagError(Exception):
    """A bag cannot be written, read or recovered."""


def sample_qos() -> Qos:
    """What the rig's publishers offer (ipmc_common.ros.qos.SAMPLE_QOS): reliable, keep all."""
    return Qos(QosHistory.KEEP_ALL, 0, QosReliability.RELIABLE, QosDurability.VOLATILE,
               _NO_TIME, _NO_TIME, QosLiveliness.AUTOMATIC, _NO_TIME, False)


def typestore_with(msg_dirs: Iterable[pathlib.Path]):
    """Jazzy's types plus every `<pkg>/msg/*.msg` under the given package share dirs."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for share in msg_dirs:
        share = pathlib.Path(share)
        for path in sorted((share / 'msg').glob('*.msg')):
            types.update(get_types_from_msg(path.read_text(), f'{share.name}/msg/{path.stem}'))
    store.register(types)
    return store


class ExperimentBagWriter:
    """One experiment's bag: topics registered up front, raw CDR messages appended."""

    def __init__(self, path, topics: Dict[str, str], typestore):
        path = pathlib.Path(path)
        if path.exists():
            raise BagError(f"bag '{path}' exists already; every experiment gets a new bag")
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections = {
            topic: self._writer.add_connection(topic, msgtype, typestore=typestore,
                                               offered_qos_profiles=[sample_qos()])
            for topic, msgtype in {**topics, METADATA_TOPIC: 'std_msgs/msg/String'}.items()}
        self._typestore = typestore

    def write(self, topic: str, timestamp_ns: int, cdr: bytes):
        self._writer.write(self._connections[topic], timestamp_ns, cdr)

    def write_metadata(self, timestamp_ns: int, text: str):
        """The experiment description as one std_msgs/String message in the bag itself, and as
        custom_data in metadata.yaml."""
        msg = self._typestore.types['std_msgs/msg/String'](data=text)
        self.write(METADATA_TOPIC, timestamp_ns,
                   self._typestore.serialize_cdr(msg, 'std_msgs/msg/String'))
        self._writer.set_custom_data('experiment', text)

    def flush(self):
        """Make everything written so far survive a kill (rosbags otherwise keeps up to 1 MiB
        in memory). Uses the MCAP storage's own chunk closing; rosbags is pinned."""
        storage = self._writer.storage
        if storage is not None and storage.chunk.bio.tell():
            storage.close_chunk()
            storage.bio.flush()

    def close(self):
        self._writer.close()


@dataclass(frozen=True)
class ExperimentData:
    """Arrays by topic and field, in bag order; `metadata` is the experiment description."""

    topics: Dict[str, Dict[str, np.ndarray]]
    metadata: str

    def count(self, topic: str) -> int:
        fields = self.topics.get(topic, {})
        return len(next(iter(fields.values()))) if fields else 0


_NUMERIC = (int, float, bool, np.integer, np.floating)


def read_experiment(path, topics=None) -> ExperimentData:
    """Every numeric field of every message (header stamps as `stamp_s` [s] and, exact,
    `stamp_ns` [ns]; a numeric array field, as DeviceState's per-strip ones, as rows x
    its length), per topic; only the topics named in `topics` (and the metadata) when
    given."""
    path = pathlib.Path(path)
    if not (path / 'metadata.yaml').exists():
        raise BagError(f"'{path}' is not a complete bag (no metadata.yaml); if its recorder "
                       'was killed, recover it with: ros2_ws/run.sh ipmc_recordings '
                       f'bag_recover {path}')
    columns: Dict[str, Dict[str, list]] = {}
    metadata = ''
    with AnyReader([path]) as reader:
        wanted = [c for c in reader.connections
                  if topics is None or c.topic in topics or c.topic == METADATA_TOPIC]
        for connection, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == METADATA_TOPIC:
                metadata = msg.data
                continue
            row = columns.setdefault(connection.topic, {})
            if hasattr(msg, 'header'):
                stamp = msg.header.stamp
                row.setdefault('stamp_s', []).append(stamp.sec + 1e-9 * stamp.nanosec)
                row.setdefault('stamp_ns', []).append(stamp.sec * 1_000_000_000 + stamp.nanosec)
            for name in msg.__dataclass_fields__:
                value = getattr(msg, name)
                if isinstance(value, _NUMERIC):
                    row.setdefault(name, []).append(value)
                elif isinstance(value, np.ndarray) and value.dtype.kind in 'fiu':
                    # A per-strip array (DeviceState, DeviceCommand): rows x strips.
                    row.setdefault(name, []).append(value)
    return ExperimentData({t: {k: np.asarray(v) for k, v in f.items()}
                           for t, f in columns.items()}, metadata)


def recover(damaged, output) -> Dict[str, int]:
    """Copy every message of the complete chunks of a damaged bag's MCAP file into a new,
    complete bag at `output`; returns the message count per topic."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    damaged, output = pathlib.Path(damaged), pathlib.Path(output)
    if not damaged.exists():
        raise BagError(f"'{damaged}' does not exist")
    files = sorted(damaged.glob('*.mcap')) if damaged.is_dir() else [damaged]
    if not files:
        raise BagError(f"no .mcap file in '{damaged}'")
    if output.exists():
        raise BagError(f"'{output}' exists already (recovered before?): remove it or give "
                       'another --out')
    with open(files[0], 'rb') as stream:
        if stream.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
            raise BagError(f"'{files[0]}' is not an MCAP file (no MCAP magic at its start)")
    schemas, channels, messages = {}, {}, []
    with open(files[0], 'rb') as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
        except (McapError, EOFError, ValueError, OSError, struct.error):
            pass   # the torn end of the file: everything before it is kept
    if not any(record.channel_id in channels for record in messages):
        raise BagError(f"'{files[0]}' holds no complete message to recover (it broke before "
                       'its first flushed chunk)')
    store = get_typestore(Stores.ROS2_JAZZY)
    for schema in schemas.values():
        store.register(get_types_from_msg(schema.data.decode(), schema.name))
    writer = Writer(pathlib.Path(output), version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections, counts = {}, {}
    for cid, channel in channels.items():
        connections[cid] = writer.add_connection(channel.topic, schemas[channel.schema_id].name,
                                                 typestore=store)
        counts[channel.topic] = 0
    for record in messages:
        if record.channel_id in connections:
            writer.write(connections[record.channel_id], record.log_time, record.data)
            counts[channels[record.channel_id].topic] += 1
    writer.close()
    return counts
