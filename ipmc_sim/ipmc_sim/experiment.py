"""Experiment files for the `simulate` CLI: load, validate everything, then build the plant.

An experiment file is a standard ROS 2 parameter file for the node `simulate`:

    simulate:
      ros__parameters:
        parameters_file: materials/nafion_pt_table_2_2.yaml   # relative to this file, or a
                                                              # diagnose model.yaml
        geometry: {length_total_m: ..., length_clamped_m: ..., width_m: ..., thickness_m: ...}
        duration_s: 60.0
        output_rate_hz: 1000.0
        input: {kind: step, amplitude_v: 3.0}
        ...

Every key is checked before anything runs: unknown or misspelt keys, wrong types and values
out of range stop with a message naming the key and the accepted range.
"""
from dataclasses import dataclass
import math
import pathlib
from typing import Optional

from ipmc_common.geometry import Geometry
from ipmc_common.parameter_files import read_yaml_file

from . import inputs
from .model.augmented import SampleAugmentations, load_model, simulate_augmented
from .model.driver import VoltageDriver
from .model.errors import ConfigError
from .model.parameters import MaterialParameters, geometry_from_mapping
from .model.plant import Plant, SimulationResult
from .model.sensor import LaserSensor

NODE_NAME = 'simulate'


@dataclass(frozen=True)
class Experiment:
    source: pathlib.Path
    geometry: Geometry
    params: MaterialParameters
    parameters_file: pathlib.Path
    segment_length_m: float
    duration_s: float
    output_rate_hz: float
    signal: object
    laser: Optional[LaserSensor]
    driver_limit_v: float
    blocked_force: bool
    allow_extrapolation: bool
    # The physics a diagnosis added, when parameters_file is a diagnose model.yaml.
    augmentations: SampleAugmentations = SampleAugmentations()

    def plant(self) -> Plant:
        return Plant(self.geometry, self.params, self.segment_length_m,
                     VoltageDriver(self.driver_limit_v), self.laser, self.allow_extrapolation)

    def command(self):
        return self.signal.sample(self.duration_s, self.output_rate_hz)

    def run(self) -> SimulationResult:
        """The plant's response to the experiment's input, augmentations applied."""
        plant, h = self.plant(), 1.0 / self.output_rate_hz
        if self.augmentations:
            return simulate_augmented(plant, self.command(), h, self.augmentations,
                                      blocked_force=self.blocked_force)
        return plant.simulate(self.command(), h, blocked_force=self.blocked_force)


class _Section:
    """Typed reads from one mapping of the file, remembering which keys were used."""

    def __init__(self, mapping, where: str):
        if not isinstance(mapping, dict):
            raise ConfigError(f"'{where}' must be a mapping, got {mapping!r}")
        self.mapping, self.where, self.used = mapping, where, set()

    def _name(self, key):
        return f'{self.where}.{key}' if self.where else key

    def raw(self, key, default=KeyError):
        self.used.add(key)
        if key not in self.mapping:
            if default is KeyError:
                raise ConfigError(f"missing key '{self._name(key)}'")
            return default
        return self.mapping[key]

    def number(self, key, low, high, unit, default=KeyError, low_open=True):
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"'{self._name(key)}' must be a number in {unit}, got {value!r}")
        value = float(value)
        ok = math.isfinite(value) and (value > low if low_open else value >= low) and value <= high
        if not ok:
            bracket = '(' if low_open else '['
            raise ConfigError(f"'{self._name(key)}' must be in {bracket}{low:g}, {high:g}] "
                              f"{unit}, got {value!r}")
        return value

    def integer(self, key, low, high, default=KeyError):
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise ConfigError(f"'{self._name(key)}' must be an integer in [{low}, {high}], "
                              f"got {value!r}")
        return value

    def boolean(self, key, default=KeyError):
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise ConfigError(f"'{self._name(key)}' must be true or false, got {value!r}")
        return value

    def text(self, key, choices=None, default=KeyError):
        value = self.raw(key, default)
        if not isinstance(value, str) or (choices and value not in choices):
            accepted = f'one of {sorted(choices)}' if choices else 'a string'
            raise ConfigError(f"'{self._name(key)}' must be {accepted}, got {value!r}")
        return value

    def finish(self):
        unknown = sorted(set(self.mapping) - self.used)
        if unknown:
            raise ConfigError(f"unknown key(s) {[self._name(k) for k in unknown]}; accepted: "
                              f"{sorted(self._name(k) for k in self.used)}")


