"""diagnose on recordings of a strip with known parameters (Table 2.2 scaled by 0.8-1.25)
and the rig's noise, the effect put in by code of its own here (not the library's
formulas): nothing when nothing is there, the right name and size when it is."""
from dataclasses import replace
import json
from types import SimpleNamespace

from ipmc_recordings.csv_format import write_csv_recording
from ipmc_recordings.recording import Recording
import numpy as np
import pytest
from scipy.optimize import brentq
import yaml

from ipmc_common.geometry import Geometry
from ipmc_identification.calibration.predictions import RecordingModel
from ipmc_identification.calibration.synthetic import (
    RigNoise,
    scaled_parameters,
    synthetic_recording,
)
from ipmc_identification.diagnosis.augmentations import LIBRARY
from ipmc_identification.diagnosis.diagnose import (
    ALWAYS_REFITTED,
    MAX_REFITS,
    NOISE_RATIO,
    SCORE_MIN,
    Candidate,
    _channel_nrmse,
    better_of,
    block_mask,
    diagnose,
    hidden_candidates,
    noise_rms,
    other_forms,
    why_not_kept,
)
from ipmc_sim.model.held_sample import hold_sample
from ipmc_sim.model.plant import Plant, PlantState

SAMPLE = Geometry(0.024, 0.005, 0.010, 0.0007)
LASER_M = 0.017
RATE_HZ, N = 100.0, 4000


def recordings(params, rng, effect=lambda name, t, y: y, on_force=lambda name, t, f: f,
               driver=None, strip_sees=None, on_current=lambda v, i: i, beam_share=None):
    """Free and blocked steps at 1-3 V, a +-3 V sine and a -2 V to +2 V step, 40 s each;
    `effect` changes the clean laser reading of free recordings before the noise,
    `on_force` the clean force of blocked ones, `on_current` (the voltage held from each
    sample, the current read just after its switch) the clean current of every
    recording. With `driver` (the command -> the voltage at the strip) the recordings log
    the command only; with `strip_sees` (the voltage logged -> the one at the strip) they
    log the voltage as ever. With `beam_share` ((name, condition, the clean recording) ->
    the share of the free section's current that still flows, per sample) that section's
    current, as the model splits it, is lowered by what it no longer passes."""
    t = np.arange(N) / RATE_HZ
    inputs = {f'{c}_{v:g}V': (c, np.full(N, v)) for c in ('free', 'blocked')
              for v in (1.0, 2.0, 3.0)}
    inputs['free_sine'] = ('free', 3.0 * np.sin(2 * np.pi * 0.1 * t))
    inputs['free_reverse'] = ('free', np.where(t < 20, -2.0, 2.0))
    noise = RigNoise()
    out = []
    for name, (condition, v) in inputs.items():
        applied = v if driver is None else driver(condition, v)
        if strip_sees is not None:
            applied = strip_sees(v)
        clean = synthetic_recording(params, SAMPLE, LASER_M, applied, RATE_HZ, condition,
                                    rng, noise=RigNoise(0.0, 0.0, 0.0, 0.0))
        y = clean.displacement_m if condition == 'blocked' else \
            effect(name, t, clean.displacement_m)
        laser = np.round((y + rng.normal(0, noise.laser_std_m, N)) / 3e-6) * 3e-6
        current = on_current(v, clean.current_a)
        if beam_share is not None:
            beam = Plant(SAMPLE, params, allow_extrapolation=True).simulate(
                applied, 1.0 / RATE_HZ).current_beam_a
            current = current - beam * (1.0 - beam_share(name, condition, clean))
        signals = dict(voltage_v=v, current_a=current
                       + rng.normal(0, noise.current_std_a, N), displacement_m=laser)
        if condition == 'blocked':
            signals['force_n'] = on_force(name, t, clean.force_n) + rng.normal(
                0, noise.force_std_n, N)
        if driver is not None:
            signals['voltage_command_v'] = signals.pop('voltage_v')
        out.append(RecordingModel.of(name, Recording.of(t, clean.info, **signals)))
    return out


