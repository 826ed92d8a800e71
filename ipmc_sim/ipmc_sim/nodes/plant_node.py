"""plant_sim: the simulated rig (IPMC + voltage driver + laser) as a ROS 2 node.

Stands in for the hardware driver: subscribes `voltage_command`, publishes `actuator_state`
with the same message and meaning, so nothing downstream can tell the two apart.

Time modes
- realtime: a sampling thread of its own sleeps to absolute deadlines on the steady clock
  (the executor's timers jitter by milliseconds when it is busy); the latest command is held.
  A tick more than one period late advances the model over the missed samples too, and their
  sequence numbers are skipped (a gap = a dropped sample).
- lockstep: the node publishes /clock and the state of sample k, then waits for the command
  answering k (`VoltageCommand.sequence == k`) before it advances. Experiments run as fast as
  the graph answers and the same seed gives the same data.

Service `reset` (ipmc_interfaces/srv/ResetPlant): back to rest at 0 V.
"""
import math
import threading
import time

import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from ipmc_interfaces.msg import ActuatorState, VoltageCommand
from ipmc_interfaces.srv import ResetPlant

from ..model.errors import ConfigError
from ..rig import RIG_DEFAULTS, rig_from_settings
from ..ros_qos import SAMPLE_QOS
from ..ros_messages import actuator_state
from ..ros_node import run_node
from ..ros_params import ParameterError, declare, reject_unknown_overrides

NODE_NAME = 'plant_sim'
REANNOUNCE_S = 0.05


# Description, low, high of each rig setting (defaults in ipmc_sim.rig.RIG_DEFAULTS).
RIG_PARAMETERS = {
    'parameters_file': ('material parameter YAML (Table 2.2), relative to the working '
                        'directory', None, None),
    'length_total_m': ('total IPMC length L_T [m]', 1e-4, 0.5),
    'length_clamped_m': ('clamped length L_C [m]', 0.0, 0.5),
    'width_m': ('width w [m]', 1e-4, 0.2),
    'thickness_m': ('thickness t [m]', 1e-6, 0.01),
    'segment_length_m': ('beam segment length [m]', 1e-5, 0.05),
    'laser_position_m': ('laser spot distance from the clamp edge along the undeformed beam '
                         '[m], in (0, L_B]', 1e-5, 0.5),
    'laser_resolution_m': ('laser quantisation step [m] (LG10A65PU: 3e-6)', 0.0, 1e-3),
    'laser_noise_m': ('laser noise standard deviation [m]', 0.0, 1e-3),
    'seed': ('seed of the laser noise', 0, 2 ** 31 - 1),
    'medium': ('medium around the strip, water or air (recorded; the quasi-static model has '
               'no medium-dependent term yet)', None, None),
    'driver_limit_v': ('driver output limit [V]', 0.01, 10.0),
    'allow_extrapolation': ('allow |V| beyond the identified 3 V (flagged)', None, None),
    'sample_rate_hz': ('sample rate [Hz]', 1.0, 1000.0),
    'mode_frequency_hz': ('first bending mode of the strip in its medium [Hz] (0: '
                          'quasi-static, the chapter model)', 0.0, 1e4),
    'mode_damping_ratio': ('damping ratio of that mode (water ~0.3, air ~0.02)', 1e-4, 10.0),
    'sensor_delay_s': ('delay of the laser reading [s], whole sample periods', 0.0, 10.0),
    'sensor_filter_s': ('time constant of the laser averaging [s] (0: none)', 0.0, 100.0),
}


def declare_rig(node):
    """Declare the rig parameters and build the rig; returns (SimulatedRig, settings)."""
    settings = {name: declare(node, name, RIG_DEFAULTS[name], description, low, high,
                              choices=('water', 'air') if name == 'medium' else None)
                for name, (description, low, high) in RIG_PARAMETERS.items()}
    try:
        return rig_from_settings(settings), settings
    except ConfigError as err:
        raise ParameterError(str(err)) from err


class PlantSimNode(Node):
    def __init__(self, **kwargs):
        # No parameter services: the parameters are fixed at start-up (and copied into every
        # bag), and six fewer services in the wait set make each lockstep sample ~15% faster.
        super().__init__(NODE_NAME, start_parameter_services=False, **kwargs)
        self.rig, self.settings = declare_rig(self)
        self.mode = declare(self, 'time_mode', 'realtime', 'realtime (wall clock) or '
                            'lockstep (advance on each answered command, publish /clock)',
                            choices=('realtime', 'lockstep'))
        self.frame_id = declare(self, 'frame_id', 'ipmc', 'frame_id of the published states')
        reject_unknown_overrides(self)

        self.state_pub = self.create_publisher(ActuatorState, 'actuator_state', SAMPLE_QOS)
        self.create_subscription(VoltageCommand, 'voltage_command', self.on_command,
                                 SAMPLE_QOS)
        self.create_service(ResetPlant, '~/reset', self.on_reset)
        self.held_v = 0.0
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
            self.stopping = threading.Event()
            self.sampler = threading.Thread(target=self.sample_forever, daemon=True)
            self.sampler.start()
        self.get_logger().info(f'{self.mode} at {self.settings["sample_rate_hz"]:g} Hz, '
                               f'laser at {self.settings["laser_position_m"]:g} m')

    # --- lockstep -------------------------------------------------------------------------
    def reannounce(self):
        if not self.advanced:
            self.publish(self.rig.sample)
        self.advanced = False

    def on_command(self, msg: VoltageCommand):
        v = msg.voltage
        if not math.isfinite(v):
            self.get_logger().error(f'non-finite voltage command {v!r}: holding 0 V')
            v = 0.0
        if self.mode == 'realtime':
            self.held_v = v
            return
        if msg.sequence != self.rig.sequence:
            return                     # an answer to an older sample: already advanced
        self.advanced = True
        self.publish(self.rig.advance(v))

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
                while self.rig.sequence < due:   # late: catch up, the missed not published
                    sample = self.rig.advance(self.held_v)
            self.publish(sample, stamp)

    def destroy_node(self):
        if self.mode == 'realtime':
            self.stopping.set()
            self.sampler.join(timeout=2.0)
        return super().destroy_node()

    def on_reset(self, request, response):
        with self.lock:
            self.rig.reset()
            self.held_v = 0.0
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
        self.state_pub.publish(actuator_state(
            stamp, self.frame_id, sample.sequence, sample.applied_voltage_v, sample.current_a,
            sample.displacement_m, sample.tip_angle_rad,
            0.0))                  # force: a free tip has nothing to push against


def main(args=None):
    run_node(PlantSimNode, NODE_NAME, args)


if __name__ == '__main__':
    main()
