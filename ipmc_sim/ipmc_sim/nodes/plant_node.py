"""plant_sim: a simulated device (by default the rig: IPMC + voltage driver + laser) as a
ROS 2 node.

Stands in for the hardware driver: subscribes `voltage_command`, publishes `actuator_state`
with the same message and meaning, so nothing downstream can tell the two apart.
Parameter `device` picks the device (ipmc_sim/devices/registry.py: cantilever, the default;
first_order_delay; rotary_joint, whose tip force and joint angle fill ActuatorState's
`force` and `joint_angle`; stepper_motor); the node then takes that device's own settings,
and refuses any other key. A device of several strips (the stepper motor) subscribes
`device_command` (DeviceCommand, one voltage per strip) and publishes `device_state`
(DeviceState: every strip and the shaft's angle) instead; a command with another count
of voltages, or a non-finite one, is refused and every strip held at 0 V.

Time modes
- realtime: a sampling thread of its own sleeps to absolute deadlines on the steady clock
  (the executor's timers jitter by milliseconds when it is busy); the latest command is held,
  and with none for `command_timeout_s` the plant goes to 0 V (a board's own watchdog).
  A tick more than one period late advances the model over the missed samples too, and their
  sequence numbers are skipped (a gap = a dropped sample).
- lockstep: the node publishes /clock and the state of sample k, then waits for the command
  answering k (`VoltageCommand.sequence == k`) before it advances. Experiments run as fast as
  the graph answers and the same seed gives the same data.

Service `reset` (ipmc_interfaces/srv/ResetPlant): back to rest at 0 V.
"""
import math
import sys
import threading
import time

import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from ipmc_common.ros.messages import RunFilter, actuator_state, device_state
from ipmc_common.ros.node import run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_common.ros.qos import SAMPLE_QOS
from ipmc_interfaces.msg import ActuatorState, DeviceCommand, DeviceState, VoltageCommand
from ipmc_interfaces.srv import ResetPlant

from ..devices.registry import DEVICE_SETTING, device_kind
from ..rig import PLANT_NODE_SETTINGS

NODE_NAME = 'plant_sim'
REANNOUNCE_S = 0.05


