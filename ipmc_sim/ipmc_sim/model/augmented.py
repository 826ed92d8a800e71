"""Physics a diagnosis added to the chapter's model, sample by sample (pure).

`diagnose` writes a model file: the calibrated Table 2.2 entries and an `augmentations:`
list, each `{name, variant, parameters, std_error}`. The simulated rig (plant_sim, the
device emulator, the offline studies) applies them here, with the same equations as the
diagnosis library fits (ipmc_identification/diagnosis/augmentations.py, on whole
recordings; tests hold the two equal):

* dehydration_drift: the stress times g(t) = g0 - r tau (1 - exp(-t / tau)), t the rig's
  operating time since it was made (it keeps running across resets); through the polymer,
  the current as well times 1 - s (1 - g / g0) (s: current_share);
* direction_asymmetry, by voltage sign: the coupling input times g+ (V >= 0) or g-;
  by bending direction: the stress times g+ (stress >= 0) or g-;
* electrode_resistance_strain, resistance in proportion to strain: the stress divided by
  f = 1 + beta eps (cracking electrodes at the surface strain eps = |sigma / E| of a free
  strip, r |sigma / E| of a blocked one); paths lost exponentially with strain: times
  f = exp(-beta eps); the free section's current times 1 - s (1 - f), s the
  current_share (0, or left out: the stress alone);
* electrolysis_current: the current plus a Faradaic one of the sign of V from the
  decomposition voltage V_d on, bending nothing: through the branch's conductance G_F
  behind Tafel kinetics of slope b and exchange current i0 (model/electrolysis.py); linear
  above its onset, G_F max(|V| - V_d, 0), with b = 0 (or left out). The variant says which
  form diagnose fitted; the equation is the same;
* beam_inertia: the first bending mode (frequency, damping) before the laser;
* sensor_delay: the laser reading delayed by delay_s (variant transport delay) or lagging
  behind it with the time constant lag_s (variant first-order lag, the reading path's
  filter);
* driver_current_limit, hard limit: over each sample the driver holds the command, or,
  when the current at the switch would exceed current_limit_a, the voltage at which it
  equals +-current_limit_a (the strip's circuit current; the Faradaic one of
  electrolysis_current is not counted); output resistance: the strip sees v = command -
  R I(v) over each sample, I its current at the switch to v, R output_resistance_ohm
  (current_limit_a then unused);
* driver_dead_band: the strip sees the driver's output through a dead band of +-width_v,
  0 V within it and |V| - width_v beyond, its knee rounded over about +-knee_v
  (model/driver.py: dead_band; knee_v 0, or left out: sharp); the applied voltage
  reported stays the driver's output. `calibrate` also holds it (the recordings' input
  passes through it).
"""
from dataclasses import dataclass, field, replace
import math
from typing import Dict, Optional, Tuple

import numpy as np

from ipmc_common.parameter_files import read_yaml_file

from .driver import current_driven_input, dead_band
from .dynamics import BeamMode, ReadingPath
from .electrolysis import faradaic_current
from .errors import ConfigError
from .parameters import MaterialParameters, parameters_from_mapping
from .plant import Plant, SimulationResult

# name -> {parameter: (low, high)}: the ranges a model file's values must lie in (the
# diagnosis library fits within them).
PARAMETERS = {
    'dehydration_drift': {'rate_per_s': (0.0, 10.0), 'time_constant_s': (0.1, 1e9),
                          'gain_at_start': (0.0, 10.0), 'current_share': (0.0, 2.0)},
    'direction_asymmetry': {'gain_positive': (0.0, 10.0), 'gain_negative': (0.0, 10.0)},
    'electrode_resistance_strain': {'strain_sensitivity': (0.0, 1e6),
                                    'blocked_strain_ratio': (0.0, 10.0),
                                    'current_share': (0.0, 1.0)},
    'electrolysis_current': {'conductance_s': (0.0, 10.0),
                             'decomposition_voltage_v': (0.0, 10.0),
                             'tafel_slope_v': (0.0, 1.0),
                             'exchange_current_a': (1e-15, 10.0)},
    'beam_inertia': {'frequency_hz': (0.01, 1e4), 'damping_ratio': (1e-3, 10.0)},
    'sensor_delay': {'delay_s': (0.0, 10.0), 'lag_s': (0.0, 100.0)},
    'driver_current_limit': {'current_limit_a': (1e-9, 1e3),
                             'output_resistance_ohm': (0.0, 1e4)},
    'driver_dead_band': {'width_v': (0.0, 2.0), 'knee_v': (0.0, 2.0)},
}
# Parameters a model file may leave out (written before they existed), with the value that
# keeps the physics as it was.
OPTIONAL = {'electrode_resistance_strain': {'blocked_strain_ratio': 1.0, 'current_share': 0.0},
            'sensor_delay': {'lag_s': 0.0},
            'driver_current_limit': {'output_resistance_ohm': 0.0},
            'dehydration_drift': {'current_share': 0.0},
            'electrolysis_current': {'tafel_slope_v': 0.0, 'exchange_current_a': 1.0},
            'driver_dead_band': {'knee_v': 0.0}}