def candidates(*keys):
    """The library's members `keys` alone: a test about one effect and the rivals that
    decide its way through diagnose (the whole library's other fits add minutes and
    nothing that test asserts)."""
    return {k: LIBRARY[k] for k in keys}


STRAIN = 'electrode_resistance_strain/resistance in proportion to strain'
STRAIN_EXP = 'electrode_resistance_strain/paths lost exponentially with strain'
LINEAR, TAFEL = ('electrolysis_current/linear above its onset',
                 'electrolysis_current/Tafel kinetics behind a resistance')


@pytest.fixture(scope='module')
def strip(params):
    return scaled_parameters(params, np.random.default_rng(21))


def test_the_noise_estimate_and_the_split(params):
    rng = np.random.default_rng(0)
    t = np.arange(3000) / 100.0
    smooth = 1e-3 * (1 - np.exp(-t / 3.0))
    assert noise_rms(smooth + rng.normal(0, 2e-4 * 1e-3, t.size)) == pytest.approx(2e-7,
                                                                                   rel=0.1)
    # A closed loop on a noisy sensor: the current jumps from sample to sample with the
    # voltage. That is response, which the model predicts; only the 0.2 mA left is noise.
    response = 0.02 * np.sign(rng.normal(size=t.size))
    chattering = response + rng.normal(0, 2e-4, t.size)
    assert noise_rms(chattering) > 10 * 2e-4
    assert noise_rms(chattering, response) == pytest.approx(2e-4, rel=0.1)
    # A model wrong from sample to sample does not raise the estimate above the data's.
    assert noise_rms(chattering, -response) == pytest.approx(noise_rms(chattering))
    # A settled strip through the rig's laser (1 um of noise, 3 um steps): most samples
    # read one value, and the residual against a model that is right but for the rounding
    # is no smoother than the rounding. Its error is about 1 um RMS; the estimate is kept
    # at or above the rounding's own 3 um / sqrt(12) = 0.87 um (it was 0.2 nm).
    # 60 s, still for the last 45 at 1.2 mm: on a step, so the noise seldom crosses one.
    settled = 1.2e-3 * (1 - np.exp(-np.arange(6000) / 100.0 / 3.0))
    reading = np.round((settled + rng.normal(0, 1e-6, settled.size)) / 3e-6) * 3e-6
    error = float(np.std(reading - settled))
    assert 0.6 * error < noise_rms(reading, settled) < 1.5 * error
    assert noise_rms(reading, settled) >= 3e-6 / np.sqrt(12.0) * (1 - 1e-9)
    # An unquantised reading's estimate does not move (its smallest changes are tiny).
    noisy = smooth + rng.normal(0, 1e-6, t.size)
    assert noise_rms(noisy, smooth) == pytest.approx(1e-6, rel=0.1)
    train = block_mask(t, 10.0)
    assert train[:1000].all() and not train[1000:2000].any() and train[2000:].all()


def test_a_refit_that_scores_worse_held_out_gives_way_to_the_held_fit():
    class Fit:
        def __init__(self, name, score):
            self.name, self.score = name, score
    held = [Fit('drying held', 80.0), Fit('delay held', 40.0)]
    refits = [Fit('drying refit', -5e10), Fit('delay refit', 60.0)]   # the first wandered off
    assert [f.name for f in better_of(held, refits)] == ['drying held', 'delay refit']


def test_the_other_forms_of_the_two_best_effects_are_refitted_too():
    # As on a laser lagging 0.1 s: a beam mode's refit first, the transport delay's
    # second; the lag (the delay's other form) scored well below it with Table 2.2 held.
    def candidate(key, score):
        aug = LIBRARY[key]
        return Candidate(aug, np.zeros(len(aug.parameters)), np.zeros(len(aug.parameters)),
                         0.0, 0.0, score)
    held = [candidate('beam_inertia', 3.7e4), candidate('sensor_delay/transport delay', 3.3e4),
            candidate('sensor_delay/first-order lag', 3.1e4),
            candidate('direction_asymmetry/by voltage sign', 20.0),
            candidate('direction_asymmetry/by bending direction', 10.0)]
    refitted = [replace(held[0], score=1.42e5), replace(held[1], score=1.37e5),
                replace(held[3], score=30.0)]
    assert [c.augmentation.key for c in other_forms(refitted, held)] == [
        'sensor_delay/first-order lag']
    # A third effect's other forms are left, and so are forms that do not score, or
    # score less than half their effect's best held score.
    assert other_forms(refitted, held, effects=1) == []
    assert other_forms([replace(held[3], score=1e4)], held) == []
    far = held[:2] + [replace(held[2], score=1.6e4)]
    assert other_forms(refitted[:2], far) == []


