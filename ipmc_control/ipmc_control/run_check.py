"""Check a whole run's parameter files before any node starts (pure).

A section whose name is no node or job of the toolkit (a typo such as `drivr:` for
`driver:`) would be ignored by rcl, and the node would run on its defaults: refused here,
with the closest name. Every node section is checked against that node's settings table
(unknown keys, types, ranges, choices), whether the run starts the node or not; every job
section present is loaded by its job's own reader, and the run's job must have its section.
"""
import difflib

from ipmc_common.errors import ConfigError
from ipmc_common.parameter_files import BASE_SECTION, section
from ipmc_common.settings import check_settings
from ipmc_driver.settings import DRIVER_SETTINGS
from ipmc_sim.devices.registry import DEVICE_SETTING, device_settings
from ipmc_sim.rig import PLANT_NODE_SETTINGS

from .experiment_file import load_goal
from .node_settings import (
    CONTROLLER_SETTINGS,
    RECORDER_SETTINGS,
    RUNNER_SETTINGS,
    SEQUENCER_SETTINGS,
    SUPERVISOR_SETTINGS,
    sequence_settings,
)
from .studies.comparison import load_compare
from .studies.rig_study import load_study
from .studies.sweep import load_sweep
from .tuning_file import load_tune

# plant_sim's table depends on its `device` (node_table): the default device's here.
NODE_SETTINGS = {
    'plant_sim': {**device_settings(), **PLANT_NODE_SETTINGS},
    'driver': DRIVER_SETTINGS,
    'controller': CONTROLLER_SETTINGS,
    'recorder': RECORDER_SETTINGS,
    'experiment_runner': RUNNER_SETTINGS,
    'ift_supervisor': SUPERVISOR_SETTINGS,
    'stepper_sequencer': SEQUENCER_SETTINGS,
}
# Jobs whose section is a node's: run_stepper plays the stepper_sequencer's program.
JOB_NODE_SECTIONS = {'run_stepper': 'stepper_sequencer'}
JOB_READERS = {
    'run_experiment': load_goal,
    'tune': load_tune,
    'sweep': load_sweep,
    'compare': load_compare,
    'rig_study': load_study,
}
# Keys rclpy itself reads on any node.
_ROS_KEYS = ('use_sim_time', 'start_type_description_service')


def _flat(mapping, prefix=''):
    """Nested parameter mappings as rcl sees them: dotted names."""
    out = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            out.update(_flat(value, f'{prefix}{key}.'))
        else:
            out[f'{prefix}{key}'] = value
    return out


def node_table(name: str, params: dict):
    """The settings table of node `name` given its parameters: plant_sim's is that of the
    device its `device` names (the cantilever by default)."""
    if name == 'plant_sim':
        return {**device_settings(params.get('device', DEVICE_SETTING.default)),
                **PLANT_NODE_SETTINGS}
    return NODE_SETTINGS[name]


def check_run(document, job: str = None):
    """Raise ConfigError naming the first section or key that no node or job would take.
    `job`: the job the run starts (its section must be there)."""
    known = set(NODE_SETTINGS) | set(JOB_READERS) | {BASE_SECTION}
    for name in document:
        if name not in known:
            near = difflib.get_close_matches(name, sorted(known), n=1)
            hint = f"; did you mean '{near[0]}'?" if near else ''
            raise ConfigError(f"section '{name}' belongs to no node or job of this toolkit "
                              f"(nodes: {', '.join(NODE_SETTINGS)}; jobs: "
                              f"{', '.join(JOB_READERS)}){hint}")
    for name in NODE_SETTINGS:
        if name not in document:
            continue
        params = {k: v for k, v in _flat(section(document, name)).items()
                  if k not in _ROS_KEYS and not k.startswith('qos_overrides.')}
        try:
            check_settings(node_table(name, params), params, name)
        except ConfigError as err:
            raise ConfigError(f"section '{name}': {err}") from err
    for name, read in JOB_READERS.items():
        if name in document or name == job:
            try:
                read(document)
            except ConfigError as err:
                raise ConfigError(f"section '{name}': {err}") from err
    if job in JOB_NODE_SECTIONS and JOB_NODE_SECTIONS[job] not in document:
        raise ConfigError(f"job {job} needs a '{JOB_NODE_SECTIONS[job]}' section")
    _check_joint_loop(document)
    _check_stepper(document)


