"""stepper_sequencer: plays the stepper motor's open-loop program on a device of 2 or 4 strips.

Subscribes `device_state` (DeviceState); armed, it answers every state with a
`device_command` (DeviceCommand) carrying its sequence, the program's sample it plays
(`experiment_sample`: one per state answered, so in real time a dropped state delays the
program by a sample instead of skipping one, as the controller's loop does) and the
program's voltages for that sample (stepper_sequence.py: +V push, -V return, pause), for
the program's samples; idle it answers nothing, so a lockstep plant waits and a driver's
watchdog holds 0 V. The same in lockstep and in real time: it answers each state as it
comes. At each step's end it judges
the shaft's angle and logs a missed step (the shaft turned less than 45 degrees less
MISSED_STEP_TOLERANCE_RAD over it).

Service `~/start` (StartStepper): arm the program from `first_sequence`, for `samples`
samples at `sample_rate_hz` (both must be the program's); `~/stop` (std_srvs/Trigger): 0 V
on every strip, disarmed. Parameters: the program's (SEQUENCE_SETTINGS), `rate_hz` (the
device's sample rate) and `run_id`. The program is checked on the motor's model before
a run by check_config (rig.sh) and by run_stepper, not here: the node does not know the
motor.
"""
import math

from rclpy.node import Node
from std_srvs.srv import Trigger

from ipmc_common.ros.node import run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_common.ros.qos import SAMPLE_QOS as QOS
from ipmc_interfaces.msg import DeviceCommand, DeviceState
from ipmc_interfaces.srv import StartStepper

from .node_settings import SEQUENCER_SETTINGS, sequence_settings
from .stepper_sequence import MISSED_STEP_TOLERANCE_RAD, STEP_RAD, program_from_settings

NODE_NAME = 'stepper_sequencer'


class StepperSequencerNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        p = declare_settings(self, SEQUENCER_SETTINGS)
        reject_unknown_overrides(self)
        self.program = program_from_settings(sequence_settings(p))
        self.rate_hz, self.run_id = p['rate_hz'], p['run_id']
        self.samples = round(self.program.duration_s * self.rate_hz)
        self.step_ends = self.program.step_ends_s()
        self.armed = None               # first sequence of the run, while armed
        self.last_sequence = -1
        self.angles = {}                # experiment sample -> shaft angle [rad]
        self.judged = 0                 # steps judged so far
        self.answered = 0               # states answered: the program's next sample
        self.cmd_pub = self.create_publisher(DeviceCommand, 'device_command', QOS)
        self.create_subscription(DeviceState, 'device_state', self.on_state, QOS)
        self.create_service(StartStepper, '~/start', self.on_start)
        self.create_service(Trigger, '~/stop', self.on_stop)
        self.get_logger().info(f'{self.program.actuator_count} strips, '
                               f'{len(self.program.pushes)} steps of '
                               f'{self.program.step_time_s:g} s, {self.samples} samples')

    def on_start(self, request, response):
        if request.sample_rate_hz != self.rate_hz or request.samples != self.samples:
            response.accepted = False
            response.message = (f'the program runs {self.samples} samples at '
                                f'{self.rate_hz:g} Hz, asked {request.samples} at '
                                f'{request.sample_rate_hz:g} Hz')
            return response
        self.armed, self.last_sequence = request.first_sequence, request.first_sequence - 1
        self.angles, self.judged, self.answered = {}, 0, 0
        response.accepted, response.message = True, f'armed from {request.first_sequence}'
        return response

    def on_stop(self, _, response):
        if self.armed is not None:
            self.publish(self.last_sequence + 1, self.answered,
                         (0.0,) * self.program.actuator_count, None)
        self.armed = None
        response.success, response.message = True, 'stopped, 0 V on every strip'
        return response

    def on_state(self, msg: DeviceState):
        if self.armed is None or msg.sequence <= self.last_sequence:
            return                        # idle, before the run, or a repeat (re-announced)
        k = self.answered           # the program's sample: one per state answered
        if len(msg.applied_voltage) != self.program.actuator_count:
            self.get_logger().error(f'the device has {len(msg.applied_voltage)} strips, the '
                                    f'program drives {self.program.actuator_count}: stopped')
            self.armed = None
            return
        self.last_sequence = msg.sequence
        self.answered += 1
        self.angles[k] = msg.angle
        self.judge(k / self.rate_hz)
        if k >= self.samples:
            self.get_logger().info('program done')
            self.armed = None
            return
        self.publish(msg.sequence, k, self.program.voltages_at(k / self.rate_hz),
                     msg.header.stamp)

    def judge(self, time_s: float):
        """Say each step whose end has come: made, or missed (the turn over it)."""
        while self.judged < len(self.step_ends) and time_s >= self.step_ends[self.judged] - 1e-9:
            push = self.program.pushes[self.judged]
            start = self._angle_at(push.start_s)
            end = self._angle_at(self.step_ends[self.judged])
            turned = end - start
            if not math.isfinite(turned) or turned < STEP_RAD - MISSED_STEP_TOLERANCE_RAD:
                self.get_logger().warning(
                    f'missed step {push.step + 1} (strip {push.strip}): the shaft turned '
                    f'{math.degrees(turned):.1f} of 45 deg')
            else:
                self.get_logger().info(f'step {push.step + 1} (strip {push.strip}): '
                                       f'{math.degrees(turned):.1f} deg')
            self.judged += 1

    def _angle_at(self, time_s: float) -> float:
        """The last angle sampled at or before time_s (NaN before any)."""
        k = math.floor(time_s * self.rate_hz + 1e-9)
        while k >= 0 and k not in self.angles:
            k -= 1                                # a sample dropped in real time
        return self.angles[k] if k >= 0 else math.nan

    def publish(self, sequence: int, sample: int, voltages, stamp):
        cmd = DeviceCommand(sequence=sequence, experiment_sample=sample,
                            voltages=[float(v) for v in voltages], run_id=self.run_id)
        if stamp is not None:
            cmd.header.stamp = stamp
        self.cmd_pub.publish(cmd)


def main(args=None):
    run_node(StepperSequencerNode, NODE_NAME, args)


if __name__ == '__main__':
    main()