def test_the_second_round_takes_first_what_changes_every_failing_channel():
    # Held scores as a dead band's case gives them (its band the lowest of all: with the
    # nominal model held it is only scored, at 0.1 V).
    score = {'electrolysis_current': 6e5, 'direction_asymmetry': 2.5e5,
             'electrode_resistance_strain': -2e3, 'dehydration_drift': -1.1e4,
             'driver_dead_band': -1.3e8}
    candidates = sorted(
        (Candidate(a, np.zeros(len(a.parameters)), np.zeros(len(a.parameters)), 0.0, 0.0,
                   score.get(a.name, 0.0)) for a in LIBRARY.values()),
        key=lambda c: -c.score)

    def order(**rms):
        tests = {channel: SimpleNamespace(rms=value, transient_quiet=True)
                 for channel, value in rms.items()}
        return [c.augmentation.key for c in hidden_candidates(candidates, tests)]

    # Every channel fails: the driver's forms first (they change all three and show first
    # in the current; an output resistance only where the command alone was logged: the
    # caller leaves it out elsewhere), then the other forms changing all three (the strain
    # forms through the free section's current, drying through the polymer), then those
    # changing the displacement and the force, then the current alone, each group by its
    # held score.
    assert order(current_a=24.0, displacement_m=8.9, force_n=6.7) == [
        'driver_current_limit/output resistance',
        'driver_dead_band',
        'electrode_resistance_strain/resistance in proportion to strain',
        'electrode_resistance_strain/paths lost exponentially with strain',
        'dehydration_drift/through the polymer',
        'dehydration_drift',
        'electrolysis_current/linear above its onset',
        'electrolysis_current/Tafel kinetics behind a resistance']
    # The current recorded and noise: not the band nor a Faradaic current, which change it
    # first; never a candidate the calibration cannot hide.
    assert order(current_a=1.1, displacement_m=8.9, force_n=6.7) == [
        'electrode_resistance_strain/resistance in proportion to strain',
        'electrode_resistance_strain/paths lost exponentially with strain',
        'dehydration_drift',
        'dehydration_drift/through the polymer']
    # No current recorded: the band may still be what the displacement lacks (last here:
    # it changes no more of the failing channels than the others, and its held score is
    # the lowest).
    assert order(displacement_m=8.9)[-1] == 'driver_dead_band'
    assert order(current_a=1.0, displacement_m=1.2, force_n=0.9) == []
    for c in hidden_candidates(candidates, {'displacement_m': SimpleNamespace(rms=5.0)}):
        assert list(c.values) == list(c.augmentation.initial)


def test_nothing_is_named_where_nothing_is_left_out(params, strip):
    d = diagnose(recordings(strip, np.random.default_rng(1)), params)
    assert (d.verdict, d.mismatch_found) == ('none', False)
    assert all(c.score < 25 for c in d.candidates)
    # A dead band is not fitted with the nominal model held: scored at its initial width,
    # with no standard error (nothing determined it), and not calibrated again.
    band = next(c for c in d.candidates if c.augmentation.name == 'driver_dead_band')
    np.testing.assert_allclose(band.values, band.augmentation.initial, rtol=1e-12)
    assert band.params is None
    assert np.isnan(band.std_error).all()


def _late(name, t, y):
    """The laser reading 5 samples (50 ms) late, shifted sample by sample."""
    return np.concatenate([np.full(5, y[0]), y[:-5]])


