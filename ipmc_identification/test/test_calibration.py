"""Calibration: recordings of a strip with known parameters (Table 2.2 with every entry
scaled by a random factor in [0.8, 1.25], the rig's noise) give those parameters back.

Tolerances come from bench/calibration_speed.py (5 sets, 60 s steps at 1, 2, 3 V, 100 Hz;
run of 2026-12-15): median relative error over the identified entries (lines at 1, 2 and
3 V) 0.0005-0.0043, worst 0.0090-0.0429, held-out sine displacement NRMSE 0.0052-0.0135,
30 and 35 mm strips 0.0020-0.0075. The test takes one such set with 30 s steps (half the
samples: errors about 1.4 times larger) and limits 0.01, 0.10, 0.03 and 0.03, twice the
bench's worst or more, and far below what no fit gives (Table 2.2 itself: median error
0.1, blocked-force NRMSE 1.0, 30 and 35 mm displacement NRMSE 0.3).
"""
import json
import math

from ipmc_recordings.csv_format import write_csv_recording
import numpy as np
import pytest
from scipy.optimize._numdiff import approx_derivative
from threadpoolctl import threadpool_limits
import yaml

from ipmc_common.errors import ConfigError
from ipmc_common.geometry import Geometry
from ipmc_common.parallel import Workers
from ipmc_identification.calibration.fit import calibrate, forward_differences, relative_errors
from ipmc_identification.calibration.parametrization import Parametrization, values_at
from ipmc_identification.calibration.predictions import BlockedForceTable, RecordingModel
from ipmc_identification.calibration.synthetic import (
    scaled_parameters,
    step_recordings,
    synthetic_recording,
)
from ipmc_sim.model.parameters import parameters_from_mapping
from ipmc_sim.model.plant import Plant

SAMPLE = Geometry(0.024, 0.005, 0.010, 0.0007)
LASER_M = 0.017


@pytest.fixture(scope='module')
def known(params):
    rng = np.random.default_rng(11)
    truth = scaled_parameters(params, rng)
    recordings = step_recordings(truth, SAMPLE, LASER_M, rng, duration_s=30.0)
    t = np.arange(3000) / 100.0
    sine = synthetic_recording(truth, SAMPLE, LASER_M, 3.0 * np.sin(2 * np.pi * 0.1 * t),
                               100.0, 'free', rng)
    # Fig. 2.12's check: the same material cut 30 and 35 mm long, laser 12 mm from the tip.
    longer = {f'free_2V_{L * 1e3:.0f}mm': synthetic_recording(
        truth, Geometry(L, 0.005, 0.010, 0.0007), L - 0.012, np.full(3000, 2.0), 100.0,
        'free', rng) for L in (0.030, 0.035)}
    return truth, recordings, sine, longer


def models_of(recordings):
    return [RecordingModel.of(name, r) for name, r in recordings.items()]


def test_coordinates_round_trip_and_keep_the_lines_positive(params):
    par = Parametrization.around(params, 3.0)
    again = par.to_params(par.to_theta(params))
    for key, value in values_at(params).items():
        assert values_at(again)[key] == pytest.approx(value, rel=1e-12), key
    # Every line at either of its slope bounds is still positive at 0 and 3 V.
    low, high = par.bounds()
    slopes = [i for i, n in enumerate(par.names) if n.endswith('relative_slope_per_V')]
    for bound in (low, high):
        theta = par.to_theta(params)
        theta[slopes] = bound[slopes]
        for line in par.to_params(theta).voltage_dependent().values():
            assert line(0.0) > 0 and line(3.0) > 0


def test_the_blocked_force_table_equals_the_exact_solve(params):
    plant = Plant(Geometry(0.035, 0.005, 0.010, 0.0002), params)
    beam = plant.beam
    moments = np.linspace(-1.9, 1.9, 301) * beam.flexural_rigidity / beam.length_m
    table = BlockedForceTable(beam.geometry)
    exact = beam.blocked_force(moments)
    np.testing.assert_allclose(table.force_n(moments, beam), exact, rtol=0,
                               atol=1e-9 * np.abs(exact).max())


