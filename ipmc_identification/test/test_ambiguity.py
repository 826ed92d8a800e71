"""The ambiguity rule (diagnosis/ambiguity.py): two explanations the held-out blocks cannot
tell apart, against the noise's own spread."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from ipmc_identification.diagnosis.ambiguity import (
    AMBIGUITY_Z,
    block_chi2,
    compare,
    held_blocks,
    rivals,
)

BLOCKS, PER_BLOCK = 40, 500


def two_fits(offset):
    """Block chi-squares of a right model (residual: the noise) and one off by `offset`
    noise units everywhere."""
    rng = np.random.default_rng(3)
    e = rng.normal(size=(BLOCKS, PER_BLOCK))
    return np.sum(e ** 2, axis=1), np.sum((e - offset) ** 2, axis=1)


def test_a_difference_within_the_noise_is_not_told_apart_and_a_large_one_is():
    # The difference of the two chi-squares per block is sum(offset^2 - 2 offset e): its
    # spread 2 offset sqrt(n) per block, so Delta's standard error 2 offset sqrt(n B).
    for offset, apart in ((0.005, False), (0.2, True)):
        right, off = two_fits(offset)
        c = compare(right, off, 1, 1, math.log(BLOCKS * PER_BLOCK))
        expected_se = 2 * offset * math.sqrt(PER_BLOCK * BLOCKS)
        assert c.std_error == pytest.approx(expected_se, rel=0.3)
        assert c.told_apart is apart and c.blocks == BLOCKS
        assert c.delta == pytest.approx(np.sum(off - right))
    # A parameter more costs ln N: two equal fits, the one with more parameters below.
    right, _ = two_fits(0.0)
    assert compare(right, right, 1, 3, 10.0).delta == pytest.approx(20.0)
    assert AMBIGUITY_Z == 2.0


def test_the_held_out_blocks_and_their_chi_square():
    held = {'a': np.array([False, True, True, False, True]), 'b': np.array([True, False])}
    models = [SimpleNamespace(name='a', measured={'current_a': np.arange(5.0)}),
              SimpleNamespace(name='b', measured={'current_a': np.ones(2)})]
    blocks = held_blocks(models, held)
    assert [(n, i.tolist()) for n, i in blocks] == [('a', [1, 2]), ('a', [4]), ('b', [0])]
    predictions = {'a': {'current_a': np.zeros(5)}, 'b': {'current_a': np.zeros(2)}}
    noise = {('a', 'current_a'): 2.0, ('b', 'current_a'): 0.5}
    assert block_chi2(models, predictions, blocks, noise).tolist() == [
        (1 + 4) / 4, 16 / 4, 1 / 0.25]


def test_a_rival_is_another_effect_that_explains_as_well():
    blocks = [('r', np.arange(k * PER_BLOCK, (k + 1) * PER_BLOCK)) for k in range(BLOCKS)]
    rng = np.random.default_rng(3)
    noise_e = rng.normal(size=BLOCKS * PER_BLOCK)
    models = [SimpleNamespace(name='r', measured={'current_a': noise_e})]

    def candidate(name, variant, offset, score):
        aug = SimpleNamespace(name=name, variant=variant, parameters=('p',),
                              key=f'{name}/{variant}')
        return SimpleNamespace(augmentation=aug, score=score,
                               predictions={'r': {'current_a': np.full(noise_e.size,
                                                                       offset)}})
    best = candidate('drift', '', 0.0, 100.0)
    others = [candidate('drift', 'other form', 0.001, 99.0),     # the same effect
              candidate('asymmetry', '', 0.005, 98.0),            # as good
              candidate('delay', '', 0.2, 50.0),                  # told apart
              candidate('band', '', 0.004, 97.0)]                 # as good, does not explain
    noise = {('r', 'current_a'): 1.0}
    found = rivals(best, others, lambda c: c.augmentation.name != 'band', models, blocks,
                   noise, math.log(noise_e.size))
    assert [c.augmentation.name for c, _ in found] == ['asymmetry', 'delay']
    assert not found[0][1].told_apart and found[1][1].told_apart
