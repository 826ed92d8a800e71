"""recorder: writes every experiment to its own rosbag2 bag (MCAP storage).

Service `~/start` (StartRecording) opens a new bag and records `actuator_state`,
`voltage_command` and `controller_state` of the experiment's `samples` controller samples
from sequence `first_sequence` on (one message per topic and sample; repeats, as the
lockstep plant re-announces a waiting sample, are written once). The bag closes by itself
once every sample is in. With `kind` "device" (a device of several strips run by the
stepper sequencer) it records `device_state` and `device_command` instead, the commands
saying which samples belong (the sequencer answers exactly the run's samples); the status
then counts device states and commands, and has no J.
Topic `~/status` (RecorderStatus): progress (counts, J so far, closed, complete) every
`status_period_s` while recording and at once when the bag closes. Service `~/stop`
(StopRecording): the same status and the controller samples written so far; with `force`
it closes the bag now. The runner builds its action result from that reply, so the samples
reach clients over ROS and the bag stays the record.
Messages are written as received (raw CDR), stamped with their header time. The bag is
flushed every `flush_period_s`, so a recorder killed with SIGKILL loses at most that much;
`bag_recover` rebuilds the rest (see README).
"""
from dataclasses import dataclass
import time
from typing import Dict, Tuple

from ament_index_python.packages import get_package_share_directory
from ipmc_recordings.bags import BagError, ExperimentBagWriter, typestore_with
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from ipmc_common.ros.node import run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_common.ros.qos import SAMPLE_QOS as QOS
from ipmc_common.ros.qos import STATUS_QOS
from ipmc_interfaces.msg import (
    ActuatorState,
    ControllerState,
    DeviceCommand,
    DeviceState,
    RecorderStatus,
    VoltageCommand,
)
from ipmc_interfaces.srv import StartRecording, StopRecording

from .cost import RunningCost
from .loop_record import LoopRecord, saturation
from .messages import record_to_msg
from .node_settings import RECORDER_SETTINGS

NODE_NAME = 'recorder'
TOPICS = {'actuator_state': (ActuatorState, 'ipmc_interfaces/msg/ActuatorState'),
          'voltage_command': (VoltageCommand, 'ipmc_interfaces/msg/VoltageCommand'),
          'controller_state': (ControllerState, 'ipmc_interfaces/msg/ControllerState')}
DEVICE_TOPICS = {'device_state': (DeviceState, 'ipmc_interfaces/msg/DeviceState'),
                 'device_command': (DeviceCommand, 'ipmc_interfaces/msg/DeviceCommand')}


@dataclass(frozen=True)
class WindowKind:
    """What a recording's samples are: its topics, the one whose messages say which
    samples belong to it (its members, by their `experiment_sample`), and the state topic
    the status counts."""

    topics: Dict[str, Tuple[type, str]]
    member_topic: str
    state_topic: str


KINDS = {'': WindowKind(TOPICS, 'controller_state', 'actuator_state'),
         'device': WindowKind(DEVICE_TOPICS, 'device_command', 'device_state')}


