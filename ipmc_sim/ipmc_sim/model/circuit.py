"""Nonlinear electric circuit of the IPMC (chapter section 2.2.1, Fig. 2.6, eqs. 2.1-2.12).

The strip is two electrode sections in parallel across the input voltage V:

* the clamped section (length L_C), fed directly by the clamp electrodes;
* the free beam section (length L_B), fed through the electrode surface resistance, the two
  R_e/2 shunts (one per face) in series, R_e = R_S L_B / w (eq. 2.1).

Each section is a steady-state resistor R_ss in parallel with a fast and a slow RC branch.
All elements scale with geometry through g = L w / t: R = rho / g, C = eps g (eqs. 2.3-2.12).
The steady resistivity rho_ss(V) is not in Table 2.2; it follows from I_ss = a V^3 (eq. 2.2)
by solving the steady-state circuit of the identification sample, then scales with geometry.

With V held each section is linear with states x = [v_f, v_s] (the capacitor voltages of the
fast and slow branch), dx/dt = A x + b V, and current I = d V + e . x; it is stepped exactly
over every run of held voltage (runs.py).
"""
from dataclasses import dataclass

import numpy as np

from ipmc_common.geometry import Geometry

from . import kernels
from .errors import ModelError
from .parameters import MaterialParameters
from .runs import Runs
from .segments import ExponentialSegments


@dataclass(frozen=True)
class SectionResponse:
    """Response of one section to a held-voltage series of n samples.

    Sample k is the state x[k] and the outputs just after the input switched to V[k].
    """

    states: np.ndarray          # (2, n + 1) capacitor voltages [V]; last column after the series
    current: np.ndarray         # (n,) section current [A]
    section_voltage: np.ndarray  # (n,) voltage across the section's polymer [V]
    current_segments: ExponentialSegments  # exact current over every run of held voltage [A]


def node_equation(G_ss, G_f, G_s, R):
    """The section's outputs in its capacitor voltages x = [v_f, v_s], from the node equation
    at the polymer (series resistance R, conductances G_ss, G_f, G_s; floats or arrays):
    V_sec = v_gain V + w . x and I = d V + e . x. Returns (v_gain, w0, w1, d, e0, e1)."""
    G_total = G_ss + G_f + G_s
    D = 1.0 + R * G_total
    w0, w1 = R * G_f / D, R * G_s / D
    return 1.0 / D, w0, w1, G_total / D, G_total * w0 - G_f, G_total * w1 - G_s


