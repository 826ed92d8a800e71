"""The IPMC plant: driver -> circuit -> coupling -> beam -> sensor, composed.

Each component is its own module with one job; this module wires them together and owns
the plant state, so that physics the model leaves out can be added as another component.

Time convention: the input series V[k] is held over [t_k, t_k + h), t_k = k h. Every output
at index k is the value at t_k just after the input switched to V[k] (as scipy.signal.dlsim
reports). The result is exact for that held input: it does not depend on h except through
the input itself. The coefficients are worked out once per run of constant input
(runs.py) and carried from sample to sample by compiled loops (kernels.py), so a long
step costs little more than its output arrays.
"""
from dataclasses import dataclass, field
from functools import cached_property
import math
from typing import Optional

import numpy as np

from ipmc_common.geometry import Geometry

from .beam import Beam, ElasticCurve
from .circuit import Circuit
from .coupling import Coupling, coupling_input
from .driver import VoltageDriver
from .errors import ConfigError
from .parameters import MaterialParameters
from .runs import Runs
from .segments import ExponentialSegments
from .sensor import LaserSensor


@dataclass(frozen=True)
class PlantState:
    """Everything the plant remembers between samples; zeros is the strip at rest."""

    clamped_v: np.ndarray = field(default_factory=lambda: np.zeros(2))   # capacitor voltages [V]
    beam_v: np.ndarray = field(default_factory=lambda: np.zeros(2))      # capacitor voltages [V]
    coupling: np.ndarray = field(default_factory=lambda: np.zeros(2))    # C_EM states


@dataclass(frozen=True)
class SimulationResult:
    """One simulated run; every array has one entry per sample (index k at t_k)."""

    time_s: np.ndarray
    command_v: np.ndarray            # commanded voltage [V]
    voltage_v: np.ndarray            # voltage applied to the electrodes [V]
    clipped: np.ndarray              # True where the driver clipped the command
    extrapolated: np.ndarray         # True where |V| exceeded the identified range
    current_a: np.ndarray            # total current [A]
    current_before_switch_a: np.ndarray  # at t_k just before the input switched to V[k]
                                     # (what a rig that reads, then commands, sees) [A];
                                     # 0 at k = 0 from rest, NaN from another state
    current_clamped_a: np.ndarray    # clamped-section current I_C [A]
    current_beam_a: np.ndarray       # beam-section current I_B [A]
    current_beam_before_switch_a: np.ndarray   # I_B just before each switch [A]
    beam_voltage_v: np.ndarray       # V_B, polymer voltage of the beam section [V]
    power_w: np.ndarray              # electrical input power V I [W]
    energy_j: float                  # exact integral of V I over the run [J]
    # The mechanics (None in an electrical_only run: the circuit alone)
    stress_pa: Optional[np.ndarray]  # induced stress along the free section [Pa]
    moment_nm: Optional[np.ndarray]  # electrically induced moment EIM [N m]
    sensor_m: Optional[np.ndarray]   # laser reading [m] (None without a sensor)
    blocked_force_n: Optional[np.ndarray]  # force on a stop holding the tip at 0 [N]
    states: tuple                    # (clamped, beam, coupling) state arrays, each (2, n + 1)
                                     # (coupling None in an electrical_only run)
    beam: Beam                       # the beam the curve belongs to

    # The free tip follows from the moment; worked out on first use (a fit reads the laser
    # and the force, not the tip).
    @cached_property
    def _free_tip(self):
        return self.beam.free_tip(self.moment_nm)

    @property
    def tip_displacement_m(self) -> np.ndarray:
        """Free tip, perpendicular to the undeformed beam [m]."""
        return self._free_tip[1]

    @property
    def tip_angle_rad(self) -> np.ndarray:
        """Free tip slope [rad]."""
        return self._free_tip[2]

    @property
    def tip_x_m(self) -> np.ndarray:
        """Free tip along the undeformed beam [m]."""
        return self._free_tip[0]

    def state_at(self, k: int) -> PlantState:
        """The plant state at t_k (k = n: after the last sample), to continue from there."""
        return PlantState(*(np.array(x[:, k]) for x in self.states))

    @property
    def final_state(self) -> PlantState:
        return self.state_at(-1)

    @cached_property
    def curve(self) -> ElasticCurve:
        """The whole free elastic curve, (n, nodes); built on first use (it is large)."""
        return self.beam.shape(self.moment_nm)