def stepper_program(document):
    """The stepper sequencer's program of a run and its dry run on the motor's model (the
    plant_sim section, device stepper_motor): (program, run), or a ConfigError saying why
    the motor would not turn (stepper_run.checked_program). The model is imported here:
    it is the only check that needs it."""
    from ipmc_sim.devices.registry import device_from_plant_section

    from .stepper_run import checked_program

    params = section(document, 'stepper_sequencer')
    plant = dict(section(document, 'plant_sim', required=False))
    device = plant.get('device', DEVICE_SETTING.default)
    if device != 'stepper_motor':
        raise ConfigError(f"section 'stepper_sequencer' needs plant_sim 'device' "
                          f'stepper_motor (its model checks the program), got {device!r}')
    motor = device_from_plant_section(plant)
    settings = sequence_settings(params)
    strips = int(settings.get('actuator_count', SEQUENCER_SETTINGS['actuator_count'].default))
    if strips != motor.actuator_count:
        raise ConfigError(f"section 'stepper_sequencer': 'actuator_count' {strips} but the "
                          f"motor (plant_sim) has {motor.actuator_count} strips")
    rate = float(params.get('rate_hz', SEQUENCER_SETTINGS['rate_hz'].default))
    if abs(rate - 1.0 / motor.sample_period_s) > 1e-9:
        raise ConfigError(f"section 'stepper_sequencer': 'rate_hz' {rate:g} Hz but the motor "
                          f"samples at {1.0 / motor.sample_period_s:g} Hz (plant_sim "
                          "'sample_rate_hz')")
    driver = section(document, 'driver', required=False)
    if 'channels' in driver and int(driver['channels']) != strips:
        raise ConfigError(f"section 'driver': 'channels' {driver['channels']} but the "
                          f"stepper_sequencer drives {strips} strips")
    try:
        return checked_program(settings, motor)
    except ConfigError as err:
        raise ConfigError(f"section 'stepper_sequencer': {err}") from err


def _check_stepper(document):
    """A stepper program the motor's model says will not turn is refused before anything
    moves (its layout, its pair angle and the dry run)."""
    if 'stepper_sequencer' in document:
        stepper_program(document)


def _check_joint_loop(document):
    """A loop on a joint's angle needs a device with a joint, and a reference within the
    joint's end stops: refused here, before the rig moves, not found at its stops."""
    controller = section(document, 'controller', required=False)
    if controller.get('measured_signal', 'displacement') != 'joint_angle':
        return
    plant = section(document, 'plant_sim', required=False)
    device = plant.get('device', DEVICE_SETTING.default)
    if device != 'rotary_joint':
        raise ConfigError(f"section 'controller': 'measured_signal' joint_angle needs a "
                          f"device with a joint (plant_sim 'device' rotary_joint), got "
                          f"{device!r}")
    limit = plant.get('joint_limit_rad', device_settings(device)['joint_limit_rad'].default)
    peaks = {}
    if 'run_experiment' in document:
        reference = load_goal(document).reference
        peaks["section 'run_experiment': 'reference'"] = max(
            [abs(reference.amplitude_m)] + [abs(v) for v in reference.levels_m])
    if 'tune' in document:
        # (Its reference: the stair step at +-target_m, or a reference of its own.)
        settings = load_tune(document).settings
        peaks["section 'tune': the normal experiment's reference"] = max(
            abs(v) for v in settings.normal_reference.sample(settings.samples,
                                                             1.0 / settings.sample_rate_hz))
    if 'sweep' in document:
        peaks["section 'sweep': 'targets_m'"] = max(abs(t) for t in load_sweep(document)[0])
    for where, peak in peaks.items():
        if peak > limit:
            raise ConfigError(f"{where} reaches {peak:g} rad, beyond the joint's end stops at "
                              f"+-{limit:g} rad (plant_sim 'joint_limit_rad'); the loop would "
                              'push it into its stops')