_VOLT_MAX = 10.0   # no IPMC driver in this toolkit goes beyond; the model refuses > 3 V anyway


def _signal(section: _Section, base: pathlib.Path):
    kind = section.text('kind', {'step', 'sine', 'pulse_train', 'stairs', 'recorded'})
    if kind == 'step':
        signal = inputs.Step(section.number('amplitude_v', -_VOLT_MAX, _VOLT_MAX, 'V',
                                            low_open=False),
                             section.number('start_s', 0.0, 1e6, 's', 0.0, low_open=False))
    elif kind == 'sine':
        signal = inputs.Sine(section.number('amplitude_v', 0.0, _VOLT_MAX, 'V', low_open=False),
                             section.number('frequency_hz', 0.0, 1e3, 'Hz'),
                             section.number('phase_rad', -2 * math.pi, 2 * math.pi, 'rad', 0.0,
                                            low_open=False),
                             section.number('offset_v', -_VOLT_MAX, _VOLT_MAX, 'V', 0.0,
                                            low_open=False))
    elif kind == 'pulse_train':
        period = section.number('period_s', 0.0, 1e6, 's')
        signal = inputs.PulseTrain(section.number('amplitude_v', -_VOLT_MAX, _VOLT_MAX, 'V',
                                                  low_open=False),
                                   period, section.number('width_s', 0.0, period, 's'),
                                   section.number('start_s', 0.0, 1e6, 's', 0.0, low_open=False),
                                   section.boolean('bipolar', False))
    elif kind == 'stairs':
        levels = section.raw('levels_v')
        if (not isinstance(levels, list) or not levels or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool)
                and math.isfinite(v) and abs(v) <= _VOLT_MAX for v in levels)):
            raise ConfigError(f"'{section._name('levels_v')}' must be a non-empty list of "
                              f"numbers in [-{_VOLT_MAX:g}, {_VOLT_MAX:g}] V, got {levels!r}")
        signal = inputs.Stairs(tuple(float(v) for v in levels),
                               section.number('step_duration_s', 0.0, 1e6, 's'))
    else:
        signal = inputs.Recorded.from_csv(base / section.text('file'))
    section.finish()
    return signal


def load_experiment(path) -> Experiment:
    path = pathlib.Path(path)
    document = read_yaml_file(path, 'experiment file')
    if not isinstance(document, dict) or set(document) != {NODE_NAME}:
        raise ConfigError(f"'{path}' must hold exactly one node section '{NODE_NAME}', got "
                          f"{sorted(document) if isinstance(document, dict) else document!r}")
    node = _Section(document[NODE_NAME], NODE_NAME)
    top = _Section(node.raw('ros__parameters'), '')
    node.finish()

    base = path.parent
    parameters_file = base / top.text('parameters_file')
    params, augmentations = load_model(parameters_file)
    geometry = geometry_from_mapping('geometry', top.raw('geometry'))
    segment = top.number('segment_length_m', 0.0, geometry.length_beam_m, 'm', 1e-3)
    duration = top.number('duration_s', 0.0, 1e5, 's')
    rate = top.number('output_rate_hz', 0.0, 1e5, 'Hz')
    if duration * rate > 5e7:
        raise ConfigError(f"'duration_s' x 'output_rate_hz' must be at most 5e7 samples, got "
                          f"{duration * rate:.3g}")
    signal = _signal(_Section(top.raw('input'), 'input'), base)
    laser = None
    laser_map = top.raw('laser', None)
    if laser_map is not None:
        ls = _Section(laser_map, 'laser')
        laser = LaserSensor(ls.number('position_m', 0.0, geometry.length_beam_m, 'm'),
                            ls.number('resolution_m', 0.0, 1e-3, 'm', 0.0, low_open=False),
                            ls.number('noise_std_m', 0.0, 1e-3, 'm', 0.0, low_open=False),
                            ls.integer('seed', 0, 2 ** 32 - 1, 0))
        ls.finish()
    experiment = Experiment(
        source=path, geometry=geometry, params=params, parameters_file=parameters_file,
        segment_length_m=segment, duration_s=duration, output_rate_hz=rate, signal=signal,
        laser=laser,
        driver_limit_v=top.number('driver_limit_v', 0.0, _VOLT_MAX, 'V', _VOLT_MAX),
        blocked_force=top.boolean('blocked_force', True),
        allow_extrapolation=top.boolean('allow_extrapolation', False),
        augmentations=SampleAugmentations(augmentations))
    top.finish()
    return experiment