def test_calibration_recovers_known_parameters_and_predicts_the_held_out_sine(known, params):
    truth, recordings, sine, longer = known
    before = relative_errors(params, truth, {k.split('@')[0] for k in values_at(params)})
    assert np.median(list(before.values())) > 0.05          # the start is far off
    cal = calibrate(models_of(recordings), params,
                    [RecordingModel.of('sine', sine)] + models_of(longer))
    assert cal.unidentifiable == {}
    errors = relative_errors(cal.params, truth, {k.split('@')[0] for k in values_at(truth)})
    assert np.median(list(errors.values())) < 0.01, errors
    assert max(errors.values()) < 0.10, errors
    assert cal.holdout_nrmse['sine']['displacement_m'] < 0.03
    # Calibrated on the 24 mm strip, the model predicts the longer ones.
    for name in longer:
        assert cal.holdout_nrmse[name]['displacement_m'] < 0.03, name
    # The standard errors say how far off the fit is: every coordinate within 5 of them.
    truth_theta = cal.parametrization.to_theta(truth)
    z = np.abs(cal.theta - truth_theta) / cal.std_error
    assert np.all(z < 5.0), dict(zip(cal.names, np.round(z, 1)))


def test_free_recordings_alone_cannot_separate_the_coupling_gain_from_E(known, params):
    truth, recordings, _, _ = known
    free = {k: v for k, v in recordings.items() if k.startswith('free')}
    cal = calibrate(models_of(free), params)
    assert list(cal.unidentifiable) == ['E_Pa']
    assert 'K / E' in cal.unidentifiable['E_Pa']
    assert cal.params.youngs_modulus_pa == params.youngs_modulus_pa      # held, not invented
    # What the displacement does fix is K / E: right to within the noise.
    ratio = (cal.params.coupling_gain_k(2.0) / cal.params.youngs_modulus_pa) / \
        (truth.coupling_gain_k(2.0) / truth.youngs_modulus_pa)
    assert ratio == pytest.approx(1.0, abs=0.05)


def test_current_alone_fixes_the_circuit_and_names_the_rest(known, params):
    truth, recordings, _, _ = known
    blocked = {k: r for k, r in recordings.items() if k.startswith('blocked')}
    no_force = {k: r.__class__.of(r.time_s, r.info, voltage_v=r.voltage_v,
                                  current_a=r.current_a, displacement_m=r.displacement_m)
                for k, r in blocked.items()}
    cal = calibrate(models_of(no_force), params)
    left = {k.split('@')[0].split('.')[0] for k in cal.unidentifiable}
    assert left == {'K', 'Z_per_s', 'P1_per_s', 'P2_per_s2', 'E_Pa'}
    assert all('no blocked force and no free displacement' in why
               for why in cal.unidentifiable.values())
    circuit = relative_errors(cal.params, truth, {'R_S_ohm_per_square', 'a_A_per_V3',
                                                  'rho_s_ohm_m', 'rho_f_ohm_m',
                                                  'eps_s_F_per_m', 'eps_f_F_per_m'})
    assert max(circuit.values()) < 0.10


