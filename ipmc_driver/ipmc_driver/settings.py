"""The driver node's parameters, as a settings table (pure): the node declares one ROS
parameter per entry, and the run check (ipmc_control.run_check) tests a `driver:` section
against the same table before any node starts."""
from ipmc_common.settings import Setting

DRIVER_SETTINGS = {
    'port': Setting('/dev/ttyUSB0', 'serial port of the rig board'),
    'baud_rate': Setting(115200, 'serial baud rate [1/s]', 1200, 4000000),
    'timeout_s': Setting(0.25, 'answer timeout of the board [s]', 0.001, 5.0),
    'rate_hz': Setting(10.0, 'sample rate [Hz]', 1.0, 1000.0),
    'frame_id': Setting('ipmc', 'frame_id of the published states'),
    'hard_limit_v': Setting(3.0, 'hard output limit, fixed at start-up [V]', 0.01, 10.0),
    'clamp_v': Setting(3.0, 'output clamp, changeable at run time, never above hard_limit_v '
                       '[V]', 0.01, 10.0),
    'slew_rate_v_per_s': Setting(100.0, 'largest output change per second [V/s]', 0.01, 1e6),
    'watchdog_periods': Setting(3, 'periods without a fresh command before the output goes '
                                'to 0 V', 1, 1000),
    'run_id': Setting('', 'identifier of the run; the actuator ignores commands of other '
                      'runs (rig.sh sets it; empty: no check)'),
    'channels': Setting(1, 'channels of the board: 1 (one strip: actuator_state and '
                        'voltage_command) or more (a stepper motor\'s strips: device_state '
                        'and device_command, one entry per channel); the board must have as '
                        'many [1]', 1, 64),
    'board_watchdog_s': Setting(0.25, "the board's own watchdog, armed at configure: with no "
                                'SET for this long the board goes to 0 V by itself, at least '
                                '2 sample periods [s]', 0.01, 10.0),
}
