"""The strip's material and geometry: the chapter's Table 2.2 read from its YAML file, each
law scaled for one drawn strip, and the chapter's geometric scaling (eqs. 2.1-2.12).

Our own reading of the chapter, written out here: a law is p(|V|) = slope |V| + intercept,
an element is rho / g or eps g with g = L w / t, and the steady resistivity follows from
I_ss = a V^3 on the identification sample by solving its steady circuit (eqs. 2.2-2.4).
"""
from dataclasses import asdict, dataclass, replace
import math
import pathlib

import yaml

REPO = pathlib.Path(__file__).resolve().parents[2]
TABLE_2_2 = REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml'


@dataclass(frozen=True)
class Law:
    """p(|V|) = slope |V| + intercept (Table 2.2); slope [unit/V], intercept [unit]."""

    slope: float
    intercept: float

    def at(self, v_abs: float) -> float:
        return self.slope * v_abs + self.intercept

    def times(self, factor: float) -> 'Law':
        return Law(self.slope * factor, self.intercept * factor)


@dataclass(frozen=True)
class Material:
    sheet_resistance_ohm_per_sq: float    # R_S
    steady_a_per_v3: float                # a of I_ss = a V^3 (identification sample)
    rho_s_ohm_m: Law
    rho_f_ohm_m: Law
    eps_s_f_per_m: Law
    eps_f_f_per_m: Law
    k_gain: Law                           # K [Pa/s per A/m]
    z_per_s: Law
    p1_per_s: Law
    p2_per_s2: Law
    youngs_pa: float
    # identification sample (L_T, L_C, w, t) [m]: where a V^3 was measured
    ident_m: tuple = (0.024, 0.005, 0.010, 0.0007)

    def as_mapping(self) -> dict:
        """Table-2.2-like mapping (the file's keys), for truth.json."""
        out = {'R_S_ohm_per_square': self.sheet_resistance_ohm_per_sq,
               'a_A_per_V3': self.steady_a_per_v3, 'E_Pa': self.youngs_pa}
        for key, law in (('rho_s_ohm_m', self.rho_s_ohm_m), ('rho_f_ohm_m', self.rho_f_ohm_m),
                         ('eps_s_F_per_m', self.eps_s_f_per_m),
                         ('eps_f_F_per_m', self.eps_f_f_per_m), ('K', self.k_gain),
                         ('Z_per_s', self.z_per_s), ('P1_per_s', self.p1_per_s),
                         ('P2_per_s2', self.p2_per_s2)):
            out[key] = asdict(law)
        out['identification_geometry'] = dict(zip(
            ('length_total_m', 'length_clamped_m', 'width_m', 'thickness_m'), self.ident_m))
        return out


def load_table(path=TABLE_2_2) -> Material:
    """Table 2.2 from the project's material file (plain YAML, read here)."""
    data = yaml.safe_load(pathlib.Path(path).read_text())

    def law(key):
        return Law(float(data[key]['slope']), float(data[key]['intercept']))

    geo = data['identification_geometry']
    return Material(float(data['R_S_ohm_per_square']), float(data['a_A_per_V3']),
                    law('rho_s_ohm_m'), law('rho_f_ohm_m'), law('eps_s_F_per_m'),
                    law('eps_f_F_per_m'), law('K'), law('Z_per_s'), law('P1_per_s'),
                    law('P2_per_s2'), float(data['E_Pa']),
                    (geo['length_total_m'], geo['length_clamped_m'], geo['width_m'],
                     geo['thickness_m']))


# What a strip's scale factors act on (all 1: Table 2.2 itself).
SCALE_NAMES = ('sheet_resistance', 'steady_current', 'conductance', 'capacitance',
               'coupling_gain', 'coupling_rate', 'modulus')


