"""The chapter-case study: its experiments against the chapter's transcription, the regime
summary, the config checks, and a fit that recovers a known material (pure, offline)."""
from dataclasses import replace
import math
import pathlib

import pytest

from ipmc_common.parameter_files import load_document
from ipmc_control.errors import ConfigError
from ipmc_control.pid import PidConfig
from ipmc_control.studies.chapter_case import (
    Variant,
    build_rig,
    chapter_runs,
    fit_variant,
    load_case,
    regimes,
    run_all,
)

REPO = pathlib.Path(__file__).resolve().parents[2]
MATERIAL = str(REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml')
CONFIG = PidConfig(period_s=0.1, derivative_filter_s=0.1, derivative_on='error')


def test_the_24_experiments_carry_the_chapters_j(chapter):
    runs = {r.name: r for r in chapter_runs()}
    assert len(runs) == 24
    for row in chapter['table_2_3']:
        name = f"table_2_3 {row['target_mm']:g} mm"
        assert runs[f'{name} initial'].chapter_j == pytest.approx(row['J_initial_e9'] * 1e-9)
        assert runs[f'{name} tuned'].chapter_j == pytest.approx(row['J_final_e9'] * 1e-9)
        assert runs[f'{name} tuned'].gains.kd == pytest.approx(row['Kd'])
        assert runs[f'{name} initial'].reference.amplitude_m == pytest.approx(
            row['target_mm'] * 1e-3)
    for name, js in chapter['gs_vs_pid'].items():
        assert runs[f'{name} PID'].chapter_j == pytest.approx(float(js['PID']))
        assert runs[f'{name} GS'].chapter_j == pytest.approx(float(js['GS']))
        assert runs[f'{name} GS'].gains is None                   # the schedule
        assert runs[f'{name} PID'].gains.kp == pytest.approx(1480.53)   # tuned at 1.5 mm


def test_regimes_are_geometric_means_per_table_size_and_controller():
    rows = [{'table': 't', 'size_m': 3e-4, 'controller': 'tuned', 'ratio': 2.0},
            {'table': 't', 'size_m': 5e-4, 'controller': 'tuned', 'ratio': 8.0},
            {'table': 't', 'size_m': 3e-3, 'controller': 'tuned', 'ratio': 0.5}]
    got = {(g['size'], g['controller']): g for g in regimes(rows)}
    assert got[('micro', 'tuned')]['geometric_mean_ratio'] == pytest.approx(4.0)
    assert got[('micro', 'tuned')]['runs'] == 2
    assert got[('macro', 'tuned')]['geometric_mean_ratio'] == pytest.approx(0.5)


def test_bad_variants_stop_before_any_run():
    doc = load_document(REPO / 'config' / 'chapter_case.yaml')
    params = doc['chapter_case']['ros__parameters']
    for name in params['variants']:
        params[name]['parameters_file'] = MATERIAL
    plan = load_case(doc)
    fitted = {v.name: v.free for v in plan.variants}
    assert fitted['chapter_model'] == {}
    assert fitted['thin_membrane']['transport_thickness_exponent'] == (0.0, 2.5)
    assert fitted['compliant_strip_loop_delay']['E_Pa'] == (5e7, 5e8)
    assert fitted['compliant_strip_loop_delay']['sensor_delay_s'] == (0.0, 0.5)
    # E_Pa is the material's Young's modulus, in the rig's plant.
    stiff = Variant('stiff', {'parameters_file': MATERIAL}, {}, {}).with_values({'E_Pa': 2e8})
    assert build_rig(stiff).plant.params.youngs_modulus_pa == 2e8
    params['thin_membrane']['transport_thickness_exponent'] = [2.0, 1.0]
    with pytest.raises(ConfigError, match=r"'thin_membrane.transport_thickness_exponent' must "
                       r'be a number or \[low, high\] with low < high'):
        load_case(doc)
    params['thin_membrane']['transport_thickness_exponent'] = 4.0
    with pytest.raises(ConfigError, match=r"must be in \[0, 3\]"):
        load_case(doc)
    params['thin_membrane']['transport_thickness_exponent'] = [0.0, 4.0]   # a fit reaches 4
    with pytest.raises(ConfigError, match=r"must be in \[0, 3\]"):
        load_case(doc)
    params['noise_floor']['laser_noise_m'] = [1e-6, 1e-2]
    with pytest.raises(ConfigError, match=r"'noise_floor.laser_noise_m' must be in"):
        load_case(doc)
    params['noise_floor']['laser_noise_m'] = [1e-6, 1e-4]
    params['thin_membrane'] = {'laser_noise': 1e-5}
    with pytest.raises(ConfigError, match="'thin_membrane.laser_noise' is neither a plant_sim"):
        load_case(doc)


def test_the_fit_recovers_a_known_thickness_exponent_from_j_alone():
    # "Chapter" J made by a rig whose C_EM runs (0.7/0.2)^0.8 = 2.7 times faster than
    # Table 2.2's, at two targets (the 1 mm and 3 mm stair steps, both gain sets); the fit
    # starts from [0, 2] and sees only the J. The laser noise is seeded alike, so the truth
    # is an exact zero of the loss; 0.05 leaves room for Nelder-Mead's stopping tolerance
    # (0.02 in the logistic coordinate, about 0.01 of the exponent).
    plant = {'parameters_file': MATERIAL, 'laser_noise_m': 2e-6, 'seed': 1}
    truth = Variant('truth', plant, {'transport_thickness_exponent': 0.8}, {})
    runs = [r for r in chapter_runs()
            if r.table == 'table_2_3' and r.size_m in (1e-3, 3e-3)]
    made = run_all(truth, CONFIG, runs=runs)
    runs = [replace(r, chapter_j=m['simulated_j']) for r, m in zip(runs, made)]
    start = Variant('fit', plant, {}, {'transport_thickness_exponent': (0.0, 2.0)})
    fitted, record = fit_variant(start, CONFIG, 30, runs=runs)
    assert fitted.material['transport_thickness_exponent'] == pytest.approx(0.8, abs=0.05)
    assert record['log_rms_fitted'] < 0.05
    nominal = run_all(Variant('chapter', plant, {}, {}), CONFIG, runs=runs)
    assert max(abs(math.log(r['ratio'])) for r in nominal) > math.log(1.5)   # a real change


def test_the_case_plot_gives_every_variant_its_own_look(monkeypatch, tmp_path):
    # The default colour cycle has ten colours: an eleventh variant took the first's.
    from ipmc_control import plots
    figures = []
    monkeypatch.setattr(plots, 'save_figure', lambda fig, path: figures.append(fig))
    rows = [{'name': f'table_2_3 {k} mm initial', 'table': 'table_2_3', 'ratio': 1.0 + k}
            for k in range(3)]
    results = {f'v{k}': {'rows': rows, 'fit': {'fit_on': 'all' if k == 11 else 'table_2_3'}}
               for k in range(12)}
    plots.plot_chapter_case(results, tmp_path / 'case.png')
    lines = [line for line in figures[0].axes[0].get_lines() if line.get_marker() != 'None']
    looks = {(tuple(line.get_color()), line.get_marker()) for line in lines}
    assert len(lines) == 12 and len(looks) == 12
    labels = [line.get_label() for line in lines]
    assert labels[11] == 'v11 (fitted on all 24)' and labels[0] == 'v0'
