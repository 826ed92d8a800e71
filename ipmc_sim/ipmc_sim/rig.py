"""The simulated rig, one sample at a time: the cantilever device (devices/device.py's
interface, one actuator), what the plant node and the device emulator run by default.

A real rig is sampled, not simulated in batches: at t_k the sensor is read while the
previous command is still held, then the new command is applied until t_{k+1}. `SimulatedRig`
keeps the plant state between samples and reproduces exactly that order (with the scalar
one-sample step of model/held_sample.py), so a closed loop around it behaves as one around the
hardware (no ROS here; nodes wrap it).
"""
import math

import numpy as np

from ipmc_common.errors import ConfigError
from ipmc_common.geometry import Geometry
from ipmc_common.settings import Setting, check_settings, defaults

from .devices.device import ActuatorReading, DeviceSample, Mechanism, checked_voltages
from .model.augmented import SampleAugmentations, load_model
from .model.driver import (
    VoltageDriver,
    current_limited_voltage,
    dead_band,
    output_resistance_voltage,
)
from .model.dynamics import MEDIA, BeamMode, ReadingPath, first_mode
from .model.held_sample import hold_sample
from .model.plant import Plant, PlantState
from .model.sensor import LaserSensor

BEAM_DYNAMICS = ('quasi_static', 'first_mode')

# The rig's settings, once: the plant_sim node declares a parameter per entry, the device
# emulator and the offline studies check a plant_sim section against the same table.
# Defaults: the chapter's IFT sample (35 x 10 x 0.2 mm, 5 mm clamped) in water, the
# LG10A65PU laser, 10 Hz, the chapter's quasi-static beam.
RIG_SETTINGS = {
    'parameters_file': Setting('config/materials/nafion_pt_table_2_2.yaml',
                               'material parameter YAML (Table 2.2), relative to the working '
                               "directory; a diagnose model.yaml's augmentations are applied"),
    'length_total_m': Setting(0.035, 'total IPMC length L_T [m]', 1e-4, 0.5),
    'length_clamped_m': Setting(0.005, 'clamped length L_C [m]', 0.0, 0.5),
    'width_m': Setting(0.010, 'width w [m]', 1e-4, 0.2),
    'thickness_m': Setting(0.0002, 'thickness t [m]', 1e-6, 0.01),
    'segment_length_m': Setting(1e-3, 'beam segment length [m]', 1e-5, 0.05),
    'laser_position_m': Setting(0.028, 'laser spot distance from the clamp edge along the '
                                'undeformed beam, at most L_B [m]', 1e-5, 0.5),
    'laser_resolution_m': Setting(3e-6, 'laser quantisation step, LG10A65PU: 3e-6 [m]',
                                  0.0, 1e-3),
    'laser_noise_m': Setting(0.0, 'laser noise standard deviation [m]', 0.0, 1e-3),
    'current_noise_a': Setting(0.0, 'current reading noise standard deviation (white, '
                               'Gaussian) [A]', 0.0, 1.0),
    'seed': Setting(0, 'seed of the laser and current noise', 0, 2 ** 31 - 1),
    'driver_limit_v': Setting(3.0, 'driver output limit [V]', 0.01, 10.0),
    'dead_band_v': Setting(0.0, 'dead band between the driver and the strip: the strip sees '
                           '0 V while |V| is within it and |V| less it beyond; the applied '
                           'voltage reported stays the driver output [V]', 0.0, 2.0),
    'allow_extrapolation': Setting(False, 'allow |V| beyond the identified 3 V (flagged)'),
    'sample_rate_hz': Setting(10.0, 'sample rate [Hz]', 1.0, 1000.0),
    'medium': Setting('water', 'medium around the strip: sets the added mass and damping of '
                      'the first bending mode (beam_dynamics first_mode)',
                      choices=tuple(MEDIA)),
    'beam_dynamics': Setting('quasi_static', 'quasi_static: the chapter model, the strip '
                             'takes its elastic curve at once; first_mode: its first bending '
                             'mode lies between the beam and the laser', choices=BEAM_DYNAMICS),
    'mode_frequency_hz': Setting(0.0, 'first bending mode in the medium; 0: computed from the '
                                 'geometry, E, strip_density_kg_per_m3 and the medium [Hz]',
                                 0.0, 1e4),
    'mode_damping_ratio': Setting(0.0, "damping ratio of that mode; 0: the medium's (water "
                                  '0.2, air 0.02)', 0.0, 10.0),
    'strip_density_kg_per_m3': Setting(2000.0, 'density of the strip, for the computed mode '
                                       '[kg/m^3]', 100.0, 30000.0),
    'sensor_delay_s': Setting(0.0, 'delay of the laser reading (between samples: linear) '
                              '[s]', 0.0, 10.0),
    'sensor_filter_s': Setting(0.0, 'time constant of the laser averaging, 0: none [s]',
                               0.0, 100.0),
}
RIG_DEFAULTS = defaults(RIG_SETTINGS)