class Plant:
    """A cantilevered IPMC strip with its driver and an optional laser sensor."""

    def __init__(self, geometry: Geometry, params: MaterialParameters,
                 segment_length_m: float = 1e-3, driver: Optional[VoltageDriver] = None,
                 sensor: Optional[LaserSensor] = None, allow_extrapolation: bool = False):
        if sensor is not None and sensor.position_m > geometry.length_beam_m:
            raise ConfigError(f"laser 'position_m' must be in (0, L_B = "
                              f"{geometry.length_beam_m:g}] m, got {sensor.position_m:g}")
        self.geometry = geometry
        self.params = params
        self.driver = driver or VoltageDriver()
        self.circuit = Circuit(geometry, params)
        self.coupling = Coupling(params, params.coupling_time_scale(geometry))
        self.beam = Beam(geometry, params.youngs_modulus_pa, segment_length_m)
        self.sensor = sensor
        self.allow_extrapolation = allow_extrapolation

    @property
    def rail_v(self) -> float:
        """The largest |V| the plant can be held at [V]: the driver's limit, or the range
        its parameters hold in (identified, or with allow_extrapolation their limit)."""
        valid = (self.params.extrapolation_limit_v() if self.allow_extrapolation
                 else self.params.identified_voltage_max_v)
        return min(self.driver.limit_v, valid)

    def simulate(self, command_v, sample_period_s: float, state: Optional[PlantState] = None,
                 blocked_force: bool = False, input_gain=None,
                 electrical_only: bool = False) -> SimulationResult:
        """Run the plant on a held input series [V] sampled every `sample_period_s` [s].
        `input_gain(voltage)` (optional) gives the factor on the coupling input while a
        voltage is held (an electrode that gives more one way than the other,
        model/augmented.py), as held_sample's `input_gain` does sample by sample.
        `electrical_only`: the circuit alone (voltage, currents, power, energy), the
        mechanics left None: what a fit of the currents needs, at about half the cost."""
        h = sample_period_s
        if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
            raise ConfigError(f"'sample_period_s' must be in (0, inf) s, got {h!r}")
        command_v = np.atleast_1d(np.asarray(command_v, dtype=float))
        if command_v.ndim != 1 or command_v.size == 0:
            raise ConfigError(f"'voltage' must be a non-empty 1-D series, got shape "
                              f"{command_v.shape}")
        state = state or PlantState()
        voltage, clipped = self.driver.apply(command_v)
        extrapolated = self.params.check_voltage(voltage, self.allow_extrapolation)

        runs = Runs.of(voltage, h)
        circuit = self.circuit.respond(runs, state.clamped_v, state.beam_v)
        if electrical_only:
            coupling_states = None
            mechanics = {'stress_pa': None, 'moment_nm': None, 'sensor_m': None,
                         'blocked_force_n': None}
        else:
            u = coupling_input(circuit.beam.current_segments, self.geometry)
            if input_gain is not None:
                gain = np.broadcast_to(np.asarray(input_gain(runs.voltage), float),
                                       runs.voltage.shape)
                u = ExponentialSegments(u.constant * gain, u.amplitude * gain[None, :],
                                        u.rate)
            coupling_states, stress = self.coupling.respond(runs, u, state.coupling)
            mechanics = {'stress_pa': stress, **self.outputs_of_moment(
                self.beam.moment_from_stress(stress), blocked_force)}
        charge = (circuit.clamped.current_segments.integral(runs.duration_s)
                  + circuit.beam.current_segments.integral(runs.duration_s))
        current = circuit.current
        at_rest = not any(np.any(x) for x in (state.clamped_v, state.beam_v, state.coupling))

        def before_switch(after, ends):
            # Within a run the current is continuous; at a switch, the previous run's end.
            out = after.copy()
            out[np.cumsum(runs.length)[:-1]] = ends[:-1]
            out[0] = 0.0 if at_rest else np.nan
            return out
        beam_ends = circuit.beam.current_segments.at_end(runs.duration_s)
        before = before_switch(current, circuit.clamped.current_segments.at_end(
            runs.duration_s) + beam_ends)
        return SimulationResult(
            time_s=np.arange(voltage.size) * h,
            command_v=command_v,
            voltage_v=voltage,
            clipped=clipped,
            extrapolated=extrapolated,
            current_a=current,
            current_before_switch_a=before,
            current_clamped_a=circuit.clamped.current,
            current_beam_a=circuit.beam.current,
            current_beam_before_switch_a=before_switch(circuit.beam.current, beam_ends),
            beam_voltage_v=circuit.beam.section_voltage,
            power_w=voltage * current,
            energy_j=float(np.sum(runs.voltage * charge)),
            states=(circuit.clamped.states, circuit.beam.states, coupling_states),
            beam=self.beam,
            **mechanics,
        )

    def outputs_of_moment(self, moment_nm: np.ndarray, blocked_force: bool = False,
                          reading=None) -> dict:
        """The beam's outputs of an induced moment series [N m], by SimulationResult field:
        moment, laser reading (None without a laser), blocked force (None unless asked; the
        free tip follows from the moment). `reading(displacement)` (optional) maps the
        quasi-static displacement at the laser to what reaches its output (a beam mode, a
        delay: model/dynamics.py), before the laser's noise."""
        sensor = None
        if self.sensor is not None:
            sensor = (self.sensor.measure(self.beam, moment_nm) if reading is None else
                      self.sensor.observe(reading(self.beam.displacement_at_x(
                          moment_nm, self.sensor.position_m))))
        return {'moment_nm': moment_nm, 'sensor_m': sensor,
                'blocked_force_n': self.beam.blocked_force(moment_nm) if blocked_force else None}