class PlantSimNode(Node):
    def __init__(self, **kwargs):
        # No parameter services: the parameters are fixed at start-up (and copied into every
        # bag), and six fewer services in the wait set make each lockstep sample ~15% faster.
        super().__init__(NODE_NAME, start_parameter_services=False, **kwargs)
        # The device first: its name says which settings table the others come from.
        device = declare_settings(self, {'device': DEVICE_SETTING})['device']
        kind = device_kind(device)
        self.settings = declare_settings(self, kind.settings)
        node_settings = declare_settings(self, PLANT_NODE_SETTINGS)
        reject_unknown_overrides(self)
        self.rig = kind.build(self.settings)
        self.multi = self.rig.actuator_count > 1       # DeviceState / DeviceCommand
        self.mode, self.frame_id = node_settings['time_mode'], node_settings['frame_id']
        self.command_timeout_s = node_settings['command_timeout_s']
        self.run_filter = RunFilter(node_settings['run_id'], self.get_logger())
        self.last_command_s = time.monotonic()

        if self.multi:
            self.state_pub = self.create_publisher(DeviceState, 'device_state', SAMPLE_QOS)
            self.create_subscription(DeviceCommand, 'device_command', self.on_command,
                                     SAMPLE_QOS)
        else:
            self.state_pub = self.create_publisher(ActuatorState, 'actuator_state', SAMPLE_QOS)
            self.create_subscription(VoltageCommand, 'voltage_command', self.on_command,
                                     SAMPLE_QOS)
        self.create_service(ResetPlant, '~/reset', self.on_reset)
        self.rest_v = (0.0,) * self.rig.actuator_count
        self.held_v = self.rest_v
        self.lock = threading.Lock()            # the rig: sampling thread vs reset service
        if self.mode == 'lockstep':
            self.clock_pub = self.create_publisher(Clock, '/clock', 10)
            # While no command arrives, sample k is announced again every REANNOUNCE_S: a
            # subscriber that joined late (or a controller armed after a reset) gets it.
            # Subscribers drop repeats by sequence number.
            self.advanced = False
            self.create_timer(REANNOUNCE_S, self.reannounce)
        else:
            self.period_s = self.rig.sample_period_s
            # The sampling thread must get the GIL soon after its deadline: Python hands it
            # over only every switch interval (5 ms by default), longer than a 500 Hz period.
            sys.setswitchinterval(min(sys.getswitchinterval(), self.period_s / 20))
            self.stopping = threading.Event()
            self.sampler = threading.Thread(target=self.sample_forever, daemon=True)
            self.sampler.start()
        self.get_logger().info(f'{device}, {self.mode} at '
                               f'{self.settings["sample_rate_hz"]:g} Hz')

    # --- lockstep -------------------------------------------------------------------------
    def reannounce(self):
        if not self.advanced:
            self.publish(self.rig.sample)
        self.advanced = False

    def voltages_of(self, msg):
        """The command's voltages, one per strip, or 0 V on every strip (said) when it has
        another count or a non-finite value."""
        volts = tuple(msg.voltages) if self.multi else (msg.voltage,)
        if len(volts) != self.rig.actuator_count:
            self.get_logger().error(f'a command of {len(volts)} voltage(s) for '
                                    f'{self.rig.actuator_count} strips: holding 0 V on all')
            return self.rest_v
        if not all(math.isfinite(v) for v in volts):
            self.get_logger().error(f'non-finite voltage command {volts!r}: holding 0 V')
            return self.rest_v
        return volts

    def on_command(self, msg):
        if not self.run_filter.accepts(msg):
            return
        volts = self.voltages_of(msg)
        if self.mode == 'realtime':
            self.held_v, self.last_command_s = volts, time.monotonic()
            return
        if msg.sequence != self.rig.sequence:
            return                     # an answer to an older sample: already advanced
        self.advanced = True
        self.publish(self.rig.advance(volts))

    # --- realtime -------------------------------------------------------------------------
    def sample_forever(self):
        start = time.monotonic()
        while not self.stopping.is_set():
            with self.lock:
                deadline = start + (self.rig.sequence + 1) * self.period_s
            delay = deadline - time.monotonic()
            if delay > 0 and self.stopping.wait(delay):
                return
            stamp = self.get_clock().now().to_msg()     # the sample is taken now
            due = int((time.monotonic() - start) / self.period_s + 1e-9)
            with self.lock:
                if due <= self.rig.sequence:      # woke a hair early: wait again
                    continue
                self.apply_command_timeout()
                while self.rig.sequence < due:   # late: catch up, the missed not published
                    sample = self.rig.advance(self.held_v)
            self.publish(sample, stamp)

    def apply_command_timeout(self):
        """No command for command_timeout_s: 0 V, as a rig board's own watchdog does when
        the driver or the controller has died."""
        stale = (self.command_timeout_s > 0 and self.held_v != self.rest_v
                 and time.monotonic() - self.last_command_s > self.command_timeout_s)
        if stale:
            self.held_v = self.rest_v
            self.get_logger().warning(f'no command for {self.command_timeout_s:g} s: 0 V')

    def destroy_node(self):
        if self.mode == 'realtime':
            self.stopping.set()
            self.sampler.join(timeout=2.0)
        return super().destroy_node()

    def on_reset(self, request, response):
        with self.lock:
            self.rig.reset()
            self.held_v = self.rest_v
        response.success = True
        response.message = 'at rest, 0 V'
        # Lockstep: sample next_sequence goes out with the next re-announcement, once the
        # caller has armed whatever must see it (recorder, controller).
        response.next_sequence = self.rig.sequence
        response.lockstep = self.mode == 'lockstep'
        return response

    def publish(self, sample, stamp=None):
        if self.mode == 'lockstep':
            stamp = rclpy.time.Time(nanoseconds=round(sample.time_s * 1e9)).to_msg()
            self.clock_pub.publish(Clock(clock=stamp))
        if self.multi:
            strips = sample.actuators
            self.state_pub.publish(device_state(
                stamp, self.frame_id, sample.sequence, [a.applied_voltage_v for a in strips],
                [a.current_a for a in strips], [a.displacement_m for a in strips],
                [a.tip_angle_rad for a in strips], [a.force_n for a in strips],
                sample.angle_rad))
            return
        # A free tip pushes on nothing: its force is not measured (NaN), nor is the angle of
        # a mechanism there is not (the cantilever's); the joint's are.
        strip = sample.only
        self.state_pub.publish(actuator_state(
            stamp, self.frame_id, sample.sequence, strip.applied_voltage_v, strip.current_a,
            strip.displacement_m, strip.tip_angle_rad, strip.force_n, sample.angle_rad))


def main(args=None):
    run_node(PlantSimNode, NODE_NAME, args)


if __name__ == '__main__':
    main()