class Recording:
    """The window of one experiment and what has been written of it.

    A sequence number k belongs to the experiment when the controller state answering it
    does (experiment_sample < samples). Actuator states and commands wait here until their
    controller state has said so, because the three topics arrive in no fixed order; in real
    time the plant may also have dropped sequences, so the window is the controller's samples,
    not a range of sequence numbers.
    """

    def __init__(self, writer, first_sequence: int, samples: int, metadata: str,
                 requested_path: str, kind: WindowKind = KINDS['']):
        self.writer, self.kind = writer, kind
        self.requested_path = requested_path           # the bag path as the start asked it
        self.first = first_sequence
        self.samples = samples
        self.metadata = metadata
        self.members = set()                           # sequences in the experiment
        self.written = {topic: set() for topic in kind.topics}
        self.pending = {topic: {} for topic in kind.topics}  # sequence -> (stamp, raw)
        self.cost = RunningCost()                      # of the controller states written
        self.saturated = set()     # experiment samples saturated (loop_record.saturation)
        self.last_error = float('nan')
        self.controller = []      # (experiment_sample, stamp [ns], r, y, u, saturated)
        self.first_write_s = self.last_write_s = None  # steady clock [s]

    def asked_by(self, request) -> bool:
        """Whether a start request asks for this very recording."""
        return ((request.bag_path, request.first_sequence, request.samples,
                 request.metadata_yaml, KINDS.get(request.kind))
                == (self.requested_path, self.first, self.samples, self.metadata, self.kind))

    @property
    def complete(self) -> bool:
        return len(self.members) == self.samples and all(
            len(self.written[t]) == self.samples for t in self.kind.topics)

    def add(self, topic: str, sequence: int, stamp: int, raw: bytes, msg=None):
        """Take one message (`msg`: the deserialised member message, else None)."""
        if sequence < self.first or sequence in self.written[topic]:
            return                                     # before the window, or a repeat
        if topic == self.kind.member_topic:
            k = msg.experiment_sample
            if k >= self.samples:
                return
            self.members.add(sequence)
            if topic == 'controller_state':
                self._take_controller_state(k, stamp, msg)
            self._write(topic, sequence, stamp, raw)
            self._write_pending(sequence)
        elif sequence in self.members:
            self._write(topic, sequence, stamp, raw)
        else:
            self.pending[topic][sequence] = (stamp, raw)

    def _take_controller_state(self, k: int, stamp: int, state):
        """J, saturation and the loop's samples from controller state k."""
        self.cost.add(state.error)
        if state.saturated:
            self.saturated.add(k)
        if state.actuator_limited and k > 0:
            self.saturated.add(k - 1)              # the actuator cut sample k-1 short
        self.last_error = state.error
        self.controller.append((k, stamp, state.reference, state.measurement,
                                state.output, state.saturated, state.actuator_limited))

    def _write_pending(self, sequence: int):
        """The other topics' messages of a sample that has just become a member."""
        for other in self.kind.topics:
            if other != self.kind.member_topic and sequence in self.pending[other]:
                self._write(other, sequence, *self.pending[other].pop(sequence))

    def _write(self, topic, sequence, stamp, raw):
        if self.metadata is not None:          # first message: the description goes first
            self.writer.write_metadata(stamp, self.metadata)
            self.metadata = None
        self.writer.write(f'/{topic}', stamp, raw)
        self.written[topic].add(sequence)
        self.last_write_s = time.monotonic()
        if self.first_write_s is None:
            self.first_write_s = self.last_write_s

    def loop_record(self) -> LoopRecord:
        """The controller samples written so far, in experiment order."""
        rows = sorted(self.controller)
        t0 = rows[0][1] if rows else 0
        return LoopRecord([1e-9 * (row[1] - t0) for row in rows], [row[2] for row in rows],
                          [row[3] for row in rows], [row[4] for row in rows],
                          saturation([row[5] for row in rows], [row[6] for row in rows]),
                          str(self.writer.path))


