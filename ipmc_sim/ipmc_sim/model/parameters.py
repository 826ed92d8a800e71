"""Material parameters of the gray-box model (chapter Table 2.2) and their voltage dependence.

Six parameters are linear functions of the input voltage, p(V) = slope * V + intercept.
They were identified for 0 <= V <= 3 V on one sample. Two choices the chapter leaves open
are made here, and only here:

* Negative inputs use the magnitude: p(V) = slope * |V| + intercept. The IPMC is symmetric
  through its thickness, so reversing the voltage reverses currents and stress but not the
  material's resistivities or time constants.
* Outside the identified range the parameters are extrapolated only on request, and never
  where a resistivity, permittivity or pole coefficient would reach zero (rho_s and rho_f do
  near 3.5 V).

One scaling law beyond the chapter's is optional: `transport_thickness_exponent` n. The
chapter scales every circuit element with the geometry so that the time constants R C do
not depend on it, and keeps C_EM's poles and zero fixed: a strip of any thickness bends as
fast as the 0.7 mm sample. Ion and water transport through the membrane is faster in a
thinner one (a time ~ t for a charging interface, ~ t^2 for diffusion), so with n > 0 C_EM
runs (t_id / t)^n times faster at the same static gain (`coupling_time_scale`). n = 0, the
default, is the chapter's model; docs/chapter-case.md has the evidence for n on the
chapter's own 0.2 mm rig.
"""
from dataclasses import asdict, dataclass, fields
import math

import numpy as np

from ipmc_common.checks import check_range
from ipmc_common.geometry import Geometry
from ipmc_common.parameter_files import read_yaml_file

from .errors import ConfigError, ExtrapolationError


@dataclass(frozen=True)
class LinearInVoltage:
    """p(V) = slope * |V| + intercept; slope in [unit]/V, intercept in [unit]."""

    slope: float
    intercept: float

    def __call__(self, voltage_abs):
        return self.slope * voltage_abs + self.intercept