# The plant_sim node's own settings besides the rig's (how it is clocked, how it stamps).
PLANT_NODE_SETTINGS = {
    'time_mode': Setting('realtime', 'realtime (wall clock) or lockstep (wait for the command '
                         'of every sample)', choices=('realtime', 'lockstep')),
    'frame_id': Setting('ipmc', 'frame_id of the published states'),
    'run_id': Setting('', 'identifier of the run; the actuator ignores commands of other '
                      'runs (rig.sh sets it; empty: no check)'),
    'command_timeout_s': Setting(0.25, 'realtime: with no command for this long the plant '
                                 "goes to 0 V, as a board's own watchdog does; 0: never [s]",
                                 0.0, 10.0),
}


class SimulatedRig:
    """A plant with a laser, stepped sample by sample with a zero-order-held voltage, and
    the physics a diagnosis added to it (model/augmented.py; none by default). A Device
    with one actuator, the strip; its tip free (force and angle NaN) unless it drives a
    mechanism."""

    actuator_count = 1

    def __init__(self, plant: Plant, sample_period_s: float, path: ReadingPath = None,
                 augmentations: SampleAugmentations = None, dead_band_v: float = 0.0,
                 current_noise_a: float = 0.0, mechanism: Mechanism = None):
        """`mechanism` (optional): what the tip drives (devices/rotary_joint.py's linkage);
        without one the tip is free."""
        if plant.sensor is None:
            raise ValueError('the simulated rig needs a plant with a laser sensor')
        self.augmentations = augmentations or SampleAugmentations()
        # The strip sees the driver's output through the band; the driver reports its
        # output. From the settings or from a model file's driver_dead_band, not both.
        if dead_band_v > 0 and self.augmentations.dead_band_v > 0:
            raise ConfigError("the model file's driver_dead_band and 'dead_band_v' both set "
                              'the dead band: keep one')
        dead_band_v = dead_band_v or self.augmentations.dead_band_v
        if not 0.0 <= dead_band_v < plant.driver.limit_v:
            raise ConfigError(f"'dead_band_v' must be in [0, {plant.driver.limit_v:g}) V (below "
                              f"the driver limit), got {dead_band_v!r}")
        if dead_band_v > 0 and (self.augmentations.current_limit_a is not None
                                or self.augmentations.output_resistance_ohm > 0):
            # (a file with both is refused by SampleAugmentations itself)
            raise ConfigError("driver_current_limit and a dead band ('dead_band_v') together "
                              'are not modelled: keep one')
        self.plant = plant
        self.dead_band_v = float(dead_band_v)
        self.dead_band_knee_v = self.augmentations.dead_band_knee_v     # [V], 0: sharp
        self.current_noise_a = float(RIG_SETTINGS['current_noise_a'].check('current_noise_a',
                                                                           current_noise_a))
        self.sample_period_s = float(sample_period_s)
        # Beam mode, delay and laser filter: a given path holds them all (rig_from_settings
        # merges the settings' and the augmentations'); else the augmentations' alone
        # (none: the chapter's quasi-static reading).
        self.path = path or ReadingPath(self.augmentations.beam_mode or BeamMode(),
                                        self.augmentations.sensor_delay_s,
                                        self.augmentations.sensor_lag_s,
                                        self.sample_period_s)
        self.mechanism = mechanism
        self.sequence = 0
        self.resets = -1
        self.reset()

    def reset(self):
        """Back to rest at 0 V; the sequence keeps counting so that samples stay unique
        (and a drying strip keeps drying). The n-th reset draws the laser noise from stream
        n of the seed: experiments after each other get independent noise (IFT's two
        experiments must), and the same seed replays the same series of experiments
        exactly. The current's noise has a stream of its own, so that adding it leaves
        the laser's series as it was."""
        self._state = PlantState()
        if self.mechanism is not None:
            self.mechanism.reset()
        self.resets += 1
        self._rng = np.random.default_rng([self.plant.sensor.seed, self.resets])
        self._current_rng = np.random.default_rng([self.plant.sensor.seed, self.resets, 1])
        self._sample = self._reading(self.at_rest(), at_rest=True)

    @property
    def driver_limit_v(self) -> float:
        """The driver's output limit [V]."""
        return self.plant.driver.limit_v

    @property
    def sample(self) -> DeviceSample:
        """The reading at the current sample t_k."""
        return self._sample

    def advance(self, voltages_v) -> DeviceSample:
        """Hold voltages_v[0] [V] (the one actuator's) over [t_k, t_k+1), then read the rig
        at t_k+1."""
        (voltage_v,) = checked_voltages(voltages_v, self.actuator_count)
        held, output_v = self.hold(voltage_v)
        self._sample = self._reading(held, applied_v=output_v)
        return self._sample

    # A device of several strips (devices/stepper_motor.py) drives each strip with these
    # three, so that its mechanism sees every strip's moment before any strip is read.
    def hold(self, voltage_v: float):
        """Hold voltage_v [V] over [t_k, t_k+1): the strip's HeldSample at t_k+1 and the
        driver's output [V] when a dead band lies after it (else None). Counts the
        sample."""
        limit = self.augmentations.current_limit_a
        if limit is not None:
            voltage_v = self._within_current_limit(voltage_v, limit)
        resistance = self.augmentations.output_resistance_ohm
        if resistance > 0:
            voltage_v = self._behind_output_resistance(voltage_v, resistance)
        output_v = None              # the driver's output: the voltage held, unless a band
        if self.dead_band_v > 0.0 or self.dead_band_knee_v > 0.0:
            output_v = float(self.plant.driver.apply(np.array([voltage_v]))[0][0])
            voltage_v = float(dead_band(output_v, self.dead_band_v, self.dead_band_knee_v))
        held = hold_sample(self.plant, self._state, voltage_v, self.sample_period_s,
                           self.augmentations.input_gain(voltage_v))
        self._state = held.state
        self.sequence += 1
        return held, output_v

    def strip_moment(self, held) -> float:
        """The strip's bending moment in a HeldSample [N m], with the diagnosis' stress
        augmentations."""
        return held.moment_nm * self.augmentations.stress_gain(
            held.stress_pa, self.sequence * self.sample_period_s,
            self.plant.params.youngs_modulus_pa)

    def at_rest(self):
        """The strip's HeldSample at rest, 0 V: what reset reads."""
        return hold_sample(self.plant, self._state, 0.0, 0.0)

    def _within_current_limit(self, command_v: float, limit_a: float) -> float:
        """The voltage a driver limiting its current to limit_a [A] holds from here
        (model/driver.py), from the capacitor voltages now."""
        command = self.plant.driver.apply(np.array([command_v]))[0]
        return float(current_limited_voltage(command, self._switch_current, limit_a,
                                             self.plant.rail_v)[0])

    def _behind_output_resistance(self, command_v: float, resistance_ohm: float) -> float:
        """The voltage at the strip behind the driver's output resistance [ohm] from here
        (model/driver.py), from the capacitor voltages now."""
        command = self.plant.driver.apply(np.array([command_v]))[0]
        return float(output_resistance_voltage(command, self._switch_current,
                                               resistance_ohm)[0])

    def _switch_current(self, voltage, index):
        # The strip's current just after switching to `voltage` from the state now.
        state = self._state
        return self.plant.circuit.switch_current(voltage, state.clamped_v[:, None],
                                                 state.beam_v[:, None])

    def _reading(self, held, at_rest=False, applied_v=None) -> DeviceSample:
        moment = self.strip_moment(held)
        push, angle = math.nan, math.nan     # the tip's push on the mechanism [N], its angle
        if self.mechanism is not None:
            push, angle = self.mechanism.advance(
                moment, self.plant.beam, 0.0 if at_rest else self.sample_period_s)
        strip = self.strip_reading(held, moment, push, at_rest, applied_v)
        return DeviceSample(self.sequence, self.sequence * self.sample_period_s, (strip,),
                            angle)

    def strip_reading(self, held, moment_nm: float, push_n: float, at_rest=False,
                      applied_v=None) -> ActuatorReading:
        """The strip read at t_k: under moment_nm [N m], its tip pushing push_n [N, +y] on
        a mechanism (0: touching nothing; NaN: no mechanism, free); its laser through the
        reading path (reset to it when at_rest); applied_v: the driver's output when it
        is not the voltage held [V]."""
        beam = self.plant.beam
        if push_n == 0.0 or math.isnan(push_n):
            quasi_static = float(beam.displacement_at_x(np.array([moment_nm]),
                                                        self.plant.sensor.position_m)[0])
            tip_angle = beam.free_tip_at(moment_nm)[2]
        else:            # held by the mechanism: the strip under its moment and the reaction
            quasi_static, tip_angle = beam.tip_loaded(moment_nm, -push_n,
                                                      self.plant.sensor.position_m)
        if at_rest:
            self.path.reset(quasi_static)
            seen = quasi_static
        else:
            seen = self.path.advance(quasi_static)
        reading = self.plant.sensor.observe(np.array([seen]), self._rng)
        current = self.augmentations.current_of(
            held.current_a, held.beam_current_a, held.stress_pa,
            self.sequence * self.sample_period_s, self.plant.params.youngs_modulus_pa) \
            + self.augmentations.extra_current_a(held.voltage_v)
        if self.current_noise_a > 0:
            current += self._current_rng.normal(0.0, self.current_noise_a)
        applied = held.voltage_v if applied_v is None else applied_v
        return ActuatorReading(applied, current, float(reading[0]), tip_angle, push_n)


