"""recorder: writes every experiment to its own rosbag2 bag (MCAP storage).

Service `~/start` (StartRecording) opens a new bag and records `actuator_state`,
`voltage_command` and `controller_state` for the sequence numbers
[first_sequence, first_sequence + samples) (the controller answers every actuator state, so
each topic has one message per sequence); repeats (the lockstep plant re-announces a
waiting sample) are written once.
Service `~/stop` (StopRecording) waits for that, at most `timeout_s`, then closes the bag.
Messages are written as received (raw CDR), stamped with their header time. The bag is
flushed every `flush_period_s`, so a recorder killed with SIGKILL loses at most that much;
`bag_recover` rebuilds the rest (see README).
"""
import pathlib
import threading

import rclpy
from ament_index_python.packages import get_package_share_directory
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from ipmc_interfaces.msg import ActuatorState, ControllerState, VoltageCommand
from ipmc_interfaces.srv import StartRecording, StopRecording
from ipmc_sim.ros_qos import SAMPLE_QOS as QOS
from ipmc_sim.ros_params import ParameterError, declare, fail_at_startup, reject_unknown_overrides

from .bags import BagError, ExperimentBagWriter, typestore_with

NODE_NAME = 'recorder'
TOPICS = {'actuator_state': (ActuatorState, 'ipmc_interfaces/msg/ActuatorState'),
          'voltage_command': (VoltageCommand, 'ipmc_interfaces/msg/VoltageCommand'),
          'controller_state': (ControllerState, 'ipmc_interfaces/msg/ControllerState')}


class Recording:
    """The window of one experiment and what has been written of it."""

    def __init__(self, writer, first_sequence: int, samples: int, metadata: str):
        self.writer = writer
        self.first = first_sequence
        self.samples = samples
        self.metadata = metadata
        self.seen = {topic: set() for topic in TOPICS}
        self.done = threading.Event()

    def accepts(self, topic: str, sequence: int) -> bool:
        return (self.first <= sequence < self.first + self.samples
                and sequence not in self.seen[topic])

    def update_done(self):
        if all(len(seen) == self.samples for seen in self.seen.values()):
            self.done.set()


class RecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.flush_period_s = declare(self, 'flush_period_s', 1.0, 'period of bag flushes '
                                      '[s] (the most a killed recorder loses)', 0.05, 60.0)
        reject_unknown_overrides(self)
        self.typestore = typestore_with([get_package_share_directory('ipmc_interfaces')])
        self.lock = threading.Lock()
        self.recording = None
        for topic, (msg_type, _) in TOPICS.items():
            self.create_subscription(msg_type, topic,
                                     lambda raw, t=topic, m=msg_type: self.on_message(t, m, raw),
                                     QOS, raw=True)
        services = MutuallyExclusiveCallbackGroup()   # stop may wait; messages keep coming
        self.create_service(StartRecording, '~/start', self.on_start, callback_group=services)
        self.create_service(StopRecording, '~/stop', self.on_stop, callback_group=services)
        self.create_timer(self.flush_period_s, self.flush)

    def on_start(self, request, response):
        with self.lock:
            if self.recording is not None:
                response.accepted = False
                response.message = f'already recording {self.recording.writer.path}'
                return response
            if request.samples == 0:
                response.accepted, response.message = False, "'samples' must be >= 1"
                return response
            try:
                writer = ExperimentBagWriter(
                    request.bag_path, {f'/{t}': name for t, (_, name) in TOPICS.items()},
                    self.typestore)
            except (BagError, OSError) as err:
                response.accepted, response.message = False, str(err)
                return response
            self.recording = Recording(writer, request.first_sequence, request.samples,
                                       request.metadata_yaml)
        self.get_logger().info(f'recording {request.bag_path} from sequence '
                               f'{request.first_sequence}, {request.samples} samples')
        response.accepted, response.message = True, str(writer.path)
        return response

    def on_message(self, topic, msg_type, raw):
        with self.lock:
            rec = self.recording
            if rec is None:
                return
            msg = deserialize_message(raw, msg_type)
            if not rec.accepts(topic, msg.sequence):
                return
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if rec.metadata is not None:          # first message: the description goes first
                rec.writer.write_metadata(stamp, rec.metadata)
                rec.metadata = None
            rec.writer.write(f'/{topic}', stamp, bytes(raw))
            rec.seen[topic].add(msg.sequence)
            rec.update_done()

    def on_stop(self, request, response):
        rec = self.recording
        if rec is None:
            response.complete, response.message = False, 'not recording'
            return response
        rec.done.wait(max(0.0, request.timeout_s))
        with self.lock:
            rec.writer.close()
            self.recording = None
        response.complete = rec.done.is_set()
        response.bag_path = str(rec.writer.path)
        response.actuator_states = len(rec.seen['actuator_state'])
        response.controller_states = len(rec.seen['controller_state'])
        response.message = 'complete' if response.complete else 'closed before the window ' \
                                                                'was complete'
        self.get_logger().info(f'closed {rec.writer.path}: {response.message}, '
                               f'{response.controller_states} controller samples')
        return response

    def flush(self):
        with self.lock:
            if self.recording is not None:
                self.recording.writer.flush()


def main(args=None):
    rclpy.init(args=args)
    try:
        node = RecorderNode()
    except ParameterError as err:
        rclpy.try_shutdown()
        raise SystemExit(fail_at_startup(NODE_NAME, err))
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        with node.lock:       # a clean stop still leaves a complete bag
            if node.recording is not None:
                node.recording.writer.close()
                node.recording = None
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