@pytest.mark.long
def test_a_closed_loop_like_input_read_before_each_switch_is_fitted_that_way(params):
    # The voltage changes at every sample (as a controller's does) and the current is
    # read just before each change (as plant_sim and the driver read it). Fitted the
    # recording's way, the circuit comes back; read the other way, the fit is worse.
    rng = np.random.default_rng(5)
    truth = scaled_parameters(params, rng)
    n = 2000
    v = np.clip(1.5 + 1.2 * np.sin(np.arange(n) * 0.02) + rng.normal(0, 0.2, n), 0, 3.0)
    plant = Plant(SAMPLE, truth)
    current = plant.simulate(v, 0.01).current_before_switch_a + rng.normal(0, 0.2e-3, n)
    from ipmc_recordings.recording import Recording, RecordingInfo
    info = RecordingInfo(condition='blocked', sample_rate_hz=100.0, geometry=SAMPLE,
                         laser_position_m=LASER_M, current_sampled='before_switch')
    recording = Recording.of(np.arange(n) / 100.0, info, voltage_v=v, current_a=current,
                             displacement_m=np.zeros(n))
    right = calibrate([RecordingModel.of('loop', recording)], params)
    wrong = calibrate([RecordingModel.of('loop', recording.with_info(
        current_sampled='after_switch'))], params)
    assert right.fit_nrmse['loop']['current_a'] < 0.5 * wrong.fit_nrmse['loop']['current_a']
    errors = relative_errors(right.params, truth, {'R_S_ohm_per_square', 'rho_f_ohm_m'})
    assert max(errors.values()) < 0.05, errors


def test_the_cli_writes_a_material_file_the_model_loads(known, params, tmp_path, capsys):
    from ipmc_identification.cli import calibrate as cli
    truth, recordings, sine, _ = known
    (tmp_path / 'csv').mkdir()
    paths = []
    for name, recording in recordings.items():
        write_csv_recording(recording, tmp_path / 'csv' / name)
        paths += ['--recording', str(tmp_path / 'csv' / name)]
    write_csv_recording(sine, tmp_path / 'csv' / 'sine')
    out = tmp_path / 'cal'
    assert cli.main(paths + ['--holdout', str(tmp_path / 'csv' / 'sine'), '--out',
                             str(out)]) == 0
    # Progress on stderr, one line per stage (not a terminal), and none on stdout.
    printed = capsys.readouterr()
    stages = [line for line in printed.err.splitlines() if ' of at most 2000, ' in line]
    names = [line.split(',')[0].removeprefix('calibrate: ') for line in stages]
    assert names[:3] == ['circuit', 'coupling', 'stiffness']
    assert len(names) >= 4 and set(names[3:]) == {'joint'}
    assert all(' done in ' in line for line in stages)
    assert 'of at most' not in printed.out
    fitted = parameters_from_mapping(yaml.safe_load((out / 'parameters.yaml').read_text()))
    assert fitted.identification_geometry == SAMPLE
    document = json.loads((out / 'calibration.json').read_text())
    assert set(document['recordings']['holdout']) == {'sine'}
    assert set(document['recordings']['fit']) == set(recordings)
    # The file's numbers are the fit's: the model loaded from it predicts the held-out
    # sine as the report says.
    model = RecordingModel.of('sine', sine)
    from ipmc_identification.calibration.predictions import nrmse
    predicted = model.predict(fitted)['displacement_m']
    assert nrmse(model.measured['displacement_m'], predicted) == pytest.approx(
        document['recordings']['holdout']['sine']['channels']['displacement_m']['nrmse'],
        rel=1e-6)
    entry = document['parameters']['K']
    assert entry['identifiable'] and entry['slope_std_error'] > 0
    for name in list(recordings) + ['sine']:
        assert (out / f'{name}.png').stat().st_size > 10_000
    assert 'Nothing: every coordinate is fixed' in (out / 'report.md').read_text()


