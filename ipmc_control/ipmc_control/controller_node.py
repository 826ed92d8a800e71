"""controller: discrete PID or gain-scheduled PID closing the loop on the actuator.

Subscribes `actuator_state`; answers every state with a `voltage_command` carrying its
sequence number, and publishes `controller_state`. Idle (no experiment) it answers nothing,
so a driver's watchdog holds 0 V and a lockstep plant waits.
Service `~/start_experiment` (StartExperiment) loads a reference and gains and arms the
controller for the state `first_sequence`; `~/stop` (std_srvs/Trigger) ends it with 0 V.
Gains are also parameters (kp, ki, kd) and can be changed while running, without a bump.
`measured_signal` picks what it controls: the laser's `displacement` [m] (default) or a
rotary joint's `joint_angle` [rad] (reference, error and gains then per radian).
"""
import math

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from ipmc_common.ros.node import run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_common.ros.qos import SAMPLE_QOS as QOS
from ipmc_interfaces.msg import ActuatorState, ControllerState, VoltageCommand
from ipmc_interfaces.srv import StartExperiment

from .errors import ConfigError
from .messages import reference_from_msg
from .node_settings import CONTROLLER_SETTINGS
from .pid import Gains, Pid, PidConfig
from .schedule import LogGainSchedule, schedule_from_parameters

NODE_NAME = 'controller'


class ControllerNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        p = declare_settings(self, CONTROLLER_SETTINGS)
        self.rate_hz, self.run_id = p['rate_hz'], p['run_id']
        self.measured_signal = p['measured_signal']     # the ActuatorState field it controls
        gains = {name: p[name] for name in ('kp', 'ki', 'kd')}
        self.config = PidConfig(
            period_s=1.0 / self.rate_hz, output_min_v=p['output_min_v'],
            output_max_v=p['output_max_v'], anti_windup=p['anti_windup'],
            tracking_time_s=p['tracking_time_s'], derivative_filter_s=p['derivative_filter_s'],
            derivative_on=p['derivative_on'], report_lag_samples=p['report_lag_samples'])
        self.schedule = schedule_from_parameters(p)
        reject_unknown_overrides(self)

        self.pid = Pid(Gains(**gains), self.config)
        self.mode = 'idle'
        self.experiment = None          # (reference, first_sequence, samples, scheduled)
        self.sample = 0
        self.last_sequence = -1
        self.last_stamp = None          # commands carry the stamp of the state they answer
        self.cmd_pub = self.create_publisher(VoltageCommand, 'voltage_command', QOS)
        self.state_pub = self.create_publisher(ControllerState, 'controller_state', QOS)
        self.create_subscription(ActuatorState, 'actuator_state', self.on_state, QOS)
        self.create_service(StartExperiment, '~/start_experiment', self.on_start)
        self.create_service(Trigger, '~/stop', self.on_stop)
        self.add_on_set_parameters_callback(self.on_set_parameters)

    def on_set_parameters(self, params):
        """Run-time changes, checked first: gains (applied bumplessly) at any time; the
        schedule (schedule_*) between experiments; everything else only at start-up."""
        new = dict(kp=self.pid.gains.kp, ki=self.pid.gains.ki, kd=self.pid.gains.kd)
        schedule = {name: list(getattr(self.schedule, name)) for name in ('kp', 'ki', 'kd')}
        cutoff, schedule_changed = self.schedule.cutoff_m, False
        for p in params:
            if p.name in new:
                new[p.name] = p.value
            elif p.name.startswith('schedule_') and self.experiment is None:
                schedule_changed = True
                if p.name == 'schedule_cutoff_m':
                    cutoff = p.value
                else:                                   # schedule_<gain>_<a|b>
                    _, gain, which = p.name.split('_')
                    schedule[gain]['ab'.index(which)] = p.value
            else:
                return SetParametersResult(successful=False, reason=(
                    f"'{p.name}' can only be set between experiments"
                    if p.name.startswith('schedule_') else
                    f"'{p.name}' can only be set at start-up"))
        try:
            gains = Gains(**new)
            if schedule_changed:
                self.schedule = LogGainSchedule(**{k: tuple(v) for k, v in schedule.items()},
                                                cutoff_m=cutoff)
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self.pid.set_gains(gains)
        return SetParametersResult(successful=True)

    def on_start(self, request, response):
        response.accepted = False
        try:
            if self.experiment is not None:
                raise ConfigError('an experiment is running; stop it first')
            if request.samples < 1:
                raise ConfigError(f"'samples' must be >= 1, got {request.samples}")
            if not math.isclose(request.sample_rate_hz, self.rate_hz, rel_tol=1e-9):
                raise ConfigError(f"'sample_rate_hz' must equal the controller's rate_hz = "
                                  f"{self.rate_hz:g} Hz, got {request.sample_rate_hz:g}")
            if request.mode not in ('pid', 'gain_scheduled'):
                raise ConfigError(f"'mode' must be pid or gain_scheduled, got {request.mode!r}")
            reference = reference_from_msg(request.reference)
            gains = (self.schedule.gains(reference.at(0.0)) if request.mode == 'gain_scheduled'
                     else Gains(request.kp, request.ki, request.kd))
        except ConfigError as err:
            response.message = str(err)
            return response
        self.pid = Pid(gains, self.config)
        self.set_parameters([Parameter('kp', value=gains.kp), Parameter('ki', value=gains.ki),
                             Parameter('kd', value=gains.kd)])
        self.experiment = (reference, request.first_sequence, request.samples,
                           request.mode == 'gain_scheduled')
        self.mode, self.sample = request.mode, 0
        # Sequences count per actuator process: a restarted driver starts again from 0.
        self.last_sequence = request.first_sequence - 1
        response.accepted, response.message = True, f'armed for sequence {request.first_sequence}'
        return response

    def on_stop(self, request, response):
        running = self.experiment is not None
        self.finish()
        response.success = True
        response.message = 'stopped, 0 V' if running else 'was idle; 0 V sent'
        return response

    def finish(self):
        """End of an experiment (or stop): 0 V for the next sample, back to idle."""
        self.experiment, self.mode = None, 'idle'
        self.publish_command(self.last_sequence + 1, 0.0, self.last_stamp)

    def on_state(self, msg: ActuatorState):
        if msg.sequence <= self.last_sequence or self.experiment is None:
            return                      # a repeat, or idle
        reference, first, samples, scheduled = self.experiment
        if msg.sequence < first:
            return
        self.last_sequence, self.last_stamp = msg.sequence, msg.header.stamp
        r = reference.at(self.sample / self.rate_hz)
        if scheduled:
            gains = self.schedule.gains(r)
            if gains != self.pid.gains:
                self.pid.set_gains(gains)
        y = getattr(msg, self.measured_signal)     # NaN (no such reading): 0 V out
        out = self.pid.update(r, y, msg.applied_voltage)
        self.publish_command(msg.sequence, out.output_v, msg.header.stamp)
        state = ControllerState()
        state.header.stamp = msg.header.stamp
        state.header.frame_id = msg.header.frame_id
        state.sequence = msg.sequence
        state.experiment_sample = self.sample
        state.reference = r
        state.measurement = y
        state.error = r - y                         # e = r - y, the sign used everywhere
        state.output = out.output_v
        state.kp, state.ki, state.kd = self.pid.gains.kp, self.pid.gains.ki, self.pid.gains.kd
        state.mode = self.mode
        state.saturated = out.saturated
        state.actuator_limited = out.previous_limited
        self.state_pub.publish(state)
        self.sample += 1
        if self.sample == samples:
            self.finish()

    def publish_command(self, sequence: int, voltage: float, stamp=None):
        cmd = VoltageCommand()
        cmd.header.stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        cmd.sequence = max(sequence, 0)
        cmd.voltage = voltage
        cmd.run_id = self.run_id
        self.cmd_pub.publish(cmd)


def main(args=None):
    run_node(ControllerNode, NODE_NAME, args)


if __name__ == '__main__':
    main()
