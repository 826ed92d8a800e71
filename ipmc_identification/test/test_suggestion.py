"""The recording that would decide (diagnosis/suggestion.py): each candidate's model
simulated on what the rig can do next, the plan separating them most suggested."""
import numpy as np
import pytest

from ipmc_common.geometry import Geometry
from ipmc_identification.calibration.predictions import RecordingModel
from ipmc_identification.calibration.synthetic import RigNoise, synthetic_recording
from ipmc_identification.diagnosis.augmentations import LIBRARY
from ipmc_identification.diagnosis.diagnose import Candidate
from ipmc_identification.diagnosis.suggestion import menu, suggest
from ipmc_sim.model.plant import Plant
from ipmc_sim.model.sensor import LaserSensor

SAMPLE = Geometry(0.024, 0.005, 0.010, 0.0007)
LASER_M, RATE_HZ = 0.017, 50.0
LIFE_S = 600.0
SIGMA = {'current_a': 2e-4, 'displacement_m': 2e-6}


def drying(rate_per_s):
    """dehydration_drift at g = exp(-t / LIFE_S) (rate 1 / LIFE_S), or none (rate ~0)."""
    aug = LIBRARY['dehydration_drift']
    values = np.array([rate_per_s, LIFE_S, 1.0])
    return Candidate(aug, values, np.zeros(3), 0.0, 0.0, 100.0)


@pytest.fixture(scope='module')
def session(params):
    rng = np.random.default_rng(0)
    silent = RigNoise(0.0, 0.0, 0.0, 0.0)
    models = [RecordingModel.of(f'free_{v:g}V', synthetic_recording(
        params, SAMPLE, LASER_M, np.full(500, v), RATE_HZ, 'free', rng, noise=silent))
        for v in (1.0, 2.0)]
    noise = {(m.name, c): s for m in models for c, s in SIGMA.items()}
    return models, [0.0, 10.0], noise


def test_the_plan_that_separates_a_drying_strip_from_a_fresh_one_is_the_latest_and_largest(
        params, session):
    models, offsets, noise = session
    s = suggest([drying(1.0 / LIFE_S), drying(1e-9)], models, offsets, params, noise)
    plans = menu(models, offsets)
    # The session's own rig: free only (it had no blocked recording), at most its 2 V.
    assert {p.condition for p in plans} == {'free'}
    assert max(max(np.abs(p.voltage_v())) for p in plans) == pytest.approx(2.0)
    # Drying grows with operating time and shows in proportion to the response: the latest
    # plan, at the largest voltage held longest (a step, not a sine).
    assert s.plan.start_after_s == max(p.start_after_s for p in plans)
    assert s.plan.voltage == {'kind': 'levels', 'levels_v': [2.0, 0.0], 'hold_s': 10.0}
    # Its predicted separation, worked out here from the model's laser reading: the drying
    # strip reads g(t) = exp(-t / LIFE_S) of the fresh one, the current the same.
    plant = Plant(SAMPLE, params, sensor=LaserSensor(LASER_M), allow_extrapolation=True)
    v = s.plan.voltage_v()
    fresh = plant.simulate(v, 1.0 / RATE_HZ).sensor_m
    t_op = s.plan.start_after_s + np.arange(v.size) / RATE_HZ
    expected = np.sum(((1.0 - np.exp(-t_op / LIFE_S)) * fresh / SIGMA['displacement_m']) ** 2)
    (pair,) = s.separation.values()
    assert pair['chi2_difference'] == pytest.approx(expected, rel=0.02)
    assert pair['rms_difference_noise']['current_a'] < 1e-6