def scaled(m: Material, scales: dict) -> Material:
    """Table 2.2 with every law scaled as a whole (slope and intercept alike, so each stays
    positive over 0-3 V). coupling_rate a runs C_EM a times faster at the same static gain:
    K a, Z a, P1 a, P2 a^2."""
    s = {name: 1.0 for name in SCALE_NAMES}
    unknown = set(scales) - set(s)
    if unknown:
        raise ValueError(f'unknown scale(s) {sorted(unknown)}')
    s.update(scales)
    a = s['coupling_rate']
    return replace(
        m, sheet_resistance_ohm_per_sq=m.sheet_resistance_ohm_per_sq * s['sheet_resistance'],
        steady_a_per_v3=m.steady_a_per_v3 * s['steady_current'],
        rho_s_ohm_m=m.rho_s_ohm_m.times(1.0 / s['conductance']),
        rho_f_ohm_m=m.rho_f_ohm_m.times(1.0 / s['conductance']),
        eps_s_f_per_m=m.eps_s_f_per_m.times(s['capacitance']),
        eps_f_f_per_m=m.eps_f_f_per_m.times(s['capacitance']),
        k_gain=m.k_gain.times(s['coupling_gain'] * a), z_per_s=m.z_per_s.times(a),
        p1_per_s=m.p1_per_s.times(a), p2_per_s2=m.p2_per_s2.times(a * a),
        youngs_pa=m.youngs_pa * s['modulus'])


def steady_conductivity_s_per_m(m: Material, v_abs: float) -> float:
    """1 / rho_ss at |V| [S/m]. On the identification sample at steady state the capacitors
    carry nothing, so I_ss = a V^3 flows through R_ssC || (R_e + R_ssB):
        a V^2 = g_C y + g_B y / (1 + R_e g_B y),   y = 1 / rho_ss,
    i.e. (g_C g_B R_e) y^2 + (g_C + g_B - a V^2 R_e g_B) y - a V^2 = 0, positive root."""
    lt, lc, w, t = m.ident_m
    g_c, g_b = lc * w / t, (lt - lc) * w / t
    r_e = m.sheet_resistance_ohm_per_sq * (lt - lc) / w
    c = m.steady_a_per_v3 * v_abs * v_abs
    if c == 0.0:
        return 0.0
    qa, qb = g_c * g_b * r_e, g_c + g_b - c * r_e * g_b
    root = math.sqrt(qb * qb + 4.0 * qa * c)
    return 2.0 * c / (qb + root) if qb >= 0 else (root - qb) / (2.0 * qa)


@dataclass(frozen=True)
class Strip:
    """One strip on the rig: geometry [m], material, medium, where the laser looks, and
    what the quasi-static model does not need but a beam mode does (density, added mass)."""

    length_total_m: float
    length_clamped_m: float
    width_m: float
    thickness_m: float
    material: Material
    medium: str = 'water'
    laser_position_m: float = 0.015       # from the clamp edge, along the free length
    density_kg_per_m3: float = 2100.0     # hydrated Nafion with Pt electrodes
    added_mass_coefficient: float = 1.0   # of the fluid cylinder pi w^2 / 4 per length
    scales: tuple = ()                    # the scale factors drawn, for the record

    @property
    def length_beam_m(self) -> float:
        return self.length_total_m - self.length_clamped_m

    @property
    def second_moment_m4(self) -> float:
        return self.width_m * self.thickness_m ** 3 / 12.0

    def shape_factor_m(self, length_m: float) -> float:
        """g = L w / t of a section of length L [m]: R = rho / g, C = eps g."""
        return length_m * self.width_m / self.thickness_m

    @property
    def electrode_resistance_ohm(self) -> float:
        """R_e = R_S L_B / w (eq. 2.1)."""
        return self.material.sheet_resistance_ohm_per_sq * self.length_beam_m / self.width_m

    def first_mode_rad_per_s(self) -> float:
        """Clamped-free first bending mode of the free length with the fluid's added mass:
        omega_1 = 1.8751^2 sqrt(E I / (mu L_B^4)), mu = rho w t + C_a rho_fluid pi w^2 / 4."""
        rho_fluid = 1000.0 if self.medium == 'water' else 1.2
        mu = (self.density_kg_per_m3 * self.width_m * self.thickness_m
              + self.added_mass_coefficient * rho_fluid * math.pi * self.width_m ** 2 / 4.0)
        ei = self.material.youngs_pa * self.second_moment_m4
        return 1.87510407 ** 2 * math.sqrt(ei / (mu * self.length_beam_m ** 4))

    def geometry_mapping(self) -> dict:
        return {'length_total_m': self.length_total_m, 'length_clamped_m': self.length_clamped_m,
                'width_m': self.width_m, 'thickness_m': self.thickness_m}

    def as_mapping(self) -> dict:
        return {'geometry': self.geometry_mapping(), 'medium': self.medium,
                'laser_position_m': self.laser_position_m,
                'density_kg_per_m3': self.density_kg_per_m3,
                'added_mass_coefficient': self.added_mass_coefficient,
                'scales': dict(self.scales), 'material': self.material.as_mapping()}