VARIANTS = {'sensor_delay': ('transport delay', 'first-order lag'),
            'driver_current_limit': ('hard limit', 'output resistance'),
            'dehydration_drift': ('', 'through the polymer'),
            'direction_asymmetry': ('by voltage sign', 'by bending direction'),
            'electrode_resistance_strain': ('resistance in proportion to strain',
                                            'paths lost exponentially with strain'),
            'electrolysis_current': ('linear above its onset',
                                     'Tafel kinetics behind a resistance')}
# The variant of an entry that leaves it out (written when its name had only one form).
DEFAULT_VARIANT = {'electrolysis_current': 'linear above its onset',
                   'sensor_delay': 'transport delay',
                   'driver_current_limit': 'hard limit'}


@dataclass(frozen=True)
class AugmentationEntry:
    """One entry of a model file's `augmentations:` list."""

    name: str
    values: Dict[str, float]
    variant: str = ''
    std_error: Dict[str, float] = field(default_factory=dict)

    def __getitem__(self, key: str) -> float:
        # An entry made in code may leave out what a file may (OPTIONAL): the same value.
        if key not in self.values and key in OPTIONAL.get(self.name, {}):
            return OPTIONAL[self.name][key]
        return self.values[key]


def augmentation_from_mapping(entry, where: str) -> AugmentationEntry:
    """An entry, every key and value checked (the field and the accepted range named)."""
    if not isinstance(entry, dict) or 'name' not in entry:
        raise ConfigError(f"{where}: must be a mapping with 'name' and 'parameters'")
    name = entry['name']
    if name not in PARAMETERS:
        raise ConfigError(f"{where}.name: unknown augmentation {name!r}; accepted: "
                          f"{', '.join(PARAMETERS)}")
    unknown = sorted(set(entry) - {'name', 'variant', 'parameters', 'std_error'})
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; accepted: name, variant, "
                          'parameters, std_error')
    variant = entry.get('variant') or DEFAULT_VARIANT.get(name, '')
    if name in VARIANTS and variant not in VARIANTS[name]:
        raise ConfigError(f"{where}.variant: {name} needs one of "
                          f"{', '.join(repr(v) for v in VARIANTS[name])}, got {variant!r}")
    ranges = PARAMETERS[name]
    given = entry.get('parameters')
    if isinstance(given, dict):
        given = {**OPTIONAL.get(name, {}), **given}
    if not isinstance(given, dict) or set(given) != set(ranges):
        raise ConfigError(f"{where}.parameters: {name} takes exactly {sorted(ranges)}, got "
                          f"{sorted(given) if isinstance(given, dict) else given!r}")
    values = {}
    for key, (low, high) in ranges.items():
        value = given[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not (math.isfinite(value) and low <= value <= high):
            raise ConfigError(f"{where}.parameters.{key} must be in [{low:g}, {high:g}], "
                              f'got {value!r}')
        values[key] = float(value)
    errors = entry.get('std_error') or {}
    if not isinstance(errors, dict):
        raise ConfigError(f"{where}.std_error must be a mapping, got {errors!r}")
    return AugmentationEntry(name, values, variant,
                        {k: math.nan if v is None else float(v) for k, v in errors.items()
                         if k in ranges})


def augmentations_from_list(data, source: str) -> Tuple[AugmentationEntry, ...]:
    if data is None:
        return ()
    if not isinstance(data, list):
        raise ConfigError(f"{source}: 'augmentations' must be a list, got {data!r}")
    out = tuple(augmentation_from_mapping(e, f'{source}: augmentations[{i}]')
                for i, e in enumerate(data))
    names = [a.name for a in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigError(f"{source}: augmentation(s) {twice} given more than once")
    return out


def load_model(path) -> Tuple[MaterialParameters, Tuple[AugmentationEntry, ...]]:
    """A parameter file and its augmentations (none for a plain material file)."""
    data = read_yaml_file(path, 'parameter file')
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: must be a mapping, got {type(data).__name__}')
    data = dict(data)
    augmentations = augmentations_from_list(data.pop('augmentations', None), str(path))
    return parameters_from_mapping(data, source=str(path)), augmentations


class SampleAugmentations:
    """What the augmentations do to one held sample of the rig, or to every sample of a run
    at once (arrays in, arrays out; none: nothing)."""

    def __init__(self, augmentations: Tuple[AugmentationEntry, ...] = ()):
        self.by_name = {a.name: a for a in augmentations}
        if 'driver_current_limit' in self.by_name and self.dead_band_v > 0:
            raise ConfigError('driver_current_limit and driver_dead_band together are not '
                              'modelled: keep one')

    def __bool__(self) -> bool:
        return bool(self.by_name)

    def _get(self, name: str) -> Optional[AugmentationEntry]:
        return self.by_name.get(name)

    def input_gain(self, voltage_v):
        """Factor on the coupling input while `voltage_v` [V] is held."""
        a = self._get('direction_asymmetry')
        if a is None or a.variant != 'by voltage sign':
            return 1.0
        return np.where(np.asarray(voltage_v) >= 0, a['gain_positive'], a['gain_negative'])

    def stress_gain(self, stress_pa, operating_time_s, youngs_modulus_pa: float,
                    blocked: bool = False):
        """Factor on the stress (so on the moment) at `operating_time_s` [s], of a free
        strip or (`blocked`) of one held at the tip."""
        gain = 1.0
        a = self._get('direction_asymmetry')
        if a is not None and a.variant == 'by bending direction':
            gain = gain * np.where(np.asarray(stress_pa) >= 0, a['gain_positive'],
                                   a['gain_negative'])
        gain = gain * self.electrode_factor(stress_pa, youngs_modulus_pa, blocked)
        return gain * self.drying_gain(operating_time_s)

    def electrode_factor(self, stress_pa, youngs_modulus_pa: float, blocked: bool = False):
        """The share of the free section's current (so of its stress) that cracked
        electrodes still pass at `stress_pa` (1: none cracked)."""
        c = self._get('electrode_resistance_strain')
        if c is None:
            return 1.0
        strain = np.abs(stress_pa) / youngs_modulus_pa
        if blocked:
            strain = strain * c['blocked_strain_ratio']
        if c.variant == 'paths lost exponentially with strain':
            return np.exp(-c['strain_sensitivity'] * strain)
        return 1.0 / (1.0 + c['strain_sensitivity'] * strain)

    def drying_gain(self, operating_time_s):
        """g(t) = g0 - r tau (1 - exp(-t / tau)) of a drying strip (1: none)."""
        d = self._get('dehydration_drift')
        if d is None:
            return 1.0
        tau = d['time_constant_s']
        return d['gain_at_start'] - d['rate_per_s'] * tau * -np.expm1(
            -np.asarray(operating_time_s) / tau)

    def current_of(self, total_a, beam_a, stress_pa, operating_time_s,
                   youngs_modulus_pa: float):
        """The strip's current [A] from the model's (total and its free section's part)
        with the physics that lowers it: cracked electrodes pass less of the free section's
        current, by a share s of the actuation's loss, 1 - s (1 - f); a polymer drying
        through ('through the polymer') draws less by a share s of the actuation's loss,
        1 - s (1 - g / g0). (The Faradaic branch is extra.)"""
        current = total_a
        c = self._get('electrode_resistance_strain')
        if c is not None:
            current = current - beam_a * c['current_share'] * (
                1.0 - self.electrode_factor(stress_pa, youngs_modulus_pa))
        d = self._get('dehydration_drift')
        if d is not None and d.variant == 'through the polymer':
            g = self.drying_gain(operating_time_s) / d['gain_at_start']
            current = current * (1.0 - d['current_share'] * (1.0 - g))
        return current

    def extra_current_a(self, voltage_v):
        """Faradaic current at the held voltage [A]."""
        e = self._get('electrolysis_current')
        if e is None:
            return 0.0
        return faradaic_current(voltage_v, e['conductance_s'], e['decomposition_voltage_v'],
                                e['tafel_slope_v'], e['exchange_current_a'])

    @property
    def beam_mode(self) -> Optional[BeamMode]:
        b = self._get('beam_inertia')
        return None if b is None else BeamMode(b['frequency_hz'], b['damping_ratio'])

    @property
    def current_limit_a(self) -> Optional[float]:
        """The driver's current limit [A] (None: it has none)."""
        c = self._get('driver_current_limit')
        return None if c is None or c.variant == 'output resistance' else c['current_limit_a']

    @property
    def output_resistance_ohm(self) -> float:
        """The driver's output resistance [ohm] (0: none)."""
        c = self._get('driver_current_limit')
        return 0.0 if c is None or c.variant != 'output resistance' \
            else c['output_resistance_ohm']

    @property
    def dead_band_v(self) -> float:
        """Half-width of the dead band between the driver and the strip [V] (0: none)."""
        d = self._get('driver_dead_band')
        return 0.0 if d is None else d['width_v']

    @property
    def dead_band_knee_v(self) -> float:
        """Over how much the band's knee is rounded [V] (0: sharp)."""
        d = self._get('driver_dead_band')
        return 0.0 if d is None else d['knee_v']

    def through_dead_band(self, voltage_v):
        """The voltage [V] the strip sees of the driver's output `voltage_v` (no band: it)."""
        if self._get('driver_dead_band') is None:
            return voltage_v
        return dead_band(voltage_v, self.dead_band_v, self.dead_band_knee_v)

    @property
    def sensor_delay_s(self) -> float:
        s = self._get('sensor_delay')
        return 0.0 if s is None else s['delay_s']

    @property
    def sensor_lag_s(self) -> float:
        """Time constant of a first-order lag of the laser reading [s] (0: none)."""
        s = self._get('sensor_delay')
        return 0.0 if s is None else s['lag_s']


def simulate_augmented(plant: Plant, command_v, sample_period_s: float,
                       augmentations: SampleAugmentations,
                       blocked_force: bool = False) -> SimulationResult:
    """Plant.simulate from rest with the physics a diagnosis added: what the simulated rig
    does sample by sample (rig.py), over a whole run at once (`simulate` runs this). The
    beam mode and the laser delay act on the laser reading only, as on the rig; the tip
    and the blocked force stay quasi-static (the blocked force with a blocked strip's
    electrode strain; the current stays the free strip's: a blocked one's cracked
    electrodes, at their own strain, lower it by another share, as the diagnosis library
    has it on a blocked recording). Operating time (drying) starts at 0."""
    h = sample_period_s
    command_v = np.atleast_1d(np.asarray(command_v, dtype=float))
    applied, clipped = plant.driver.apply(command_v)
    voltage = applied
    limit, resistance = augmentations.current_limit_a, augmentations.output_resistance_ohm
    if limit is not None or resistance > 0:
        voltage = current_driven_input(plant, applied, h, math.inf if limit is None else limit,
                                       resistance)
    # The beam's outputs are worked out below from the augmented moment: the blocked force
    # (a solve per sample) is not asked of the plain run.
    result = plant.simulate(augmentations.through_dead_band(voltage), h,
                            input_gain=augmentations.input_gain)
    def stress_gain(blocked):
        return np.broadcast_to(augmentations.stress_gain(
            result.stress_pa, result.time_s, plant.params.youngs_modulus_pa, blocked),
            result.time_s.shape)
    gain = stress_gain(False)
    path = ReadingPath(augmentations.beam_mode or BeamMode(), augmentations.sensor_delay_s,
                       augmentations.sensor_lag_s, h)
    extra = np.broadcast_to(augmentations.extra_current_a(result.voltage_v),
                            result.time_s.shape)
    E = plant.params.youngs_modulus_pa
    current = augmentations.current_of(result.current_a, result.current_beam_a,
                                       result.stress_pa, result.time_s, E) + extra
    before = augmentations.current_of(result.current_before_switch_a,
                                      result.current_beam_before_switch_a, result.stress_pa,
                                      result.time_s, E)
    return replace(
        result, command_v=command_v, clipped=clipped | (voltage != applied),
        voltage_v=voltage, current_a=current,
        # The Faradaic current follows the voltage at once: before a switch, the last one's.
        current_before_switch_a=before + np.append(0.0, extra[:-1]),
        # At the driver's output, as the rig reports it; the energy is the strip's (behind a
        # dead band, what the band takes is not in it).
        power_w=voltage * current,
        energy_j=result.energy_j + float(np.sum(result.voltage_v * extra) * h),
        stress_pa=result.stress_pa * gain,
        **{**plant.outputs_of_moment(result.moment_nm * gain, False,
                                     None if path.passes_through else path.through),
           # Held at the tip, cracking electrodes see a blocked strip's strain.
           'blocked_force_n': plant.beam.blocked_force(result.moment_nm * stress_gain(True))
           if blocked_force else None})
