"""driver: the lifecycle node a user runs on the real rig (same topics as plant_sim).

configure: open the transport (serial line protocol), arm the board's own watchdog
(`board_watchdog_s`: the board goes to 0 V by itself when the driver stops sending, e.g.
killed; a board that does not confirm it is refused) and set 0 V; activate: sample at
`rate_hz` (apply the safety layer's output, read the sensor, publish `actuator_state`);
deactivate: 0 V first, then stop sampling; cleanup: 0 V, close; shutdown: 0 V, close.
Subscribes `voltage_command`. The safety layer (clamp <= hard limit fixed at start-up,
slew-rate limit, watchdog on the steady clock, non-finite command -> 0 V) applies to every
backend. A transport error sets 0 V (if the device still listens) and goes to ErrorProcessing.
With `channels` > 1 (a stepper motor's strips on one board) it subscribes `device_command`
and publishes `device_state` instead, one safety layer per channel; configure refuses a
board that has another number of channels; a command of another count is refused (0 V on
every channel).
"""
import math
import time

from rcl_interfaces.msg import SetParametersResult
from rclpy.lifecycle import Node as LifecycleNode
from rclpy.lifecycle import TransitionCallbackReturn

from ipmc_common.ros.messages import RunFilter, actuator_state, device_state
from ipmc_common.ros.node import run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_common.ros.qos import SAMPLE_QOS as QOS
from ipmc_interfaces.msg import ActuatorState, DeviceCommand, DeviceState, VoltageCommand

from .errors import ConfigError, TransportError
from .safety import SafetyLayer
from .settings import DRIVER_SETTINGS
from .transport import SerialTransport

NODE_NAME = 'driver'