# Its rival: the beam's first mode, the other lag of the displacement.
DELAY_LIBRARY = ('sensor_delay/transport delay', 'beam_inertia')


@pytest.fixture(scope='module')
def delayed(params, strip):
    """(the recordings of a strip with a late laser, its diagnosis on one process)."""
    models = recordings(strip, np.random.default_rng(2), _late)
    return models, diagnose(models, params, library=candidates(*DELAY_LIBRARY), workers=1)


def test_a_delayed_laser_is_named_and_its_delay_measured(params, delayed):
    models, d = delayed
    # These recordings cannot tell a 50 ms delay from a 4.7 Hz mode damped 0.73 (held-out
    # scores 54215 and 54148, the difference 1.5 standard errors, 2026-12-25): ambiguous,
    # both listed with their fits, and the recording that would decide suggested.
    assert d.verdict == 'ambiguous' and d.chosen is None
    delay = next(c for c, _ in d.ambiguous if c.augmentation.name == 'sensor_delay')
    assert {c.augmentation.name for c, _ in d.ambiguous} == {'sensor_delay', 'beam_inertia'}
    assert delay.values[0] == pytest.approx(0.05, abs=0.005)
    held = {m.name: ~d.masks[m.name] for m in d.models}
    assert _channel_nrmse(d.models, delay.predictions, held, 'displacement_m') < \
        0.5 * d.heldout_nrmse_before['displacement_m']
    # On two processes both leaders are refitted at once, each in a worker: the same
    # fits, model run for model run, and the same scores.
    assert len(d.refits) == 2
    shared = diagnose(models, params, library=candidates(*DELAY_LIBRARY), workers=2)
    assert [(r['key'], r['evaluations'], r['score']) for r in shared.refits] == \
        [(r['key'], r['evaluations'], r['score']) for r in d.refits]
    assert shared.verdict == d.verdict


def test_the_suggested_recording_decides_the_delayed_laser(params, strip, delayed):
    # The suggested recording, made on the same strip with the same late laser, decides.
    models, d = delayed
    plan = d.suggestion.plan
    v = plan.voltage_v()
    clean = synthetic_recording(strip, SAMPLE, LASER_M, v, plan.sample_rate_hz,
                                plan.condition, np.random.default_rng(9),
                                noise=RigNoise(0.0, 0.0, 0.0, 0.0))
    rng = np.random.default_rng(10)
    reading = _late('suggested', clean.time_s, clean.displacement_m)
    made = Recording.of(clean.time_s, clean.info, voltage_v=v,
                        current_a=clean.current_a + rng.normal(0, 2e-4, v.size),
                        displacement_m=np.round((reading + rng.normal(0, 1e-6, v.size))
                                                / 3e-6) * 3e-6)
    decided = diagnose(models + [RecordingModel.of('suggested', made)], params,
                       library=candidates(*DELAY_LIBRARY), workers=2)
    assert decided.verdict == 'sensor_delay'