class ElectrodeSection:
    """One section: R_series, then R_ss || (R_f + C_f) || (R_s + C_s) across the polymer."""

    def __init__(self, length_m: float, geometry: Geometry, params: MaterialParameters,
                 series_resistance_ohm: float):
        self.shape_factor_m = length_m * geometry.width_m / geometry.thickness_m  # g = L w / t
        self.series_resistance_ohm = series_resistance_ohm
        self.params = params

    def elements(self, voltage_abs: np.ndarray, steady_conductivity_s_per_m: np.ndarray):
        """Conductances [S] and capacitances [F] of the section at |V| (arrays of n)."""
        p, g = self.params, self.shape_factor_m
        G_f = g / p.rho_f_ohm_m(voltage_abs)
        G_s = g / p.rho_s_ohm_m(voltage_abs)
        C_f = g * p.eps_f_f_per_m(voltage_abs)
        C_s = g * p.eps_s_f_per_m(voltage_abs)
        G_ss = g * steady_conductivity_s_per_m
        return G_ss, G_f, G_s, C_f, C_s

    def coefficients(self) -> np.ndarray:
        """(g [m], R_series [ohm], then slope [unit/V] and intercept [unit] of rho_f, rho_s,
        eps_f, eps_s): what the compiled element values (kernels._section_at) are worked
        out from, at a run's levels (respond) and at the voltages a current-limited driver
        solves for (kernels.driver_run)."""
        p = self.params
        return np.array([self.shape_factor_m, self.series_resistance_ohm,
                         *(x for f in (p.rho_f_ohm_m, p.rho_s_ohm_m, p.eps_f_f_per_m,
                                       p.eps_s_f_per_m) for x in (f.slope, f.intercept))])

    def switch_current(self, voltage: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Current into the section [A] just after switching to `voltage` from capacitor
        voltages x (2, n): I = d V + e . x of respond, at |V|."""
        va = np.abs(voltage)
        G_ss, G_f, G_s, _, _ = self.elements(va, steady_conductivity(self.params, va))
        _, _, _, d, e0, e1 = node_equation(G_ss, G_f, G_s, self.series_resistance_ohm)
        return d * voltage + e0 * x[0] + e1 * x[1]

    def respond(self, runs: Runs, x0: np.ndarray) -> SectionResponse:
        """Exact response to the held series `runs`, from capacitor voltages x0: the
        elements and the node equation at every |V| level (kernels.section_gains), then
        A's eigenvalues and projectors, the recurrence and the current's segments
        (kernels.electrode_section), each in one compiled pass, a Python call per
        recording and not per operation."""
        levels = runs.levels_v
        # elements, steady_conductivity and node_equation at every level (and the steady
        # state for a held V: capacitors charged to V_sec = V / (1 + R G_ss)), the same
        # numbers worked out in one compiled call.
        gains, rates = kernels.section_gains(self.coefficients(),
                                             steady_conductivity_constants(self.params), levels)
        bad, states, current, section_voltage, constant, amplitude, rate = \
            kernels.electrode_section(gains, rates, runs.voltage, runs.length,
                                      runs.level_of_run, runs.sample_period_s,
                                      np.asarray(x0, dtype=float))
        if bad >= 0:
            raise ModelError(f'electrode section: eigenvalues not real and distinct at '
                             f'|V| = {levels[bad]:g} V')
        return SectionResponse(states, current, section_voltage,
                               ExponentialSegments(constant, amplitude, rate))


@dataclass(frozen=True)
class CircuitResponse:
    clamped: SectionResponse
    beam: SectionResponse

    @property
    def current(self) -> np.ndarray:
        """Total current drawn [A]."""
        return self.clamped.current + self.beam.current


class Circuit:
    """Both sections of one IPMC strip, scaled from its geometry."""

    def __init__(self, geometry: Geometry, params: MaterialParameters):
        self.geometry = geometry
        self.params = params
        self.electrode_resistance_ohm = electrode_resistance(geometry, params)
        self.clamped = ElectrodeSection(geometry.length_clamped_m, geometry, params, 0.0)
        self.beam = ElectrodeSection(geometry.length_beam_m, geometry, params,
                                     self.electrode_resistance_ohm)

    def respond(self, runs: Runs, clamped_x0: np.ndarray,
                beam_x0: np.ndarray) -> CircuitResponse:
        return CircuitResponse(self.clamped.respond(runs, clamped_x0),
                               self.beam.respond(runs, beam_x0))

    def steady_conductivity(self, voltage_abs: np.ndarray) -> np.ndarray:
        return steady_conductivity(self.params, voltage_abs)

    def switch_current(self, voltage: np.ndarray, clamped_x: np.ndarray,
                       beam_x: np.ndarray) -> np.ndarray:
        """Total current [A] just after switching to `voltage` from the capacitor voltages
        of each section (2, n): what a driver sees at once."""
        return (self.clamped.switch_current(voltage, clamped_x)
                + self.beam.switch_current(voltage, beam_x))


def electrode_resistance(geometry: Geometry, params: MaterialParameters) -> float:
    """R_e = R_S L_B / w (eq. 2.1) [ohm]."""
    return params.sheet_resistance_ohm_per_square * geometry.length_beam_m / geometry.width_m


def steady_conductivity_constants(params: MaterialParameters) -> np.ndarray:
    """(a [A/V^3], g_C [m], g_B [m], R_e [ohm]) of the identification sample: the numbers
    steady_conductivity works 1 / rho_ss out from, for the compiled copy (kernels._section_at)."""
    geo = params.identification_geometry
    return np.array([params.steady_current_coefficient_a_per_v3,
                     geo.length_clamped_m * geo.width_m / geo.thickness_m,
                     geo.length_beam_m * geo.width_m / geo.thickness_m,
                     electrode_resistance(geo, params)])


def steady_conductivity(params: MaterialParameters, voltage_abs) -> np.ndarray:
    """1 / rho_ss [S/m] at |V|, from I_ss = a V^3 on the identification sample (eqs. 2.2-2.4).

    At steady state the capacitors carry no current, so with y = 1 / rho_ss
        a V^2 = g_C y + 1 / (1 / (g_B y) + R_e),
    a quadratic in y whose positive root is taken. y = 0 at V = 0: R_ss is an open circuit.
    """
    geo = params.identification_geometry
    g_C = geo.length_clamped_m * geo.width_m / geo.thickness_m
    g_B = geo.length_beam_m * geo.width_m / geo.thickness_m
    R_e = electrode_resistance(geo, params)
    c = params.steady_current_coefficient_a_per_v3 * np.asarray(voltage_abs, dtype=float) ** 2
    qa = g_C * g_B * R_e
    qb = g_C + g_B - c * R_e * g_B
    root = np.sqrt(qb * qb + 4.0 * qa * c)
    # The two algebraically equal forms avoid cancellation for either sign of qb.
    return np.where(qb >= 0, 2.0 * c / np.where(qb + root > 0, qb + root, 1.0),
                    (root - qb) / (2.0 * qa))
