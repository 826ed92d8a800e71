"""The independent benchmark's generator (bench/independent): it stays independent of the
diagnosis it judges, its recordings read back through the project's loader, and its
effects act through the physics (a cracking electrode and a limited driver change the
current; a laser's lag changes the reading only). No diagnose run; a few seconds."""
import ast
import dataclasses
import functools
import pathlib
import sys

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = REPO / 'bench' / 'independent'
sys.path.insert(0, str(REPO / 'bench'))

from independent.cases import build_case, spec_named  # noqa: E402
from independent.files import write_recording  # noqa: E402
from independent.generate import suggested_recording  # noqa: E402
from independent.session import simulate_session  # noqa: E402


def _imported_modules(path: pathlib.Path):
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            yield ('.' * node.level) + (node.module or '')
            yield from (f'{node.module or ""}.{alias.name}' for alias in node.names)


def test_imports_nothing_of_the_diagnosis():
    files = sorted(PACKAGE.rglob('*.py'))
    assert len(files) >= 5
    for path in files:
        for module in _imported_modules(path):
            parts = module.strip('.').split('.')
            assert parts[0] != 'ipmc_identification', f'{path.name} imports {module}'
            assert not any('diagnos' in p for p in parts), f'{path.name} imports {module}'


@functools.lru_cache(maxsize=None)
def _built(name: str):
    return build_case(spec_named(name))


def _small(name: str, keep, hold_s: float = 3.0):
    """The generated case, cut to the recordings `keep` (names), short steps at 50 Hz."""
    case = dataclasses.replace(_built(name))
    plans = []
    for plan in case.session.plans:
        if plan.name in keep:
            level = plan.segments[1][0]
            plans.append(dataclasses.replace(plan, sample_rate_hz=50.0, gap_before_s=60.0,
                                             segments=[[0.0, 0.5], [level, hold_s],
                                                       [0.0, 2.0]]))
    assert [p.name for p in plans], f'{name}: none of {keep}'
    case.session = dataclasses.replace(case.session, plans=plans)
    return case


@pytest.mark.parametrize('name', ['35', '11', '13'])
def test_generated_cases_read_back(tmp_path, name):
    from ipmc_recordings.loading import load_recording
    case = _small(name, ('free_3', 'blocked_3', 'free_negative'))
    for rec in simulate_session(case.session):
        write_recording(tmp_path, rec.name, rec.columns, rec.info)
        recording, read_name, warnings = load_recording(tmp_path / f'{rec.name}.yaml')
        assert read_name == rec.name and warnings == []
        assert recording.info.condition == rec.plan.condition
        assert recording.info.started_at == rec.info['started_at']
        assert recording.info.current_sampled == rec.plan.current_sampled
        np.testing.assert_allclose(recording.time_s, rec.columns['time_s'])
        np.testing.assert_allclose(recording.current_a, rec.columns['current_a'])
        assert np.all(np.isfinite(recording.displacement_m))
        if rec.plan.condition == 'blocked':
            assert np.all(np.isfinite(recording.force_n))


def _on_off(name, keep, hold_s):
    case = _small(name, keep, hold_s)
    return simulate_session(case.session), simulate_session(case.session, effect_on=False)


@pytest.mark.parametrize('name', ['05', '13'])   # electrode cracking, current-limited driver
def test_the_physics_reaches_the_current(name):
    on, off = _on_off(name, ('free_3',), 8.0)
    for a, b in zip(on, off):
        change = np.max(np.abs(a.clean['current_a'] - b.clean['current_a']))
        assert change > 1e-3 * np.max(np.abs(b.clean['current_a'])), a.name
        assert not np.array_equal(a.columns['current_a'], b.columns['current_a'])


def test_a_laser_delay_changes_the_reading_only():
    on, off = _on_off('11', ('free_3', 'blocked_3'), 3.0)
    for a, b in zip(on, off):
        np.testing.assert_array_equal(a.columns['current_a'], b.columns['current_a'])
        if 'force_n' in a.columns:
            np.testing.assert_array_equal(a.columns['force_n'], b.columns['force_n'])
        assert np.max(np.abs(a.columns['displacement_m'] - b.columns['displacement_m'])) > 0


@pytest.mark.parametrize('voltage', [
    {'kind': 'levels', 'levels_v': [0.0, 2.0, -2.0, 0.0], 'hold_s': 2.0},
    {'kind': 'sine', 'amplitude_v': 9.0, 'frequency_hz': 0.5, 'duration_s': 8.0}])
def test_a_suggested_recording_is_synthesized(tmp_path, voltage):
    import datetime

    from ipmc_recordings.loading import load_recording
    case = _small('35', ('free_1', 'blocked_1'))
    suggestion = {'condition': 'blocked', 'sample_rate_hz': 100.0, 'voltage': voltage,
                  'start_after_s': 5000.0, 'reason': 'a test'}
    csv_path, yaml_path = suggested_recording(case, suggestion, tmp_path)
    recording, _, warnings = load_recording(yaml_path)
    assert warnings == [] and recording.info.condition == 'blocked'
    assert recording.time_s.size == 800 and np.all(np.isfinite(recording.force_n))
    # clipped to the session's top voltage (the laser keeps the strip)
    assert np.max(np.abs(recording.voltage_command_v)) <= case.v_max + 1e-12

    def when(stamp):
        return datetime.datetime.fromisoformat(stamp.replace('Z', '+00:00'))
    first = case.session.started_at
    assert (when(recording.info.started_at) - when(first)).total_seconds() >= 5000.0
