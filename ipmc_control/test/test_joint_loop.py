"""The loop on a rotary joint's angle in-process (closed_loop with signal='joint_angle'):
IFT lowers J on the joint, and its gains hold a set point that the initial gains miss
(the joint sticks and slips under them, docs/devices-note.md); the gain schedule fitted
over joint targets (config/rotary_joint_sweep.yaml's, through the graph)."""
import numpy as np
import pytest

from ipmc_control.closed_loop import loop_runner, run_loop
from ipmc_control.pid import Gains, Pid, PidConfig
from ipmc_control.schedule import fit_log_schedule
from ipmc_control.studies.sweep import table_markdown
from ipmc_control.tuning import Tuner, TuningSettings
from ipmc_sim.devices.registry import device_from_settings

CONFIG = PidConfig(period_s=0.1, derivative_on='error', output_min_v=-3.0, output_max_v=3.0)
TARGET_RAD = 0.02
INITIAL = Gains(30.0, 10.0, 0.0)           # V/rad, V/(rad s), V s/rad


@pytest.fixture(scope='module')
def joint():
    # The simulated rig's strip (the chapter rig's model file), no laser noise: the loop
    # reads the joint's angle, not the laser.
    return device_from_settings({'device': 'rotary_joint', 'laser_noise_m': 0.0,
                                 'parameters_file':
                                     'config/materials/nafion_pt_chapter_rig.yaml'})


@pytest.fixture(scope='module')
def session(joint):
    settings = TuningSettings(target_m=TARGET_RAD, iterations=3, initial=INITIAL,
                              error_bound_m=0.05, signal='joint_angle')
    return Tuner(settings, CONFIG).run(loop_runner(joint, CONFIG, settings.samples,
                                                   'joint_angle'))


def test_ift_lowers_j_on_the_joint(session):
    costs = [h.cost_j for h in session.history] + [session.final.cost_j]
    assert all(b < a for a, b in zip(costs, costs[1:]))
    # J of eq. 2.15 worked out here from the final experiment's own samples [rad^2].
    final = session.final.normal
    own = 0.5 * np.mean((final.reference_m - final.measurement_m) ** 2)
    assert own == pytest.approx(session.final.cost_j, rel=1e-12)
    assert own < 0.6 * costs[0]                        # measured: 0.48 of the first J


def test_the_tuned_gains_hold_a_joint_set_point_the_initial_ones_miss(joint, session):
    def last_ten_seconds(gains):
        joint.reset()
        record = run_loop(joint, Pid(gains, CONFIG), np.full(300, TARGET_RAD),
                          signal='joint_angle')
        return record.measurement_m[200:]
    held = last_ten_seconds(session.final.gains)
    assert np.all(np.abs(held - TARGET_RAD) < 0.05 * TARGET_RAD)    # within 5%, still
    assert np.ptp(held) < 1e-4
    # The initial gains stick it 60% beyond the target (the slip ran past it).
    assert abs(last_ten_seconds(INITIAL)[-1] - TARGET_RAD) > 0.3 * TARGET_RAD


SWEEP_TARGETS_RAD = (0.01, 0.02, 0.05)       # micro to macro (config/rotary_joint_sweep.yaml)
SWEEP_INITIAL = Gains(150.0, 150.0, 0.0)


@pytest.fixture(scope='module')
def sweep(joint):
    """{target: the session} of IFT at each target, as the sweep runs it."""
    sessions = {}
    for target in SWEEP_TARGETS_RAD:
        settings = TuningSettings(target_m=target, iterations=3, initial=SWEEP_INITIAL,
                                  signal='joint_angle')
        sessions[target] = Tuner(settings, CONFIG).run(
            loop_runner(joint, CONFIG, settings.samples, 'joint_angle'))
    return sessions


def test_ift_lowers_j_at_every_joint_target(sweep):
    for target, session in sweep.items():
        # measured: 2.7e-5 -> 9.6e-6, 4.7e-5 -> 4.3e-5, 3.2e-4 -> 2.7e-4 rad^2
        assert session.final.cost_j < 0.95 * session.history[0].cost_j, target


def test_the_schedule_over_joint_targets_falls_as_the_chapters(sweep):
    """K = a ln(r) + b with r in radians: Kp falls with the target, as eq. 2.21's (a < 0),
    the fit explaining most of its spread; the table is in mrad and V/rad, without the
    chapter's columns (the chapter tuned a displacement)."""
    gains = [sweep[t].final.gains for t in SWEEP_TARGETS_RAD]
    fit = fit_log_schedule(SWEEP_TARGETS_RAD, gains, cutoff_m=0.01)
    assert fit.schedule.kp[0] < 0.0 and fit.r_squared['kp'] > 0.6     # measured 0.84
    assert gains[0].kp > gains[-1].kp
    rows = [{'target_m': t, 'kp': g.kp, 'ki': g.ki, 'kd': g.kd,
             'cost_j_initial': sweep[t].history[0].cost_j, 'cost_j_final': sweep[t].final.cost_j,
             'improvement_percent': 0.0} for t, g in zip(SWEEP_TARGETS_RAD, gains)]
    table = table_markdown(rows, fit, unit='rad')
    assert '| target [mrad] | Kp [V/rad] |' in table and 'chapter' not in table
    assert f'| 20 | {gains[1].kp:.1f} |' in table
