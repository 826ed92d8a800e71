"""replay: republish a recorded experiment as if it were happening.

    ros2 run ipmc_recordings replay --ros-args -p bag:=out/run/bags/<id> -p speed:=2.0

Publishes every message of the bag's topics (or of `topics`) on the same topic with the same
type and bytes, at its recorded time (the bag's log time) divided by `speed`, and the bag's
time on /clock, so live tools (a plotter, Foxglove, the controller in a dry run with
use_sim_time) see the experiment as it was. Timing resolution is one tick of `rate_hz`.
Exits 0 when the last message is out, 2 on a bad parameter or an unreadable bag.
"""
import importlib
import pathlib
import time

from rclpy.duration import Duration
from rclpy.node import Node
from rosbags.highlevel import AnyReader

from ipmc_common.errors import ConfigError
from ipmc_common.ros.node import run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_common.ros.qos import SAMPLE_QOS, STATUS_QOS
from ipmc_common.settings import Setting

from .bags import METADATA_TOPIC

REPLAY_SETTINGS = {
    'bag': Setting('', 'the experiment bag to replay (a folder with metadata.yaml)'),
    'speed': Setting(1.0, 'replay rate: 2 plays twice as fast as recorded [1]', 0.01, 1000.0),
    'topics': Setting([''], 'topics to replay; [""]: every topic of the bag'),
    'publish_clock': Setting(True, 'publish the bag time on /clock (for use_sim_time tools)'),
    'rate_hz': Setting(200.0, 'how often due messages go out, and /clock [Hz]', 1.0, 10000.0),
    'wait_for_subscribers': Setting(0, 'wait until every replayed topic has this many '
                                       'subscribers before the first message [1]', 0, 100),
    'wait_timeout_s': Setting(30.0, 'give up waiting for subscribers after this long [s]',
                              0.0, 3600.0),
}


def message_class(msgtype: str):
    """The Python class of 'pkg/msg/Name'."""
    package, _, name = msgtype.split('/')
    try:
        return getattr(importlib.import_module(f'{package}.msg'), name)
    except (ImportError, AttributeError) as err:
        raise ConfigError(f"the bag's type {msgtype!r} is not installed here: {err}") from err


def read_messages(bag: pathlib.Path, topics):
    """(log time [ns], topic, CDR bytes) of the bag in log-time order, and topic -> type."""
    if not (bag / 'metadata.yaml').is_file():
        raise ConfigError(f"parameter 'bag': '{bag}' is not a complete bag (no metadata.yaml)")
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if not topics or c.topic in topics]
        missing = set(topics) - {c.topic for c in connections}
        if missing:
            raise ConfigError(f"parameter 'topics': not in '{bag}': {', '.join(sorted(missing))}")
        types = {c.topic: c.msgtype for c in connections}
        messages = [(t, c.topic, bytes(raw)) for c, t, raw in reader.messages(connections)]
    messages.sort(key=lambda m: m[0])
    return messages, types


class ReplayNode(Node):
    def __init__(self):
        super().__init__('replay')
        s = declare_settings(self, REPLAY_SETTINGS)
        reject_unknown_overrides(self)
        if not s['bag']:
            raise ConfigError("parameter 'bag' is required: the experiment bag to replay")
        topics = [t for t in s['topics'] if t]
        self.messages, types = read_messages(pathlib.Path(s['bag']), topics)
        if not self.messages:
            raise ConfigError(f"parameter 'bag': '{s['bag']}' holds no message to replay")
        self.publishers_ = {
            topic: self.create_publisher(message_class(msgtype), topic,
                                         STATUS_QOS if topic == METADATA_TOPIC else SAMPLE_QOS)
            for topic, msgtype in types.items()}
        self.clock = None
        if s['publish_clock']:
            from rosgraph_msgs.msg import Clock
            self.clock, self.clock_msg = self.create_publisher(Clock, '/clock', 10), Clock()
        self.speed, self.wanted = s['speed'], s['wait_for_subscribers']
        self.wait_until = time.monotonic() + s['wait_timeout_s']
        self.next, self.start = 0, None
        self.finished, self.exit_code = False, 0
        self.timer = self.create_timer(1.0 / s['rate_hz'], self.tick)
        self.get_logger().info(f"replaying {len(self.messages)} messages of {s['bag']} on "
                               f"{', '.join(sorted(types))} at {self.speed:g}x")

    def _ready(self) -> bool:
        counts = {t: p.get_subscription_count() for t, p in self.publishers_.items()
                  if t != METADATA_TOPIC}
        if all(n >= self.wanted for n in counts.values()):
            return True
        if time.monotonic() > self.wait_until:
            self.get_logger().error(f'gave up: fewer than {self.wanted} subscribers within '
                                    f'wait_timeout_s on {counts}')
            self.finished, self.exit_code = True, 1
        return False

    def _publish_clock(self, bag_ns: int):
        if self.clock is not None:
            self.clock_msg.clock.sec, self.clock_msg.clock.nanosec = divmod(bag_ns,
                                                                            1_000_000_000)
            self.clock.publish(self.clock_msg)

    def tick(self):
        if self.start is None:
            if not self._ready():
                return
            self.start = time.monotonic()
        first_ns = self.messages[0][0]
        now_ns = first_ns + int((time.monotonic() - self.start) * self.speed * 1e9)
        while self.next < len(self.messages) and self.messages[self.next][0] <= now_ns:
            stamp, topic, raw = self.messages[self.next]
            self._publish_clock(stamp)
            self.publishers_[topic].publish(raw)
            self.next += 1
        if self.next < len(self.messages):
            self._publish_clock(min(now_ns, self.messages[self.next][0]))
        elif not self.finished:
            # Reliable streams: let every subscriber acknowledge before the process goes.
            for publisher in self.publishers_.values():
                publisher.wait_for_all_acked(Duration(seconds=5.0))
            self.finished = True
            self.get_logger().info(f'replayed {len(self.messages)} messages')


def main(args=None):
    run_node(ReplayNode, 'replay', args, until=lambda node: node.finished)


if __name__ == '__main__':
    main()