def test_a_weaker_bend_one_way_is_named_asymmetry(params, strip, tmp_path, capsys):
    # Bending toward negative y is 20% weaker than the model says, applied to the
    # displacement itself (the library scales the coupling input instead).
    def weaker_down(name, t, y):
        return np.where(y < 0, 0.8 * y, y)
    models = recordings(strip, np.random.default_rng(3), weaker_down)
    for m in models:
        write_csv_recording(m.recording, tmp_path / m.name)
    from ipmc_identification.cli import diagnose as cli
    out = tmp_path / 'diagnosis'
    args = sum((['--recording', str(tmp_path / m.name)] for m in models), [])
    assert cli.main(args + ['--out', str(out)]) == 0
    # Progress on stderr, a line per stage (not a terminal): the nominal calibration's,
    # the candidates n of m, each refit's; stdout has the verdict alone.
    printed = capsys.readouterr()
    assert printed.out.splitlines()[-1].startswith('diagnose: verdict direction_asymmetry')
    assert 'elapsed' not in printed.out
    lines = printed.err.splitlines()
    assert 'diagnose: nominal calibration: circuit, ' in lines[0]
    fitted = [line for line in lines if line.startswith('diagnose: candidates fitted, ')]
    assert len(fitted) == 1 and ' done in ' in fitted[0]
    # All but the two current-driven forms (the voltage at the strip was logged).
    m = len(LIBRARY) - sum(a.name == 'driver_current_limit' for a in LIBRARY.values())
    assert f', {m} of {m}, ' in fitted[0]
    assert any(line.startswith('diagnose: refit 1 of at most ') for line in lines)
    document = json.loads((out / 'diagnosis.json').read_text())
    assert (document['verdict'], document['mismatch_found']) == ('direction_asymmetry', True)
    effect = document['effects'][0]
    ratio = effect['parameters']['gain_negative']['value'] / \
        effect['parameters']['gain_positive']['value']
    assert ratio == pytest.approx(0.8, abs=0.02)
    assert effect['heldout_nrmse_after']['displacement_m'] < \
        0.5 * effect['heldout_nrmse_before']['displacement_m']
    assert not document['channels']['displacement_m']['before']['passes']
    def key_of(e):          # an effect entry's Augmentation.key
        return e['name'] + (f"/{e['variant']}" if e['variant'] else '')
    # The refits are listed in the order run, the leaders first (from the nominal
    # result); the kept effect scores the better of its held fit and its refit.
    first = [r for r in document['refits'] if r['start'] == 'nominal']
    assert first == document['refits'][:len(first)]
    refit = next(r for r in first if r['name'] == key_of(effect))
    assert effect['score'] == pytest.approx(max(refit['score'], refit['held_score']))
    # The kept effect leaves every channel as noise, so the leaders after the first two
    # were not refitted (what they could score more would be the noise's), though a
    # third was there: a candidate not refitted scoring above SCORE_MIN with Table 2.2 held.
    # (After them, the other forms of those two effects close to their held scores.)
    assert all(c['after']['rms'] <= NOISE_RATIO for c in document['channels'].values())
    assert len({r['name'].split('/')[0] for r in first}) == ALWAYS_REFITTED < MAX_REFITS
    refitted = {r['name'] for r in first}
    assert any(e['score'] > SCORE_MIN for e in document['effects']
               if key_of(e) not in refitted)
    assert document['model_file'] == 'model.yaml' and (out / 'model.yaml').is_file()
    for name in ('report.md', 'before_after.png', 'residual_displacement_m.png'):
        assert (out / name).is_file(), name
    # The model file carries it with its uncertainty; the rig built on it bends 20% less
    # toward -y (a user re-tunes on that rig), and the material alone is beside it.
    from ipmc_sim.model.augmented import load_model
    from ipmc_sim.model.parameters import load_parameters
    from ipmc_sim.rig import rig_from_settings
    params_file, (entry,) = load_model(out / 'model.yaml')
    assert (entry.name, entry.variant) == (effect['name'], effect['variant'])
    assert entry.std_error['gain_negative'] == pytest.approx(
        effect['parameters']['gain_negative']['std_error'])
    rig = rig_from_settings({'parameters_file': str(out / 'model.yaml'), 'length_total_m':
                             SAMPLE.length_total_m, 'thickness_m': SAMPLE.thickness_m,
                             'laser_position_m': LASER_M})
    up = [rig.advance((1.0,)).displacement_m for _ in range(200)][-1]
    rig.reset()
    down = [rig.advance((-1.0,)).displacement_m for _ in range(200)][-1]
    assert -down / up == pytest.approx(0.8, abs=0.03)
    assert load_parameters(out / 'parameters.yaml') == params_file
    # simulate runs the same file: a -1 V step ends 20% short of a +1 V one.
    from ipmc_sim.cli import simulate
    finals = []
    for volts in (1.0, -1.0):
        experiment = tmp_path / f'step_{volts:+g}.yaml'
        experiment.write_text(yaml.safe_dump({'simulate': {'ros__parameters': {
            'parameters_file': str(out / 'model.yaml'),
            'geometry': {'length_total_m': SAMPLE.length_total_m,
                         'length_clamped_m': SAMPLE.length_clamped_m,
                         'width_m': SAMPLE.width_m, 'thickness_m': SAMPLE.thickness_m},
            'duration_s': 20.0, 'output_rate_hz': 10.0,
            'input': {'kind': 'step', 'amplitude_v': volts},
            'laser': {'position_m': LASER_M}}}}))
        assert simulate.main(['--config', str(experiment), '--out',
                              str(tmp_path / f'sim_{volts:+g}')]) == 0
        summary = json.loads((tmp_path / f'sim_{volts:+g}' / 'summary.json').read_text())
        assert summary['augmentations'] == ['direction_asymmetry']
        finals.append(summary['final_tip_displacement_m'])
    assert -finals[1] / finals[0] == pytest.approx(0.8, abs=0.03)


