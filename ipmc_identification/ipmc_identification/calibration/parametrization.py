"""The Table 2.2 set as the vector a least-squares fit moves.

A fit needs coordinates in which every value it tries is a valid material and in which
steps of one size mean the same everywhere:

* positive scalars (R_S, a, E) as their logarithm;
* each parameter linear in |V| as the logarithm of its value at a reference voltage V_ref
  and its slope relative to that value, p(|V|) = p_ref (1 + sigma (|V| - V_ref)). The
  chapter identified per voltage, then fitted lines in V; p_ref is what a step at V_ref
  fixes, sigma how it changes with the level. Bounds on sigma keep p > 0 over [0, V_max].

A relative error of 1% in p_ref is 0.01 in its coordinate, as it is for the scalars.
"""
from dataclasses import dataclass, replace
import math
from typing import Dict, List, Tuple

import numpy as np

from ipmc_sim.model.parameters import LinearInVoltage, MaterialParameters

# Table 2.2's entries by the material file's keys, with the MaterialParameters field.
SCALARS = {'R_S_ohm_per_square': 'sheet_resistance_ohm_per_square',
           'a_A_per_V3': 'steady_current_coefficient_a_per_v3',
           'E_Pa': 'youngs_modulus_pa'}
LINEAR = {'rho_s_ohm_m': 'rho_s_ohm_m', 'rho_f_ohm_m': 'rho_f_ohm_m',
          'eps_s_F_per_m': 'eps_s_f_per_m', 'eps_f_F_per_m': 'eps_f_f_per_m',
          'K': 'coupling_gain_k', 'Z_per_s': 'coupling_zero_z_per_s',
          'P1_per_s': 'coupling_p1_per_s', 'P2_per_s2': 'coupling_p2_per_s2'}
# What each kind of recording fixes (section 2.2: current the circuit, blocked force the
# coupling, free displacement the stiffness).
CIRCUIT = ('R_S_ohm_per_square', 'a_A_per_V3', 'rho_s_ohm_m', 'rho_f_ohm_m', 'eps_s_F_per_m',
           'eps_f_F_per_m')
COUPLING = ('K', 'Z_per_s', 'P1_per_s', 'P2_per_s2')
STIFFNESS = ('E_Pa',)
POSITIVE_MARGIN = 0.02      # p stays above 2% of p_ref at 0 V
ZERO_CLEARANCE = 1e-4       # relative clearance of a falling line's zero beyond max_v / 0.98


@dataclass(frozen=True)
class Parametrization:
    """Coordinates theta of a MaterialParameters; `base` supplies what theta does not hold
    (identification geometry, identified range)."""

    base: MaterialParameters
    reference_v: float          # V_ref [V]
    max_v: float                # positivity is kept over [0, max_v] [V]

    @classmethod
    def around(cls, base: MaterialParameters, max_v: float):
        """Coordinates for recordings reaching |V| = max_v [V]. The identification sample
        stays the base's: a is defined by I_ss = a V^3 on that sample (eq. 2.2), and
        restating it for another strip changes the model (the cubic law holds on one sample
        only: Table 2.2 restated for the 35 mm strip draws 50% more steady current at
        2 V), so a fit that moved it could end worse than it started."""
        params = replace(base, identified_voltage_max_v=max(max_v, 1e-3))
        return cls(params, reference_v=2.0 * max_v / 3.0, max_v=max_v)

    @property
    def names(self) -> List[str]:
        out = list(SCALARS)
        for key in LINEAR:
            out += [f'{key}@{self.reference_v:.3g}V', f'{key}.relative_slope_per_V']
        return out

    def entry_of(self, index: int) -> str:
        """The material file key that coordinate `index` belongs to."""
        return self.names[index].split('@')[0].split('.')[0]

    def indices(self, entries) -> List[int]:
        """Coordinates of the given material file keys."""
        return [i for i in range(len(self.names)) if self.entry_of(i) in entries]

    def to_theta(self, params: MaterialParameters) -> np.ndarray:
        theta = [math.log(getattr(params, f)) for f in SCALARS.values()]
        for f in LINEAR.values():
            line = getattr(params, f)
            p_ref = line(self.reference_v)
            if p_ref <= 0:
                raise ValueError(f'{f} is not positive at {self.reference_v:g} V')
            theta += [math.log(p_ref), line.slope / p_ref]
        return np.array(theta)

    def to_params(self, theta) -> MaterialParameters:
        theta = np.asarray(theta, dtype=float)
        values = {f: math.exp(theta[i]) for i, f in enumerate(SCALARS.values())}
        for j, f in enumerate(LINEAR.values()):
            p_ref, sigma = math.exp(theta[3 + 2 * j]), theta[4 + 2 * j]
            values[f] = LinearInVoltage(p_ref * sigma, p_ref * (1.0 - sigma * self.reference_v))
        return replace(self.base, **values)

    def holding(self, params: MaterialParameters, fitted) -> MaterialParameters:
        """`params` with every entry none of whose coordinates was fitted set back to the
        base's own value (bit for bit, not through exp(log(x)))."""
        fields_of = {**SCALARS, **LINEAR}
        held = {fields_of[key]: getattr(self.base, fields_of[key]) for key in fields_of
                if not any(fitted[i] for i in self.indices([key]))}
        return replace(params, **held)

    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of theta: logs free within 1e6 of the base; relative
        slopes such that p > POSITIVE_MARGIN p_ref at 0 V and that a falling line reaches
        zero beyond max_v / 0.98 (the model's extrapolation limit, 2% below that zero,
        stays above max_v). Every material the model accepts over [0, max_v] is inside:
        a tighter bound held a strip whose rho_s nearly vanishes at 3 V (Table 2.2's
        slope times 1.2) away from its own values, and its current 35 noise RMS off."""
        centre = self.to_theta(self.base)
        low, high = centre - math.log(1e6), centre + math.log(1e6)
        zero_beyond = self.max_v / 0.98 * (1.0 + ZERO_CLEARANCE)
        for j in range(len(LINEAR)):
            i = 4 + 2 * j
            low[i] = -1.0 / (zero_beyond - self.reference_v)
            high[i] = (1.0 - POSITIVE_MARGIN) / self.reference_v
        return low, high

    def clipped(self, theta) -> np.ndarray:
        """theta moved just inside the bounds (a start the fit accepts)."""
        low, high = self.bounds()
        span = high - low
        return np.clip(theta, low + 1e-6 * span, high - 1e-6 * span)


def values_at(params: MaterialParameters, voltages=(1.0, 2.0, 3.0)) -> Dict[str, float]:
    """Every Table 2.2 entry as numbers: scalars, and each line at the given |V| [V]
    (what a comparison of two sets should look at: the lines where they were identified)."""
    out = {key: getattr(params, f) for key, f in SCALARS.items()}
    for key, f in LINEAR.items():
        for v in voltages:
            out[f'{key}@{v:g}V'] = float(getattr(params, f)(v))
    return out
