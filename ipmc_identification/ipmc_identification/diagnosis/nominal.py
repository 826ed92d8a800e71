"""The calibrated model's run of one recording, opened up: the intermediate signals an
augmentation acts on (applied voltage, current, coupling input, stress, the displacement at
the laser) and the way from a changed stress back to the channels."""
from dataclasses import dataclass
from functools import cached_property
from typing import Dict, Optional

import numpy as np

from ipmc_sim.model.coupling import coupling_input
from ipmc_sim.model.parameters import MaterialParameters
from ipmc_sim.model.plant import Plant
from ipmc_sim.model.runs import Runs
from ipmc_sim.model.segments import ExponentialSegments
from ipmc_sim.model.sensor import LaserSensor

from ..calibration.predictions import BlockedForceTable, RecordingModel, current_as_sampled


@dataclass
class NominalRun:
    model: RecordingModel
    params: MaterialParameters
    operating_offset_s: float      # operating time of the strip at the recording's start [s]

    @cached_property
    def plant(self) -> Plant:
        # Without its laser: the channels are read from the stress (channels_from_stress),
        # which every augmentation changes first, so a reading in the run would be wasted.
        return Plant(self.model.recording.info.geometry, self.params,
                     allow_extrapolation=True)

    @cached_property
    def sensor(self) -> Optional[LaserSensor]:
        position = self.model.recording.info.laser_position_m
        return LaserSensor(position) if position else None

    @cached_property
    def result(self):
        return self.plant.simulate(self.model.input_v, self.model.sample_period_s)

    @cached_property
    def electrical(self):
        """The run of the circuit alone (result's, once that is worked out): an
        augmentation of the current alone needs no mechanics."""
        if 'result' in self.__dict__:
            return self.result
        return self.plant.simulate(self.model.input_v, self.model.sample_period_s,
                                   electrical_only=True)

    @cached_property
    def runs(self) -> Runs:
        return Runs.of(self.voltage_v, self.model.sample_period_s)

    @property
    def index(self) -> np.ndarray:
        return self.model.grid_index

    @cached_property
    def force_table(self):
        return BlockedForceTable.of(self.model.recording.info.geometry)

    @cached_property
    def time_s(self) -> np.ndarray:
        """Grid time since the recording's start [s] (as the simulation's, without it)."""
        return np.arange(self.model.input_v.size) * self.model.sample_period_s

    @property
    def operating_time_s(self) -> np.ndarray:
        return self.operating_offset_s + self.time_s

    @cached_property
    def voltage_v(self) -> np.ndarray:
        """The voltage held on the grid [V]: the input within the driver's rails, as the
        nominal run applies it (known without running it: an augmentation that runs the
        strip on another voltage need not pay for the nominal run)."""
        return self.plant.driver.apply(self.model.input_v)[0]

    @cached_property
    def current_a(self) -> np.ndarray:
        return current_as_sampled(self.electrical, self.model.recording.info)

    @cached_property
    def coupling_input(self) -> ExponentialSegments:
        circuit = self.plant.circuit.respond(self.runs, np.zeros(2), np.zeros(2))
        return coupling_input(circuit.beam.current_segments, self.plant.geometry)

    def stress_for_input_factor(self, factor_per_run: np.ndarray) -> np.ndarray:
        """Stress [Pa] when the coupling input of each run is scaled by its factor."""
        u = self.coupling_input
        scaled = ExponentialSegments(u.constant * factor_per_run,
                                     u.amplitude * factor_per_run[None, :], u.rate)
        return self.plant.coupling.respond(self.runs, scaled, np.zeros(2))[1]

    def channels_from_stress(self, stress_pa: np.ndarray) -> Dict[str, np.ndarray]:
        """Laser displacement (quasi-static) and blocked force on the recorded samples."""
        moment = self.plant.beam.moment_from_stress(stress_pa)[self.index]
        out = {}
        if 'displacement_m' in self.model.channels:
            out['displacement_m'] = self.sensor.measure(self.plant.beam, moment)
        if 'force_n' in self.model.channels:
            out['force_n'] = self.force_table.force_n(moment, self.plant.beam)
        return out

    @cached_property
    def command_only(self) -> np.ndarray:
        """Grid samples whose input is the command: the recording did not log the voltage
        at the strip there (what a driver did to it is not in the input)."""
        logged = np.isfinite(self.model.recording.voltage_v)
        return np.repeat(~logged, np.append(np.diff(self.index), 1))

    def channels_of(self, result) -> Dict[str, np.ndarray]:
        """Every compared channel of a simulation of this recording (the nominal run's, or
        one with another voltage held on the grid)."""
        out = self.channels_from_stress(result.stress_pa)
        if 'current_a' in self.model.channels:
            out['current_a'] = current_as_sampled(result, self.model.recording.info)[self.index]
        return out

    @cached_property
    def channels(self) -> Dict[str, np.ndarray]:
        """The nominal model's prediction of every compared channel."""
        return self.channels_of(self.result)

    def predicted(self, channels) -> Dict[str, np.ndarray]:
        """The nominal model's prediction of `channels` alone: a current alone is the
        circuit's, with no mechanics worked out."""
        if 'channels' in self.__dict__ or set(channels) - {'current_a'}:
            return {c: self.channels[c] for c in channels}
        return {c: self.current_a[self.index] for c in channels}