class RecorderNode(Node):
    def __init__(self, **kwargs):
        # No parameter services: the parameters are fixed at start-up (and copied into every
        # bag), and six fewer services in the wait set make each lockstep sample ~15% faster.
        super().__init__(NODE_NAME, start_parameter_services=False, **kwargs)
        p = declare_settings(self, RECORDER_SETTINGS)
        self.flush_period_s, status_period_s = p['flush_period_s'], p['status_period_s']
        reject_unknown_overrides(self)
        self.typestore = typestore_with([get_package_share_directory('ipmc_interfaces')])
        self.recording = None
        for topic, (msg_type, _) in {**TOPICS, **DEVICE_TOPICS}.items():
            self.create_subscription(msg_type, topic,
                                     lambda raw, t=topic, m=msg_type: self.on_message(t, m, raw),
                                     QOS, raw=True)
        self.status_pub = self.create_publisher(RecorderStatus, '~/status', STATUS_QOS)
        self.create_service(StartRecording, '~/start', self.on_start)
        self.create_service(StopRecording, '~/stop', self.on_stop)
        self.finished = None             # the last recording, once closed
        self.create_timer(self.flush_period_s, self.flush)
        self.create_timer(status_period_s, self.on_status_timer)

    def on_start(self, request, response):
        if self.recording is not None:
            # The same request again comes from a client whose answer was lost (a DDS
            # service can send its reply before it has discovered the client's reply
            # reader): it gets the same answer. Any other is refused.
            response.accepted = self.recording.asked_by(request)
            response.message = (str(self.recording.writer.path) if response.accepted
                                else f'already recording {self.recording.writer.path}')
            return response
        if request.samples == 0:
            response.accepted, response.message = False, "'samples' must be >= 1"
            return response
        kind = KINDS.get(request.kind)
        if kind is None:
            response.accepted = False
            response.message = f"'kind' must be '' or 'device', got {request.kind!r}"
            return response
        try:
            writer = ExperimentBagWriter(
                request.bag_path, {f'/{t}': name for t, (_, name) in kind.topics.items()},
                self.typestore)
        except (BagError, OSError) as err:
            response.accepted, response.message = False, str(err)
            return response
        self.recording = Recording(writer, request.first_sequence, request.samples,
                                   request.metadata_yaml, request.bag_path, kind)
        self.finished = None
        self.get_logger().info(f'recording {request.bag_path} from sequence '
                               f'{request.first_sequence}, {request.samples} samples')
        response.accepted, response.message = True, str(writer.path)
        self.publish_status()
        return response

    def on_message(self, topic, msg_type, raw):
        rec = self.recording
        if rec is None or topic not in rec.kind.topics:
            return
        msg = deserialize_message(raw, msg_type)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        rec.add(topic, msg.sequence, stamp, bytes(raw),
                msg if topic == rec.kind.member_topic else None)
        if rec.complete:
            self.close('complete')

    def close(self, how: str):
        rec, self.recording = self.recording, None
        rec.writer.close()
        self.finished = rec
        self.get_logger().info(f'closed {rec.writer.path} ({how}): '
                               f'{len(rec.members)}/{rec.samples} samples')
        self.publish_status()

    def fill_status(self, status):
        """Fill a RecorderStatus or a StopRecording response; False when nothing recorded."""
        rec = self.recording or self.finished
        if rec is None:
            status.message = 'no recording'
            return False
        n = len(rec.written[rec.kind.member_topic])
        status.closed = rec is self.finished
        status.complete = rec.complete
        status.bag_path = str(rec.writer.path)
        # A device run: its states and the sequencer's commands (no controller, no J).
        status.actuator_states = len(rec.written[rec.kind.state_topic])
        status.controller_states = n
        status.cost_j = rec.cost.value
        status.saturated_fraction = len(rec.saturated) / n if n else 0.0
        status.last_error_m = rec.last_error
        status.wall_time_s = ((rec.last_write_s - rec.first_write_s)
                              if rec.first_write_s is not None else 0.0)
        status.message = ('complete' if rec.complete else
                          'closed before every sample was in' if status.closed else
                          'recording')
        return True

    def on_status_timer(self):
        if self.recording is not None:
            self.publish_status()

    def publish_status(self):
        status = RecorderStatus()
        status.header.stamp = self.get_clock().now().to_msg()
        self.fill_status(status)
        status.samples = (self.recording or self.finished).samples
        self.status_pub.publish(status)

    def on_stop(self, request, response):
        if self.recording is not None and request.force:
            self.close('forced')
        rec = self.recording or self.finished
        if self.fill_status(response) and rec.kind is KINDS['']:
            record_to_msg(rec.loop_record(), response.samples)
        return response

    def destroy_node(self):
        if self.recording is not None:       # a clean stop still leaves a complete bag
            self.close('shutdown')
        return super().destroy_node()

    def flush(self):
        if self.recording is not None:
            self.recording.writer.flush()


def main(args=None):
    run_node(RecorderNode, NODE_NAME, args)


if __name__ == '__main__':
    main()
