"""QoS of the rig's sample streams, shared by every node of every ipmc package.

Every sample matters (the recorder must hold each one, the runner scores each one, lockstep
waits for each command), so the streams are reliable and keep all history: a subscriber that
falls behind delays the sender instead of silently losing samples.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SAMPLE_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL,
                        reliability=ReliabilityPolicy.RELIABLE)

# Status topics (e.g. the recorder's): the latest message stays for a subscriber that joins
# late, so it never waits a whole period to learn the state.
STATUS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