def rig_from_settings(settings: dict, params=None, mechanism=None) -> SimulatedRig:
    """Build the rig from RIG_SETTINGS' keys (missing ones take the defaults); every value
    is checked against the table, and the combinations by the model's components. `params`
    (MaterialParameters) replaces the parameter file's own (its augmentations still apply):
    for studies that vary the material. `mechanism`: what the tip drives (none: free)."""
    s = check_settings(RIG_SETTINGS, settings, 'rig')
    geometry = Geometry(s['length_total_m'], s['length_clamped_m'], s['width_m'],
                        s['thickness_m'])
    file_params, augmentations = load_model(s['parameters_file'])
    params = params or file_params
    extra = SampleAugmentations(augmentations)
    plant = Plant(geometry, params, s['segment_length_m'], VoltageDriver(s['driver_limit_v']),
                  LaserSensor(s['laser_position_m'], s['laser_resolution_m'],
                              s['laser_noise_m'], s['seed']),
                  s['allow_extrapolation'])
    period = 1.0 / s['sample_rate_hz']
    mode, delay = beam_mode(s, geometry, params), s['sensor_delay_s']
    # The diagnosed mode and delay take the settings' place; both at once is ambiguous.
    if extra.beam_mode is not None:
        if mode.frequency_hz > 0:
            raise ConfigError(f"{s['parameters_file']}: its beam_inertia augmentation and "
                              "'beam_dynamics: first_mode' both set the first mode: keep one")
        mode = extra.beam_mode
    if extra.sensor_delay_s > 0:
        if delay > 0:
            raise ConfigError(f"{s['parameters_file']}: its sensor_delay augmentation and "
                              "'sensor_delay_s' both set the laser delay: keep one")
        delay = extra.sensor_delay_s
    lag = s['sensor_filter_s']
    if extra.sensor_lag_s > 0:
        if lag > 0:
            raise ConfigError(f"{s['parameters_file']}: its sensor_delay augmentation (a "
                              "first-order lag) and 'sensor_filter_s' both filter the laser: "
                              'keep one')
        lag = extra.sensor_lag_s
    return SimulatedRig(plant, period, ReadingPath(mode, delay, lag, period),
                        extra, s['dead_band_v'], s['current_noise_a'], mechanism)