class DriverNode(LifecycleNode):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        p = declare_settings(self, DRIVER_SETTINGS)
        self.port, self.baud_rate, self.timeout_s = p['port'], p['baud_rate'], p['timeout_s']
        self.rate_hz, self.frame_id = p['rate_hz'], p['frame_id']
        self.channels = p['channels']
        self.layers = [SafetyLayer(hard_limit_v=p['hard_limit_v'], clamp_v=p['clamp_v'],
                                   slew_rate_v_per_s=p['slew_rate_v_per_s'],
                                   watchdog_s=p['watchdog_periods'] / self.rate_hz)
                       for _ in range(self.channels)]
        self.safety = self.layers[0]
        self.board_watchdog_s = p['board_watchdog_s']
        self.run_filter = RunFilter(p['run_id'], self.get_logger())
        if self.board_watchdog_s < 2.0 / self.rate_hz:
            raise ConfigError(f"'board_watchdog_s' must be at least 2 sample periods "
                              f'({2.0 / self.rate_hz:g} s at {self.rate_hz:g} Hz), got '
                              f'{self.board_watchdog_s:g} s')
        reject_unknown_overrides(self)
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.transport = None
        self.timer = None
        self.sequence = 0
        if self.channels > 1:
            self.pub = self.create_publisher(DeviceState, 'device_state', QOS)
            self.create_subscription(DeviceCommand, 'device_command', self.on_device_command,
                                     QOS)
        else:
            self.pub = self.create_publisher(ActuatorState, 'actuator_state', QOS)
            self.create_subscription(VoltageCommand, 'voltage_command', self.on_command, QOS)

    def on_set_parameters(self, params):
        for p in params:
            if p.name != 'clamp_v':
                return SetParametersResult(successful=False,
                                           reason=f"'{p.name}' can only be set at start-up")
            try:
                for layer in self.layers:
                    layer.set_clamp(p.value)
            except ConfigError as err:
                return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    # --- lifecycle --------------------------------------------------------------------------
    def on_configure(self, state):
        self.transport = SerialTransport(self.port, self.baud_rate, self.timeout_s)
        try:
            self.transport.open()
            if self.channels > 1:
                found = self.transport.channels()
                if found != self.channels:
                    raise TransportError(f'the board has {found} channel(s), the driver\'s '
                                         f"'channels' is {self.channels}")
            self.transport.arm_watchdog(self.board_watchdog_s)
            self._set_zero()
        except TransportError as err:
            self.get_logger().error(f'{err}; refusing the board: it must go to 0 V by itself '
                                    'when the driver stops (README, line protocol)')
            self.transport.close()
            self.transport = None
            return TransitionCallbackReturn.FAILURE
        self.get_logger().info(f'connected to {self.port}, board watchdog '
                               f'{self.board_watchdog_s:g} s, 0 V')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        for layer in self.layers:
            layer.zero()
        self.timer = self.create_timer(1.0 / self.rate_hz, self.on_tick)
        return super().on_activate(state)

    def on_deactivate(self, state):
        self.safe_stop()
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        self.safe_stop(close=True)
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self.safe_stop(close=True)
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        self.safe_stop(close=True)
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self):
        self.safe_stop(close=True)     # 0 V whatever state the node was in
        return super().destroy_node()

    def _set_zero(self):
        if self.channels > 1:
            self.transport.set_voltages([0.0] * self.channels)
        else:
            self.transport.set_voltage(0.0)

    def safe_stop(self, close=False):
        """0 V first, then stop sampling (and disconnect)."""
        for layer in self.layers:
            layer.zero()
        if self.timer is not None:
            self.destroy_timer(self.timer)
            self.timer = None
        if self.transport is not None:
            try:
                self._set_zero()
            except TransportError as err:
                self.get_logger().error(f'could not set 0 V: {err}')
            if close:
                self.transport.close()
                self.transport = None

    # --- sampling ---------------------------------------------------------------------------
    def on_command(self, msg: VoltageCommand):
        if not self.run_filter.accepts(msg):
            return
        fault = self.safety.command(msg.voltage, time.monotonic())
        if fault:
            self.get_logger().error(fault)

    def on_device_command(self, msg: DeviceCommand):
        if not self.run_filter.accepts(msg):
            return
        now = time.monotonic()
        volts = list(msg.voltages)
        if len(volts) != self.channels:
            self.get_logger().error(f'a command of {len(volts)} voltage(s) for '
                                    f'{self.channels} channels: 0 V on every channel')
            volts = [math.nan] * self.channels
        for layer, v in zip(self.layers, volts):
            fault = layer.command(v, now)
            if fault:
                self.get_logger().error(fault)

    def on_tick(self):
        now = time.monotonic()                      # steady clock: slew and watchdog
        stamp = self.get_clock().now().to_msg()     # the sample time: when its output was set
        was_stale = self.safety.stale
        voltages = [layer.output(now) for layer in self.layers]
        if self.safety.stale and not was_stale:
            self.get_logger().warning('no fresh command: watchdog holds 0 V')
        try:
            if self.channels > 1:
                self.transport.set_voltages(voltages)
                readings, angle = self.transport.read_channels(self.channels)
            else:
                self.transport.set_voltage(voltages[0])
                m = self.transport.read()
        except TransportError as err:
            self.get_logger().error(f'{err}: 0 V, sampling stopped')
            self.safe_stop()
            return
        # The board measures no tip angle and no force: NaN, the interface's "not measured".
        if self.channels > 1:
            unmeasured = [math.nan] * self.channels
            msg = device_state(stamp, self.frame_id, self.sequence,
                               [r.applied_voltage_v for r in readings],
                               [r.current_a for r in readings],
                               [r.displacement_m for r in readings], unmeasured, unmeasured,
                               angle)
        else:
            msg = actuator_state(stamp, self.frame_id, self.sequence, m.applied_voltage_v,
                                 m.current_a, m.displacement_m)
        # A SIGTERM shuts the context down under a running tick (rig.sh stopping the
        # graph): the sample has nobody to go to, and publishing it would raise.
        if self.context.ok():
            self.pub.publish(msg)
        self.sequence += 1


def main(args=None):
    run_node(DriverNode, NODE_NAME, args)


if __name__ == '__main__':
    main()