def test_a_dead_band_of_the_initial_model_file_is_held_and_written_back(params, tmp_path,
                                                                        capsys):
    # Recordings of a strip behind a 0.3 V dead band, which log the driver's output (as the
    # rig does): from a model file with the band, the input passes through it, the fit
    # starts where the truth is and parameters.yaml carries the band. The plain model on the
    # same input misses by far more than the noise.
    from ipmc_identification.calibration.predictions import nrmse
    from ipmc_identification.cli import calibrate as cli
    from ipmc_sim.model.augmented import load_model
    from ipmc_sim.model.driver import dead_band
    from ipmc_sim.model.parameters import parameters_to_mapping
    width, rate = 0.3, 10.0
    t = np.arange(600) / rate
    inputs = {'step_1V': np.full(600, 1.0), 'step_2p5V': np.full(600, 2.5),
              'sine': 1.5 * np.sin(2 * np.pi * 0.05 * t)}
    paths, logged = [], {}
    for i, (name, v) in enumerate(inputs.items()):
        seen = synthetic_recording(params, SAMPLE, LASER_M, dead_band(v, width), rate, 'free',
                                   np.random.default_rng(i))
        logged[name] = seen.__class__.of(seen.time_s, seen.info, voltage_v=v,
                                         current_a=seen.current_a,
                                         displacement_m=seen.displacement_m)
        write_csv_recording(logged[name], tmp_path / name)
        paths += ['--recording', str(tmp_path / name)]
    mapping = parameters_to_mapping(params, 'test')
    model_file = tmp_path / 'model.yaml'
    model_file.write_text(yaml.safe_dump({**mapping, 'augmentations': [
        {'name': 'driver_dead_band', 'parameters': {'width_v': width}}]}))
    out = tmp_path / 'cal'
    assert cli.main(paths + ['--initial', str(model_file), '--out', str(out),
                             '--max-evaluations', '20', '--quiet']) == 0
    assert capsys.readouterr().err == ''          # --quiet: no progress lines
    document = json.loads((out / 'calibration.json').read_text())
    for name in inputs:
        channels = document['recordings']['fit'][name]['channels']
        assert channels['displacement_m']['nrmse_initial'] < 0.02, name     # the noise
        plain = RecordingModel.of(name, logged[name])
        missed = nrmse(plain.measured['displacement_m'],
                       plain.predict(params)['displacement_m'])
        assert missed > 0.1, name
    _, held = load_model(out / 'parameters.yaml')
    # (a file that leaves the knee out has a sharp one, and says so when written back)
    assert [(e.name, e.values) for e in held] == [('driver_dead_band',
                                                   {'width_v': width, 'knee_v': 0.0})]
    assert 'Held: driver_dead_band' in (out / 'report.md').read_text()
    # Any other augmentation is diagnose's: refused, nothing written.
    other = tmp_path / 'mode.yaml'
    other.write_text(yaml.safe_dump({**mapping, 'augmentations': [
        {'name': 'beam_inertia', 'parameters': {'frequency_hz': 2.0, 'damping_ratio': 0.2}}]}))
    again = tmp_path / 'cal2'
    assert cli.main(paths + ['--initial', str(other), '--out', str(again)]) == 2
    assert ("calibrate holds only driver_dead_band, sensor_delay; ['beam_inertia']"
            in capsys.readouterr().err)
    assert not again.exists()


def test_a_laser_delay_of_the_initial_model_file_is_held_and_written_back(params, tmp_path,
                                                                         capsys):
    # Recordings whose laser reading lags the strip by 0.25 s (2.5 samples: the linear
    # interpolation between samples counts), delayed here by np.interp, independently of
    # the model's reading path: from a model file with the delay, the fit starts at the
    # noise (NRMSE = noise / spread, 0.002-0.003 here); the plain model on the same
    # recordings misses by 17 (the step) and 46 (the sine) times that, so 10.
    from ipmc_identification.calibration.predictions import nrmse
    from ipmc_identification.calibration.synthetic import RigNoise
    from ipmc_identification.cli import calibrate as cli
    from ipmc_sim.model.augmented import load_model
    from ipmc_sim.model.parameters import parameters_to_mapping
    delay, rate, laser_std = 0.25, 10.0, 0.5e-6
    t = np.arange(600) / rate
    inputs = {'step_2V': np.full(600, 2.0), 'sine': 2.5 * np.sin(2 * np.pi * 0.1 * t)}
    paths, logged = [], {}
    for i, (name, v) in enumerate(inputs.items()):
        rng = np.random.default_rng(i)
        clean = synthetic_recording(params, SAMPLE, LASER_M, v, rate, 'free', rng,
                                    RigNoise(0.0, 0.0, 0.2e-3))
        lagged = np.interp(t - delay, t, clean.displacement_m, left=0.0)   # from rest
        logged[name] = clean.__class__.of(
            t, clean.info, voltage_v=v, current_a=clean.current_a,
            displacement_m=lagged + rng.normal(0.0, laser_std, t.size))
        write_csv_recording(logged[name], tmp_path / name)
        paths += ['--recording', str(tmp_path / name)]
    model_file = tmp_path / 'model.yaml'
    model_file.write_text(yaml.safe_dump({**parameters_to_mapping(params, 'test'),
                                          'augmentations': [{'name': 'sensor_delay',
                                                             'parameters': {'delay_s': delay}}]}))
    out = tmp_path / 'cal'
    assert cli.main(paths + ['--initial', str(model_file), '--out', str(out),
                             '--max-evaluations', '20', '--quiet']) == 0
    assert capsys.readouterr().err == ''          # --quiet: no progress lines
    document = json.loads((out / 'calibration.json').read_text())
    for name in inputs:
        measured = logged[name].displacement_m
        floor = laser_std / np.std(measured)
        channels = document['recordings']['fit'][name]['channels']
        assert channels['displacement_m']['nrmse_initial'] < 1.5 * floor, name
        plain = RecordingModel.of(name, logged[name])
        missed = nrmse(measured, plain.predict(params)['displacement_m'])
        assert missed > 10 * floor, name
    _, held = load_model(out / 'parameters.yaml')
    assert [(e.name, e.values) for e in held] == [('sensor_delay', {'delay_s': delay,
                                                                     'lag_s': 0.0})]