def beam_mode(s: dict, geometry: Geometry, params) -> BeamMode:
    """The first bending mode the settings ask for (none for the quasi-static beam)."""
    if s['beam_dynamics'] == 'quasi_static':
        for name in ('mode_frequency_hz', 'mode_damping_ratio'):
            if s[name] != 0.0:
                raise ConfigError(f"'{name}' is set but 'beam_dynamics' is quasi_static: set "
                                  "beam_dynamics: first_mode for the mode to act")
        return BeamMode()
    mode = first_mode(geometry, params.youngs_modulus_pa, s['strip_density_kg_per_m3'],
                      s['medium'], s['mode_damping_ratio'])
    if s['mode_frequency_hz'] > 0.0:
        mode = BeamMode(s['mode_frequency_hz'], mode.damping_ratio)
    return mode


def device_part(section) -> dict:
    """The device's settings of a parameter file's plant_sim section: the node's own clock
    and frame settings (PLANT_NODE_SETTINGS) checked and set aside."""
    section = dict(section or {})
    node_only = {k: section.pop(k) for k in list(section) if k in PLANT_NODE_SETTINGS}
    check_settings(PLANT_NODE_SETTINGS, node_only, 'plant_sim')
    return section


def rig_from_plant_section(section: dict, params=None) -> SimulatedRig:
    """The rig of a parameter file's plant_sim section (device_part): what the studies run.
    `params` as for rig_from_settings."""
    return rig_from_settings(device_part(section), params)
