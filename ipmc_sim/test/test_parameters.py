"""Parameter file against the chapter's transcription, and every error message."""

import pathlib

import numpy as np
import pytest
import yaml

from ipmc_common.geometry import Geometry
from ipmc_sim.model.errors import ConfigError
from ipmc_sim.model.parameters import (
    load_parameters,
    parameters_from_mapping,
    parameters_to_mapping,
)

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config'


PARAMETER_FILE = CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml'


def test_parameter_file_matches_chapter_table(params, chapter):
    table = chapter['table_2_2']
    assert params.sheet_resistance_ohm_per_square == table['R_S_ohm_per_square']
    assert params.steady_current_coefficient_a_per_v3 == table['a']
    # YAML 1.1 reads '0.1757e9' as text, hence the float().
    assert params.youngs_modulus_pa == pytest.approx(float(table['E_Pa']), rel=1e-12)
    pairs = {'rho_s': params.rho_s_ohm_m, 'rho_f': params.rho_f_ohm_m,
             'eps_s': params.eps_s_f_per_m, 'eps_f': params.eps_f_f_per_m,
             'K': params.coupling_gain_k, 'Z': params.coupling_zero_z_per_s,
             'P1': params.coupling_p1_per_s, 'P2': params.coupling_p2_per_s2}
    for key, fn in pairs.items():
        assert (fn.slope, fn.intercept) == (table[key]['slope'], table[key]['intercept']), key
    # Table 2.2's I is w t^3 / 12 of the identification sample.
    assert params.identification_geometry.second_moment_m4 == pytest.approx(table['I_m4'],
                                                                             rel=1e-3)


def test_rho_reaches_zero_near_3_5_v(params):
    assert params.physical_limit_v() == pytest.approx(3.51, abs=0.01)


def test_negative_voltage_uses_magnitude(params):
    assert params.rho_s_ohm_m(abs(-2.0)) == params.rho_s_ohm_m(2.0)


@pytest.mark.parametrize('field, value, message', [
    ('length_total_m', 0.0, r"'length_total_m' must be in \(0, 1\] m, got 0.0"),
    ('width_m', -0.01, r"'width_m' must be in \(0, 1\] m, got -0.01"),
    ('thickness_m', float('nan'), r"'thickness_m' must be in \(0, 0.01\] m, got nan"),
    ('length_clamped_m', 0.024, r"'length_clamped_m' must be in \(0, length_total_m = 0.024\)"),
    ('width_m', '10mm', r"'width_m' must be a number in metres, got '10mm'"),
])
def test_bad_geometry(field, value, message):
    kwargs = dict(length_total_m=0.024, length_clamped_m=0.005, width_m=0.01, thickness_m=7e-4)
    kwargs[field] = value
    with pytest.raises(ConfigError, match=message):
        Geometry(**kwargs)


def _data():
    return yaml.safe_load(PARAMETER_FILE.read_text())


def test_unknown_parameter_key_is_named():
    data = _data()
    data['rho_ss_ohm_m'] = 1.0
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['rho_ss_ohm_m'\]"):
        parameters_from_mapping(data)


def test_missing_and_mistyped_parameters():
    data = _data()
    del data['K']
    with pytest.raises(ConfigError, match=r"missing key\(s\) \['K'\]"):
        parameters_from_mapping(data)
    data = _data()
    data['E_Pa'] = '0.1757e9'   # YAML 1.1 reads this as a string
    with pytest.raises(ConfigError, match=r"'E_Pa' must be a finite number, got '0.1757e9'"):
        parameters_from_mapping(data)
    data = _data()
    data['rho_f_ohm_m'] = {'slope': -1.0}
    with pytest.raises(ConfigError, match=r"'rho_f_ohm_m' must be a mapping \{slope, intercept\}"):
        parameters_from_mapping(data)
    data = _data()
    data['rho_s_ohm_m'] = {'slope': -6.0, 'intercept': 15.446}
    with pytest.raises(ConfigError, match=r"'rho_s_ohm_m' must be > 0 over \[0, 3\] V"):
        parameters_from_mapping(data)
    data = _data()
    data['identification_geometry']['widht_m'] = 0.01
    with pytest.raises(ConfigError, match=r"'identification_geometry' has unknown key"):
        parameters_from_mapping(data)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match='cannot read parameter file'):
        load_parameters(tmp_path / 'absent.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('K: [1, 2\n')
    with pytest.raises(ConfigError, match='is not valid YAML'):
        load_parameters(bad)


def test_voltage_validation_messages(params):
    with pytest.raises(ConfigError, match=r"'voltage' must be finite, got nan at sample 1"):
        params.check_voltage(np.array([0.0, np.nan]))
    assert params.check_voltage(np.array([3.0, -3.0])).tolist() == [False, False]


def test_transport_thickness_exponent_scales_the_coupling_by_the_thickness_ratio():
    data = yaml.safe_load(PARAMETER_FILE.read_text())
    chapter = parameters_from_mapping(data)
    assert chapter.transport_thickness_exponent == 0.0     # absent: the chapter's model
    thin = parameters_from_mapping({**data, 'transport_thickness_exponent': 0.85})
    strip = Geometry(0.035, 0.005, 0.010, 0.0002)
    assert chapter.coupling_time_scale(strip) == 1.0
    assert thin.coupling_time_scale(strip) == pytest.approx((0.7 / 0.2) ** 0.85, rel=1e-12)
    assert parameters_from_mapping(parameters_to_mapping(thin)) == thin
    assert 'transport_thickness_exponent' not in parameters_to_mapping(chapter)
    with pytest.raises(ConfigError, match=r"'transport_thickness_exponent' must be in \[0, 3\]"):
        parameters_from_mapping({**data, 'transport_thickness_exponent': 4})