def test_bad_input_stops_before_anything_is_written(params, tmp_path, capsys):
    from ipmc_identification.cli import calibrate as cli
    out = tmp_path / 'cal'
    assert cli.main(['--recording', str(tmp_path / 'none'), '--out', str(out)]) == 2
    assert "is neither an experiment bag" in capsys.readouterr().err
    assert not out.exists()
    assert cli.main(['--recording', str(tmp_path / 'none'), '--out', str(out),
                     '--workers', '0']) == 2
    assert "'--workers' must be in [1, 64], got 0" in capsys.readouterr().err
    stairs = tmp_path / 'joint'
    recording = synthetic_recording(params, SAMPLE, LASER_M, np.ones(50), 100.0, 'free',
                                    np.random.default_rng(0))
    write_csv_recording(recording.with_info(condition='joint'), stairs)
    assert cli.main(['--recording', str(stairs), '--out', str(out)]) == 2
    assert "condition 'joint' cannot be calibrated on" in capsys.readouterr().err
    assert not out.exists()
    beyond = tmp_path / 'beyond'                  # 3.6 V: rho_s of Table 2.2 is below zero
    write_csv_recording(recording.with_info(condition='free').__class__.of(
        recording.time_s, recording.info, voltage_v=np.full(50, 3.6),
        current_a=recording.current_a, displacement_m=recording.displacement_m), beyond)
    assert cli.main(['--recording', str(beyond), '--out', str(out)]) == 2
    assert "recording 'beyond': the initial parameters cannot simulate it" in \
        capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(ConfigError, match="off the 0.01 s grid"):
        t = np.arange(50) / 100.0
        t[20] += 0.004
        RecordingModel.of('x', recording.__class__.of(
            t, recording.info, voltage_v=recording.voltage_v, current_a=recording.current_a,
            displacement_m=recording.displacement_m))