def test_bad_input_is_refused_before_anything_runs(tmp_path, capsys):
    from ipmc_identification.cli import diagnose as cli
    assert cli.main(['--recording', str(tmp_path / 'none'), '--out',
                     str(tmp_path / 'out')]) == 2
    assert 'is neither an experiment bag' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


@pytest.mark.long
def test_cracking_electrodes_hidden_by_the_calibration_are_found_again(params, strip):
    # The response times exp(-eps / 2%), eps the surface strain: (t / 2) kappa with the
    # free reading's curvature at the laser, kappa = 2 y / (x^2 + y^2) (an arc through the
    # clamp), and (t / 2) M / EI with M = 2 F L_B / 3 from the blocked force. In steady steps
    # that is a K falling with voltage, which the nominal calibration takes: with it held,
    # neither strain form scores; calibrated with Table 2.2 from the initial parameters (the
    # second round of diagnose) the exponential one ranks first, its sensitivity near
    # 1 / 2%, and the held-out NRMSE of both channels falls by more than half (the
    # benchmark's goal). Named or not: the displacement keeps about 3 noise RMS of 29 and
    # the force 2.6 of 31, more than the criterion lets pass (the arc's curvature of the
    # free reading and the model's sigma / E differ by a percent or so at 3 V); then the
    # report says which channel stopped it. The two strain forms compete (the comparison
    # the test is about); with the whole library the drying refit runs first in the
    # second round (both change the displacement and the force) and explains less.
    half, critical = SAMPLE.thickness_m / 2.0, 0.02
    rigidity = strip.youngs_modulus_pa * SAMPLE.second_moment_m4

    def passed_free(y):
        return np.exp(-half * 2.0 * np.abs(y) / (LASER_M ** 2 + y ** 2) / critical)

    def passed_blocked(f):
        moment = 2.0 * np.abs(f) * SAMPLE.length_beam_m / 3.0
        return np.exp(-half * moment / rigidity / critical)

    def passed(name, condition, clean):
        # The electrodes pass that share of the free section's current as well.
        return (passed_blocked(clean.force_n) if condition == 'blocked'
                else passed_free(clean.displacement_m))
    d = diagnose(recordings(strip, np.random.default_rng(5),
                            lambda name, t, y: y * passed_free(y),
                            lambda name, t, f: f * passed_blocked(f), beam_share=passed),
                 params, library=candidates(STRAIN, STRAIN_EXP))
    best = d.candidates[0]
    assert best.augmentation.key == STRAIN_EXP
    assert best.params is not None and best.values[0] == pytest.approx(1.0 / critical, rel=0.1)
    held = {m.name: ~d.masks[m.name] for m in d.models}
    for channel in ('displacement_m', 'force_n'):
        before = d.heldout_nrmse_before[channel]
        assert _channel_nrmse(d.models, best.predictions, held, channel) < 0.5 * before
    assert d.verdict in ('electrode_resistance_strain', 'unexplained')
    if d.verdict == 'unexplained':
        why = why_not_kept(d)
        assert d.closest.augmentation.key == best.augmentation.key and why['significant']
        assert not all(row['explained'] for row in why['channels'].values())
        assert all(row['rms_after'] < row['rms_before'] for row in why['channels'].values())
    else:
        assert d.closest is None


