"""The stepper motor's design study: its verdicts against its quasi-static margins, the
design it picks beside the chapter's, and the Dask path giving the local path's table."""
import json
import math

import pytest

from ipmc_common.parameter_files import load_document
from ipmc_control.cli import stepper_design as cli
from ipmc_control.studies.stepper_design import (
    DesignPoint,
    checked_base,
    evaluate,
    grid,
    run_grid,
    summary,
)
from ipmc_sim.devices.stepper_motor import GRAM_FORCE_N

CONFIG = 'config/stepper_motor_2.yaml'
CHAPTER_FRICTION_N = 0.27 * GRAM_FORCE_N


@pytest.fixture(scope='module')
def base():
    return cli.base_of(load_document(CONFIG))


@pytest.fixture(scope='module')
def results(base):
    points = grid([0.012, 0.015, 0.035, 0.045], [3.0], [6.0, 8.0], [CHAPTER_FRICTION_N])
    return run_grid(points, base, map)


def test_a_point_short_of_breaking_away_never_turns(results):
    # Two ways to the same physics: the margin is the quasi-static torque of one strip on
    # its first pin; the verdict is the dynamic run of the whole motor. Below 1 the run
    # cannot turn (45 mm: 0.93 at 8 s); a turning point has a margin above 1.
    for r in results:
        if math.isfinite(r.torque_margin) and r.torque_margin < 1.0:
            assert not r.turns and r.angle_deg == 0.0
        if r.turns:
            assert r.torque_margin > 1.0 and r.steps_made == 8
            assert r.angle_deg == pytest.approx(360.0, abs=2.0)
    # The margin falls with the strip's length (force ~ 1 / L^2 of a strip bent alike).
    at_8s = sorted((r for r in results if r.step_time_s == 8.0 and
                    math.isfinite(r.torque_margin)), key=lambda r: r.length_total_m)
    assert [r.torque_margin for r in at_8s] == sorted((r.torque_margin for r in at_8s),
                                                      reverse=True)


def test_the_study_picks_the_shortest_turning_strip_beside_the_chapters(results):
    s = summary(results)
    # 12 mm cannot reach across the pins' path (refused, said in the note); 15 mm turns.
    assert s['shortest_turning_length_m'] == 0.015
    twelve = s['lengths']['0.012']
    assert not twelve['turns'] and 'too short for the pins' in twelve['notes'][0]
    assert s['chapter_length_m'] == 0.035 and s['chapter_length_turns'] is True
    assert s['lengths']['0.035']['step_times_s'] == [8.0]     # 6 s pushes fall short
    assert s['lengths']['0.035']['largest_step_rate_hz'] == pytest.approx(1 / 16.0)


def test_the_axes_of_the_study_replace_the_motors_own(base):
    assert 'length_total_m' not in base and base['actuator_count'] == 2
    longer = evaluate(DesignPoint(0.045, 3.0, 8.0, CHAPTER_FRICTION_N), base)
    weaker = evaluate(DesignPoint(0.035, 3.0, 8.0, 2 * CHAPTER_FRICTION_N), base)
    chapter = evaluate(DesignPoint(0.035, 3.0, 8.0, CHAPTER_FRICTION_N), base)
    assert chapter.turns and not longer.turns and not weaker.turns
    assert weaker.torque_margin == pytest.approx(chapter.torque_margin / 2, rel=1e-9)


def test_the_cli_on_a_dask_cluster_writes_the_local_table(tmp_path, base):
    distributed = pytest.importorskip('distributed')
    args = ['--config', CONFIG, '--lengths-mm', '15', '35', '--step-times-s', '8', '--quiet']
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=':0') as cluster:
        assert cli.main(args + ['--out', str(tmp_path / 'dask'), '--dask',
                                cluster.scheduler_address]) == 0
    points = grid([0.015, 0.035], [3.0], [8.0], [CHAPTER_FRICTION_N])
    local = json.loads(json.dumps([r.__dict__ for r in run_grid(points, base, map)],
                                  default=float))
    written = json.loads((tmp_path / 'dask' / 'design.json').read_text())
    assert written['points'] == local
    for name in ('design.md', 'design.png', 'motor_run.png'):
        assert (tmp_path / 'dask' / name).stat().st_size > 0
    assert '**15 mm**' in (tmp_path / 'dask' / 'design.md').read_text()


def test_bad_input_stops_before_any_point(tmp_path, capsys):
    other = tmp_path / 'joint.yaml'
    other.write_text('plant_sim:\n  ros__parameters:\n    device: rotary_joint\n')
    assert cli.main(['--config', str(other), '--out', str(tmp_path / 'x')]) == 2
    assert "'device' must be stepper_motor" in capsys.readouterr().err
    assert cli.main(['--config', CONFIG, '--out', str(tmp_path / 'y'),
                     '--lengths-mm', '-5']) == 2
    assert '--lengths-mm: every value must be > 0' in capsys.readouterr().err
    assert not (tmp_path / 'y').exists()
    with pytest.raises(Exception, match="'actuator_count' must be 2 or 4"):
        checked_base({'actuator_count': 3})
