"""A discrepancy term found from the data (diagnosis/discrepancy.py): the term that made
the residual is found, named, and improves the held-out fit; noise gets none."""
import numpy as np
import pytest

from ipmc_identification.diagnosis.diagnose import block_mask
from ipmc_identification.diagnosis.discrepancy import find_term, signals_of

N, RATE_HZ, SIGMA = 4000, 50.0, 1e-6


@pytest.fixture(scope='module')
def session():
    t = np.arange(N) / RATE_HZ
    v = np.where((t // 10) % 2 == 0, 2.0, -1.0) * np.where(t < 40, 1.0, 1.5)
    y = 1e-4 * np.sign(v) * np.abs(v) ** 1.2 * (1 - np.exp(-(t % 10) / 1.5))   # a model's
    train = block_mask(t, 10.0)
    return t, v, y, train


@pytest.mark.parametrize('made_by, words, name', [
    (lambda t, v, y: -200.0 * y * np.abs(y),          # 7% at the largest reading
     'a static compression of the displacement reading, growing with its size', 'y_abs_y'),
    (lambda t, v, y: 0.2e-6 * t,
     'an additive drift of the displacement reading, unrelated to the voltage', 'time'),
])
def test_the_term_that_made_the_residual_is_found_and_named(session, made_by, words, name):
    t, v, y, train = session
    rng = np.random.default_rng(1)
    residual = made_by(t, v, y) + rng.normal(0, SIGMA, N)
    found = find_term(residual, signals_of(y, v, np.zeros(N), t), train, ~train,
                      np.full(N, SIGMA), 'displacement reading')
    assert found.terms[0]['name'] == name and found.terms[0]['words'] == words
    assert found.heldout_rms_before > 3.0 and found.heldout_rms_after < 1.1


def test_noise_gets_no_term(session):
    t, v, y, train = session
    residual = np.random.default_rng(2).normal(0, SIGMA, N)
    found = find_term(residual, signals_of(y, v, np.zeros(N), t), train, ~train,
                      np.full(N, SIGMA), 'displacement reading')
    assert found.terms == [] and found.heldout_rms_after == found.heldout_rms_before