def test_standard_errors_survive_columns_of_very_different_size():
    # A noise-free current makes its coordinate's column 1e9 times a laser one; two laser
    # coordinates nearly trade off (as K, P1 and P2 do). Their variances come from the 2x2
    # block alone, in closed form: inv([[a, b], [b, c]]) = [[c, -b], [-b, a]] / (ac - b^2).
    from ipmc_identification.calibration.fit import fit_statistics
    rng = np.random.default_rng(3)
    n = 400
    u, v = rng.normal(size=n), rng.normal(size=n)
    J = np.zeros((n + 1, 3))
    J[0, 0] = 1e9
    J[1:, 1], J[1:, 2] = u, u + 1e-3 * v
    residual = np.ones(n + 1) * math.sqrt((n + 1 - 3) / (n + 1))      # s^2 = 1
    a, b, c = u @ u, u @ (u + 1e-3 * v), (u + 1e-3 * v) @ (u + 1e-3 * v)
    det = a * c - b * b
    std, corr = fit_statistics(J, residual)
    assert std[0] == pytest.approx(1e-9, rel=1e-9)
    assert std[1] == pytest.approx(math.sqrt(c / det), rel=1e-6)
    assert std[2] == pytest.approx(math.sqrt(a / det), rel=1e-6)
    assert corr[1, 2] == pytest.approx(-b / math.sqrt(a * c), abs=1e-6)
    # numpy's pinv on the unscaled matrix cuts that block off (the error this avoids).
    assert math.sqrt(np.linalg.pinv(J.T @ J)[1, 1]) < 0.1 * std[1]


def test_statistics_stay_those_of_the_coordinates_still_fitted(known, params, monkeypatch):
    # Every coordinate reported unidentifiable one after the other (a standard error far
    # above IDENTIFIABLE_STD each time) until none is left: the correlations must then be
    # those of no coordinate, not of the last one set aside (the report multiplies them by
    # the fitted coordinates' standard errors).
    from ipmc_identification.calibration import fit
    _, recordings, _, _ = known
    blocked = {k: r for k, r in recordings.items() if k == 'blocked_1V'}
    real = fit.fit_statistics
    monkeypatch.setattr(fit, 'fit_statistics',
                        lambda J, r: (np.full(J.shape[1], 1e3), real(J, r)[1]))
    cal = calibrate(models_of(blocked), params, max_evaluations=40)
    n = int(cal.fitted.sum())
    assert n == 0 and cal.correlation.shape == (n, n)


def test_a_stage_keeps_c_em_simulable_at_every_voltage_any_recording_visits(params):
    # A stage fitted on blocked steps sees |V| = 2 V only; the free sine of the next stage
    # passes through 0 V. A P1 line falling to 0.8 1/s at 0 V keeps C_EM's poles real at
    # 2 V (the step simulates) and makes them complex at 0 V (the sine cannot): the stage
    # must count it a failed simulation, not a good fit of the step.
    from ipmc_identification.calibration.fit import FAILED_RESIDUAL, Objective, spread_weights
    from ipmc_identification.calibration.parametrization import COUPLING
    from ipmc_sim.model.errors import ModelError
    rng = np.random.default_rng(4)
    t = np.arange(1000) / 100.0
    models = [RecordingModel.of('blocked_2V', synthetic_recording(
        params, SAMPLE, LASER_M, np.full(t.size, 2.0), 100.0, 'blocked', rng)),
        RecordingModel.of('free_sine', synthetic_recording(
            params, SAMPLE, LASER_M, 3.0 * np.sin(2 * np.pi * 0.1 * t), 100.0, 'free', rng))]
    par = Parametrization.around(params, 3.0)
    theta = par.to_theta(par.base)
    p1_slope = par.names.index('P1_per_s.relative_slope_per_V')
    theta[p1_slope] = 0.47                     # P1(0) = P1(2 V) (1 - 2 0.47) = 0.06 P1(2 V)
    bent = par.to_params(theta)
    models[0].predict(bent)
    with pytest.raises(ModelError, match='poles not real'):
        models[1].predict(bent)
    coupling = par.indices(COUPLING)
    weights = spread_weights(models)
    stage = Objective(models, par, theta, coupling, ('force_n',), weights)
    assert np.all(stage(theta[coupling]) == FAILED_RESIDUAL)
    good = par.to_theta(par.base)
    assert np.all(np.abs(Objective(models, par, good, coupling, ('force_n',), weights)(
        good[coupling])) < FAILED_RESIDUAL)