@pytest.mark.long
def test_a_faradaic_current_the_calibration_took_is_found_again(params, strip):
    # Water splitting drawn as a plain conductance from 1.23 V on, 5 mS (G (|V| - 1.23)
    # with its sign, the library's form with the onset where thermodynamics puts it: not
    # the benchmark's smooth onset at 1.5 V). The nominal calibration takes much of it into
    # the steady-state coefficient a (a V^3 rises as fast between 2 and 3 V), and the
    # conductances and K move with it: with that held the Faradaic branch has nothing left
    # to add, its held fit runs to its lower bound and scores nothing. Calibrated with
    # Table 2.2 from the initial parameters (the second round) it is named, its
    # conductance and onset measured, and the current's held-out NRMSE falls by half. Its
    # two forms compete (the onset's, not Tafel's, is named); with the whole library the
    # second round first refits the dead band and the strain and drying forms, which change
    # more of the failing channels and explain none.
    conductance, onset = 5e-3, 1.23

    def splitting(v, i):
        return i + conductance * np.sign(v) * np.clip(np.abs(v) - onset, 0.0, None)
    d = diagnose(recordings(strip, np.random.default_rng(8), on_current=splitting), params,
                 library=candidates(LINEAR, TAFEL))
    assert d.verdict == 'electrolysis_current'
    assert d.chosen.values[0] == pytest.approx(conductance, rel=0.1)
    assert d.chosen.values[1] == pytest.approx(onset, abs=0.1)
    assert d.chosen.augmentation.variant == 'linear above its onset'
    # Refitted once: from the nominal result where its held fit still scores (with the
    # steps' aftermath held out in turn it does, 2026-12-25), else from the initial file.
    assert [r['start'] for r in d.refits if r['key'] == LINEAR] in (['nominal'], ['initial'])
    assert d.heldout_nrmse_after['current_a'] < 0.5 * d.heldout_nrmse_before['current_a']


def _current_limited(params, limit_a):
    """A driver that holds the command unless the current at a switch would exceed
    limit_a, then the voltage at which it is +-limit_a (Brent's method on the current,
    which rises with the voltage, to 1e-12 V: half the time of 40 bisections): stepped
    sample by sample here, the library solves it over whole recordings."""
    plant = Plant(SAMPLE, params, allow_extrapolation=True)

    def driver(condition, command):
        state, out = PlantState(), np.empty_like(command)
        for k, v in enumerate(command):
            current = hold_sample(plant, state, v, 0.0).current_a
            if abs(current) > limit_a:
                target = np.copysign(limit_a, current)
                v = brentq(lambda u, s=state, i=target: hold_sample(plant, s, u, 0.0).current_a - i,
                           -3.1, 3.1, xtol=1e-12)
            out[k] = v
            state = hold_sample(plant, state, v, 1.0 / RATE_HZ).state
        return out
    return driver


@pytest.mark.long
def test_a_driver_that_limits_its_current_is_named_where_only_the_command_was_logged(
        params, strip):
    # 0.3 A: the 2 and 3 V steps, the sine's extremes and the reversal ask for more (up to
    # about 0.8 A), the 1 V step does not. The force and displacement lag where the current
    # is held; only the command is in the recordings.
    limit = 0.3
    models = recordings(strip, np.random.default_rng(6), driver=_current_limited(strip, limit))
    peaks = [np.max(np.abs(m.measured['current_a'])) for m in models]
    assert max(peaks) < limit + 0.005 and min(peaks) < 0.9 * limit   # held, and not everywhere
    # Its rival: the other driver effect that changes every channel (a dead band, hidden
    # by the calibration, refitted only if the limit does not explain the data).
    d = diagnose(models, params,
                 library=candidates('driver_current_limit/hard limit', 'driver_dead_band'))
    assert d.verdict == 'driver_current_limit'
    assert d.chosen.values[0] == pytest.approx(limit, rel=0.02)
    assert d.heldout_nrmse_after['current_a'] < 0.5 * d.heldout_nrmse_before['current_a']
    # With the voltage at the strip logged, the sag is in the input: nothing for it to do.
    first = models[0].recording
    logged = RecordingModel.of('logged', replace(first, voltage_v=first.voltage_command_v))
    assert LIBRARY['driver_current_limit/hard limit'].shows_in(models[0])
    assert not LIBRARY['driver_current_limit/hard limit'].shows_in(logged)


