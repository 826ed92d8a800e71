"""The parameters of ipmc_control's nodes, as settings tables (pure): each node declares one
ROS parameter per entry, and the run check (run_check.py) tests a parameter file's sections
against the same tables before any node starts."""
from ipmc_common.parameter_files import section
from ipmc_common.settings import Setting

from .pid import ANTI_WINDUP, DERIVATIVE_ON, GAIN_LIMIT, REPORT_LAG_LIMIT
from .schedule import CHAPTER_COEFFICIENTS
from .signals import MEASURED_SIGNALS, gain_units
from .stepper_sequence import SEQUENCE_SETTINGS

GAIN_UNITS = gain_units('m')                                # the laser's loop
_INITIAL_GAINS = {'kp': 1000.0, 'ki': 500.0, 'kd': 0.0}     # the chapter's

CONTROLLER_SETTINGS = {
    'rate_hz': Setting(10.0, 'PID sample rate; the actuator must sample at this rate [Hz]',
                       1.0, 1000.0),
    **{name: Setting(_INITIAL_GAINS[name], f'{name} [{GAIN_UNITS[name]}]', 0.0, GAIN_LIMIT)
       for name in ('kp', 'ki', 'kd')},
    'output_min_v': Setting(-3.0, 'lower output limit [V]', -10.0, 10.0),
    'output_max_v': Setting(3.0, 'upper output limit [V]', -10.0, 10.0),
    'anti_windup': Setting('clamping', 'anti-windup scheme', choices=ANTI_WINDUP),
    'tracking_time_s': Setting(1.0, 'back-calculation tracking time constant [s]', 1e-3, 1e3),
    'derivative_filter_s': Setting(0.0, 'time constant of the derivative filter, 0: none [s]',
                                   0.0, 1e3),
    'derivative_on': Setting('measurement', 'what the D term differentiates',
                             choices=DERIVATIVE_ON),
    'report_lag_samples': Setting(2, "samples by which the actuator's report of the applied "
                                  'voltage may lag the command (a driver board\'s round trip): '
                                  'an applied voltage within the last 1 + this outputs is not '
                                  'a limit [samples]', 0, REPORT_LAG_LIMIT),
    **{f'schedule_{name}_a': Setting(CHAPTER_COEFFICIENTS[name][0],
                                     f'gain schedule slope a of {name} = a ln(r) + b '
                                     f'[{GAIN_UNITS[name]}]', -1e6, 1e6)
       for name in ('kp', 'ki', 'kd')},
    **{f'schedule_{name}_b': Setting(CHAPTER_COEFFICIENTS[name][1],
                                     f'gain schedule offset b of {name} [{GAIN_UNITS[name]}]',
                                     -1e7, 1e7)
       for name in ('kp', 'ki', 'kd')},
    'run_id': Setting('', 'identifier of the run, stamped on every command; the actuator '
                      'ignores other runs (rig.sh sets it; empty: no check)'),
    'schedule_cutoff_m': Setting(3e-4, 'schedule cut-off: gains held below this |reference| '
                                 '[m, or rad on a joint]', 1e-6, 0.1),
    'measured_signal': Setting('displacement', 'the field of actuator_state the loop '
                               'controls: displacement (the laser, [m]) or joint_angle (the '
                               "rotary joint's angle, [rad]: the reference, the error and the "
                               'gains are then per radian)', choices=MEASURED_SIGNALS),
}

RECORDER_SETTINGS = {
    'flush_period_s': Setting(1.0, 'period of bag flushes, the most a killed recorder loses '
                              '[s]', 0.05, 60.0),
    'status_period_s': Setting(0.1, 'period of the status messages while recording [s]',
                               0.01, 10.0),
}

RUNNER_SETTINGS = {
    'bag_root': Setting('bags', 'directory the experiment bags go under'),
    'plant_reset_service': Setting('plant_sim/reset', 'reset service of a simulated plant; '
                                   'empty: wait for the rig to be at rest'),
    'rest_window_s': Setting(5.0, 'rest detection window [s]', 0.1, 600.0),
    'rest_tolerance_m': Setting(5e-6, 'largest drift of the mean reading across the window at '
                                'rest [m]', 0.0, 1e-3),
    'rest_timeout_s': Setting(120.0, 'longest wait for rest [s]', 1.0, 3600.0),
    'start_margin_s': Setting(0.5, 'real-time mode: delay from arming to the first sample [s]',
                              0.05, 10.0),
    'sample_timeout_s': Setting(10.0, 'abort when no sample arrives for this long [s]',
                                0.1, 600.0),
    'recorder_timeout_s': Setting(1.0, 'stop the experiment (0 V) when the recorder has sent '
                                  'no status for this long [s]', 0.2, 60.0),
    'config_files': Setting([''], 'parameter YAML files of this graph, copied into every bag'),
}

SEQUENCER_SETTINGS = {
    **SEQUENCE_SETTINGS,
    'rate_hz': Setting(10.0, "the device's sample rate: the program's samples are its "
                       '[Hz]', 1.0, 1000.0),
    'run_id': Setting('', 'identifier of the run, stamped on every command; the device '
                      'ignores other runs (rig.sh sets it; empty: no check)'),
}


def sequence_settings(parameters: dict) -> dict:
    """The program's own settings (SEQUENCE_SETTINGS) of the sequencer's parameters."""
    return {k: v for k, v in parameters.items() if k in SEQUENCE_SETTINGS}


SUPERVISOR_SETTINGS = {
    'state_dir': Setting('ift_state', 'directory of the session state files (resume after a '
                         'kill)'),
    'controller_node': Setting('controller', 'name of the controller node whose parameters '
                               'define the PID being tuned'),
    'experiment_timeout_s': Setting(600.0, 'longest wait for one experiment [s]', 1.0,
                                    86400.0),
}


def measured_signal(document) -> str:
    """The signal a run's controller closes the loop on (its section's `measured_signal`,
    checked; default displacement)."""
    controller = section(document, 'controller', required=False)
    return CONTROLLER_SETTINGS['measured_signal'].check(
        'measured_signal', controller.get('measured_signal', 'displacement'))