def test_an_extension_coordinate_the_recordings_do_not_see_is_held_at_its_fitted_value(
        known, params):
    # An extension coordinate that no prediction depends on is set aside after the joint
    # fit and held where the fit left it (not put back at the library's start), and the
    # fit of the others ends where the fit without it ends.
    from ipmc_identification.calibration.fit import Extension
    _, recordings, _, _ = known
    free = models_of({k: r for k, r in recordings.items() if k.startswith('free')})

    def predict(model, p, x, channels):
        return model.predict(p, channels)
    unseen = Extension(('nothing',), np.array([0.3]), np.array([0.0]), np.array([1.0]),
                       ('joint_angle_rad',), predict)
    plain = calibrate(free, params, max_evaluations=200)
    extended = calibrate(free, params, max_evaluations=200, extension=unseen)
    assert extended.unidentifiable['nothing'] == ('the recordings do not depend on it '
                                                  '(held at its fitted value)')
    assert extended.extension_values == pytest.approx([0.3])
    last = [[s for s in c.stages if s.name == 'joint'][-1] for c in (plain, extended)]
    assert last[1].cost == pytest.approx(last[0].cost, rel=1e-6)
    for m in free:
        for c in m.channels:
            assert extended.fit_nrmse[m.name][c] == pytest.approx(plain.fit_nrmse[m.name][c],
                                                                  rel=1e-4)


class _Quadratic:
    """The duck type forward_differences reads: residuals, a counted call, its last point."""

    def __init__(self):
        self.evaluations, self.last = 0, None

    def residuals(self, x):
        return np.array([x[0] ** 2 * x[1], np.sin(x[1]) + x[2] ** 3, x[0] * x[2]])

    def __call__(self, x):
        self.evaluations += 1
        self.last = (np.array(x, float), self.residuals(x))
        return self.last[1]


def test_forward_differences_are_scipys_two_point_inside_and_at_the_bounds():
    # scipy's own '2-point' is the independent reference: the parallel Jacobian must take
    # the same points (forward, backward where the step would leave the bounds, clipped
    # to the room there is) for a fit to go the same way with or without it.
    f = _Quadratic()
    low, high = np.array([-2.0, -1.0, 0.0]), np.array([1.0, 3.0, 1e-9])
    for x in (np.array([0.5, -0.3, 5e-10]), np.array([1.0 - 1e-9, 3.0, 0.0])):
        expected = approx_derivative(f.residuals, x, method='2-point', bounds=(low, high))
        f.evaluations = 0
        J = forward_differences(f, x, (low, high), map)
        assert np.array_equal(J, expected)
        assert f.evaluations == 1 + x.size      # f0 (no call at x before) and a point each
        analytic = np.array([[2 * x[0] * x[1], x[0] ** 2, 0.0],
                             [0.0, np.cos(x[1]), 3 * x[2] ** 2],
                             [x[2], 0.0, x[0]]])
        assert np.allclose(J, analytic, atol=1e-6)
    f(x)                     # the residuals at x known: they are not evaluated again
    f.evaluations = 0
    forward_differences(f, x, (low, high), map)
    assert f.evaluations == x.size


def test_a_calibration_differenced_in_worker_processes_ends_where_one_process_ends(
        known, params):
    # The Jacobians' points evaluated two workers at a time: the same fit, step by step.
    # Both with one BLAS thread, as the pool's workers and this process have while it is
    # open: on some CPUs (an AMD EPYC here) OpenBLAS's sums over two threads differ from
    # one thread's in the last bits, and the fits' paths part from there.
    _, recordings, _, _ = known
    free = models_of({k: r for k, r in recordings.items() if k.startswith('free')})
    with threadpool_limits(limits=1, user_api='blas'):
        alone = calibrate(free, params, max_evaluations=200)
    with Workers(2) as workers:
        assert workers.differences is not None
        shared = calibrate(free, params, max_evaluations=200,
                           differences=workers.differences)
    assert [s.evaluations for s in shared.stages] == [s.evaluations for s in alone.stages]
    np.testing.assert_allclose(shared.theta, alone.theta, rtol=1e-9, atol=0)