def _behind_resistance(params, resistance_ohm):
    """A driver with an output resistance: over each sample the strip sees v with
    f(v) = v + R I(v) - command = 0, I its current just after the switch to v, by the
    secant method from the command and command - R I(command) (I is nearly linear in v:
    two or three steps) to 1e-10 V, stepped sample by sample here; a free and a blocked
    recording of one command see the same voltage (the circuit does not know the stop)."""
    plant = Plant(SAMPLE, params, allow_extrapolation=True)
    seen = {}

    def driver(condition, command):
        if command.tobytes() not in seen:
            state, out = PlantState(), np.empty_like(command)
            for k, c in enumerate(command):
                def f(u, s=state, c=c):
                    return u + resistance_ohm * hold_sample(plant, s, u, 0.0).current_a - c
                u0, f0 = c, f(c)
                u1 = c - f0
                for _ in range(30):
                    f1 = f(u1)
                    if f1 == f0 or abs(u1 - u0) < 1e-10:
                        break
                    u0, u1, f0 = u1, u1 - f1 * (u1 - u0) / (f1 - f0), f1
                out[k] = u1
                state = hold_sample(plant, state, u1, 1.0 / RATE_HZ).state
            seen[command.tobytes()] = out
        return seen[command.tobytes()]
    return driver


@pytest.mark.long
def test_a_driver_with_an_output_resistance_is_told_from_a_limit(params, strip):
    # 0.8 ohm: the current peaks after the steps (up to about 0.3 A) lose a quarter of a
    # volt at the strip, the current with it and in proportion (not cut to one level, as
    # a limit's); only the command is in the recordings. The two forms of a driver that
    # sags compete: the resistance is named, its value measured.
    resistance = 0.8
    models = recordings(strip, np.random.default_rng(16),
                        driver=_behind_resistance(strip, resistance))
    d = diagnose(models, params, library=candidates('driver_current_limit/hard limit',
                                                    'driver_current_limit/output resistance'))
    assert d.verdict == 'driver_current_limit'
    assert d.chosen.augmentation.variant == 'output resistance'
    assert d.chosen.values[0] == pytest.approx(resistance, rel=0.05)
    assert d.heldout_nrmse_after['current_a'] < 0.5 * d.heldout_nrmse_before['current_a']


@pytest.mark.long
def test_a_dead_band_between_driver_and_strip_is_named_and_its_width_measured(params, strip):
    # The strip sees the logged voltage less its part within +-0.25 V (0 V inside, |V|
    # less 0.25 beyond). The nominal calibration takes the shortfall into the strip's
    # conductances and K, so with them held the band scores nothing; calibrated with Table
    # 2.2 from the initial parameters (diagnose's second round) it is named, with its
    # width, and the held-out current and displacement NRMSE fall by more than half. It
    # changes every failing channel, the only hidden candidate that does, so it is the
    # round's first refit, and its last: it leaves every channel as noise. Its rival here
    # is drying (hidden too, changing two of the three: after the band in the round);
    # with the whole library the two electrolysis forms also lead the first round, and
    # their refits explain none.
    width = 0.25
    models = recordings(strip, np.random.default_rng(7),
                        strip_sees=lambda v: v - np.clip(v, -width, width))
    d = diagnose(models, params, library=candidates('driver_dead_band', 'dehydration_drift'))
    assert d.verdict == 'driver_dead_band'
    assert [r['key'] for r in d.refits if r['start'] == 'initial'] == ['driver_dead_band']
    assert d.chosen.values[0] == pytest.approx(width, rel=0.03)
    for channel in ('current_a', 'displacement_m'):
        assert d.heldout_nrmse_after[channel] < 0.5 * d.heldout_nrmse_before[channel]
    assert all(t.rms < 1.3 for t in d.tests_after.values())