@dataclass(frozen=True)
class MaterialParameters:
    """Table 2.2, with units. The voltage-dependent entries take |V| in volts."""

    sheet_resistance_ohm_per_square: float   # R_S
    steady_current_coefficient_a_per_v3: float  # a in I_ss = a V^3 [A/V^3]
    rho_s_ohm_m: LinearInVoltage             # resistivity, slow charges [ohm m]
    rho_f_ohm_m: LinearInVoltage             # resistivity, fast charges [ohm m]
    eps_s_f_per_m: LinearInVoltage           # permittivity, slow charges [F/m]
    eps_f_f_per_m: LinearInVoltage           # permittivity, fast charges [F/m]
    coupling_gain_k: LinearInVoltage         # K of C_EM(s) [Pa s^-1 per (A/m)]
    coupling_zero_z_per_s: LinearInVoltage   # Z [1/s]
    coupling_p1_per_s: LinearInVoltage       # P1 [1/s]
    coupling_p2_per_s2: LinearInVoltage      # P2 [1/s^2]
    youngs_modulus_pa: float                 # E [Pa]
    identification_geometry: Geometry        # the sample Table 2.2 was identified on
    identified_voltage_max_v: float          # |V| up to which Table 2.2 holds [V]
    transport_thickness_exponent: float = 0.0   # n: C_EM (t_id / t)^n times faster [-]

    def coupling_time_scale(self, geometry: Geometry) -> float:
        """How many times faster C_EM runs on `geometry` than on the identification
        sample: (t_id / t)^n (1 for the chapter's n = 0)."""
        ratio = self.identification_geometry.thickness_m / geometry.thickness_m
        return ratio ** self.transport_thickness_exponent

    def voltage_dependent(self):
        """Name and function of every voltage-dependent parameter."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if isinstance(getattr(self, f.name), LinearInVoltage)}

    def physical_limit_v(self) -> float:
        """Largest |V| at which every voltage-dependent parameter is still positive [V]."""
        limit = math.inf
        for p in self.voltage_dependent().values():
            if p.slope < 0:
                limit = min(limit, -p.intercept / p.slope)
        return limit

    def extrapolation_limit_v(self) -> float:
        """Largest |V| accepted even with allow_extrapolation: a 2% margin below the voltage
        at which a parameter reaches zero [V]."""
        return 0.98 * self.physical_limit_v()

    def check_voltage(self, voltage, allow_extrapolation: bool = False) -> np.ndarray:
        """Validate an input voltage series [V]; returns True where it lies beyond the identified
        range (only possible with allow_extrapolation)."""
        voltage = np.asarray(voltage, dtype=float)
        if not np.all(np.isfinite(voltage)):
            bad = int(np.flatnonzero(~np.isfinite(voltage))[0])
            raise ConfigError(f"'voltage' must be finite, got {float(voltage[bad])!r} at sample "
                              f'{bad}')
        magnitude = np.abs(voltage)
        beyond = magnitude > self.identified_voltage_max_v
        vmax = float(magnitude.max(initial=0.0))
        if beyond.any() and not allow_extrapolation:
            raise ExtrapolationError(
                f"'voltage' must be in [-{self.identified_voltage_max_v:g}, "
                f"{self.identified_voltage_max_v:g}] V, the range Table 2.2 was identified on; "
                f"got |V| = {vmax:g} V (allow_extrapolation permits up to "
                f"{self.extrapolation_limit_v():.3g} V, flagged in the result)")
        hard_limit = self.extrapolation_limit_v()
        if vmax > hard_limit:
            raise ExtrapolationError(
                f"'voltage' must be in [-{hard_limit:.3g}, {hard_limit:.3g}] V even when "
                f"extrapolating (a resistivity reaches zero at {self.physical_limit_v():.3g} V); "
                f"got |V| = {vmax:g} V")
        return beyond


# YAML keys of the parameter file and the dataclass fields they fill.
_SCALARS = {
    'R_S_ohm_per_square': 'sheet_resistance_ohm_per_square',
    'a_A_per_V3': 'steady_current_coefficient_a_per_v3',
    'E_Pa': 'youngs_modulus_pa',
    'identified_voltage_max_V': 'identified_voltage_max_v',
}
_LINEAR = {
    'rho_s_ohm_m': 'rho_s_ohm_m',
    'rho_f_ohm_m': 'rho_f_ohm_m',
    'eps_s_F_per_m': 'eps_s_f_per_m',
    'eps_f_F_per_m': 'eps_f_f_per_m',
    'K': 'coupling_gain_k',
    'Z_per_s': 'coupling_zero_z_per_s',
    'P1_per_s': 'coupling_p1_per_s',
    'P2_per_s2': 'coupling_p2_per_s2',
}
TRANSPORT_EXPONENT_RANGE = (0.0, 3.0)      # accepted transport_thickness_exponent [-]
_OPTIONAL = {'transport_thickness_exponent': ('transport_thickness_exponent',
                                              *TRANSPORT_EXPONENT_RANGE)}
_OTHER = {'identification_geometry', 'description', 'units'} | set(_OPTIONAL)


def _number(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"'{where}' must be a finite number, got {value!r}")
    return float(value)


def geometry_from_mapping(where: str, mapping) -> Geometry:
    """Geometry from a YAML mapping; rejects unknown and missing keys."""
    names = [f.name for f in fields(Geometry)]
    if not isinstance(mapping, dict):
        raise ConfigError(f"'{where}' must be a mapping with keys {names}, got {mapping!r}")
    unknown = sorted(set(mapping) - set(names))
    if unknown:
        raise ConfigError(f"'{where}' has unknown key(s) {unknown}; accepted: {names}")
    missing = [n for n in names if n not in mapping]
    if missing:
        raise ConfigError(f"'{where}' is missing key(s) {missing}")
    try:
        return Geometry(**mapping)
    except ConfigError as err:
        raise ConfigError(f"{where}: {err}") from err


def parameters_from_mapping(data, source: str = 'parameters') -> MaterialParameters:
    """MaterialParameters from the mapping of a parameter YAML (see config/materials/)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: must be a mapping, got {type(data).__name__}")
    if 'augmentations' in data:
        raise ConfigError(f"{source}: 'augmentations' (written by diagnose) are applied by "
                          'simulate and the simulated rig only (plant_sim, the device emulator, '
                          'the offline studies): here load the parameters.yaml beside it, '
                          'which holds the same calibrated parameters without them')
    unknown = sorted(set(data) - set(_SCALARS) - set(_LINEAR) - _OTHER)
    if unknown:
        raise ConfigError(f"{source}: unknown key(s) {unknown}; accepted: "
                          f"{sorted(set(_SCALARS) | set(_LINEAR) | _OTHER)}")
    missing = sorted((set(_SCALARS) | set(_LINEAR) | {'identification_geometry'}) - set(data))
    if missing:
        raise ConfigError(f"{source}: missing key(s) {missing}")
    values = {field: _number(key, data[key]) for key, field in _SCALARS.items()}
    for key, field in _LINEAR.items():
        entry = data[key]
        if not isinstance(entry, dict) or set(entry) != {'slope', 'intercept'}:
            raise ConfigError(f"'{key}' must be a mapping {{slope, intercept}}, got {entry!r}")
        values[field] = LinearInVoltage(_number(f'{key}.slope', entry['slope']),
                                        _number(f'{key}.intercept', entry['intercept']))
    values['identification_geometry'] = geometry_from_mapping(
        'identification_geometry', data['identification_geometry'])
    for key, (field, low, high) in _OPTIONAL.items():
        if key in data:
            values[field] = check_range(key, _number(key, data[key]), low, high, '')
    params = MaterialParameters(**values)
    for key in ('R_S_ohm_per_square', 'a_A_per_V3', 'E_Pa', 'identified_voltage_max_V'):
        if values[_SCALARS[key]] <= 0:
            raise ConfigError(f"'{key}' must be > 0, got {values[_SCALARS[key]]!r}")
    for key, field in _LINEAR.items():
        at_zero = getattr(params, field).intercept
        at_max = getattr(params, field)(params.identified_voltage_max_v)
        if at_zero <= 0 or at_max <= 0:
            raise ConfigError(
                f"'{key}' must be > 0 over [0, {params.identified_voltage_max_v:g}] V, "
                f"got {at_zero:g} at 0 V and {at_max:g} at the top of the range")
    return params


def parameters_to_mapping(params: MaterialParameters, description: str = '') -> dict:
    """The mapping of a parameter YAML (parameters_from_mapping reads it back exactly)."""
    out = {'description': description or 'IPMC material parameters', 'units':
           'SI (ohm, A, V, F, Pa, s, m)'}
    out.update({key: float(getattr(params, field)) for key, field in _SCALARS.items()})
    out.update({key: {'slope': float(getattr(params, field).slope),
                      'intercept': float(getattr(params, field).intercept)}
                for key, field in _LINEAR.items()})
    out['identification_geometry'] = asdict(params.identification_geometry)
    for key, (field, _, _) in _OPTIONAL.items():
        if getattr(params, field) != 0.0:     # absent: the chapter's model
            out[key] = float(getattr(params, field))
    return out


def load_parameters(path) -> MaterialParameters:
    """Read a material parameter YAML file."""
    return parameters_from_mapping(read_yaml_file(path, 'parameter file'), source=str(path))
