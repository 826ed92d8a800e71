"""The residual tests on residuals whose structure is known: white noise passes, each kind
of structure is caught by the test meant for it, and a closed loop's reaction to its own
reading is not taken for a model error."""
import numpy as np
import pytest

from ipmc_identification.diagnosis import residual_tests
from ipmc_identification.diagnosis.diagnose import voltage_that_drove
from ipmc_identification.diagnosis.residual_tests import Segment

# not imported by name: pytest would collect a name that starts with test_
residual_tests_of = residual_tests.test_channel

N, PERIOD = 1000, 0.01


def _segments(residuals, inputs):
    return [Segment(np.arange(r.size) * PERIOD, r, u, {'voltage_sign': np.sign(u)}, f'rec{i}')
            for i, (r, u) in enumerate(zip(residuals, inputs))]


def _stairs(rng, n):
    # a voltage held in steps of 50 samples, as a rig's experiments hold it
    return np.repeat(rng.uniform(-3.0, 3.0, n // 50 + 1), 50)[:n]


def test_white_noise_passes_every_test():
    rng = np.random.default_rng(0)
    t = residual_tests_of(_segments([rng.normal(size=N) for _ in range(3)],
                               [_stairs(rng, N) for _ in range(3)]), 1.0)
    assert t.white and t.uncorrelated_with_input and t.passes
    assert abs(t.rms - 1.0) < 0.05 and t.windows == []


def test_each_structure_is_caught_by_its_test():
    rng = np.random.default_rng(1)
    # Coloured: AR(1) with phi 0.5. Ljung-Box is then about n sum phi^2k = n / 3, far
    # beyond its 99.9% limit of 45 at 20 lags; the input plays no part.
    e = rng.normal(size=3 * N)
    ar = np.empty_like(e)
    ar[0] = e[0]
    for k in range(1, e.size):
        ar[k] = 0.5 * ar[k - 1] + e[k]
    u = _stairs(rng, 3 * N)
    coloured = residual_tests_of(_segments([ar], [u]), 1.0)
    assert not coloured.white and coloured.ljung_box > 10 * coloured.ljung_box_limit
    # Of the input: a gain error of a tenth, seen as a mean per voltage sign too.
    gain = residual_tests_of(_segments([rng.normal(size=3 * N) + 0.3 * u], [u]), 1.0)
    assert not gain.uncorrelated_with_input
    assert {'voltage_sign negative', 'voltage_sign positive'} <= set(gain.structured_regimes)
    # A burst of 5 noise RMS over 4.0-4.5 s is located with half-second windows, and only
    # there: a window must hold about a third of the burst to reach 3 RMS, so what is
    # located lies within a window's width of it.
    burst = rng.normal(size=N)
    burst[400:450] *= 5.0
    windows = residual_tests_of(_segments([burst], [_stairs(rng, N)]), 1.0, window_s=0.5).windows
    assert windows and all(w[0] == 'rec0' and 3.5 <= w[1] and w[2] <= 5.0 for w in windows)


def test_a_closed_loops_answer_to_its_own_reading_is_not_structure():
    # A PI-like loop on a reading that is the truth plus white noise e: the voltage held
    # from t_k is worked out from the reading at t_k, so it carries -Kp e_k. A right model
    # leaves e as its residual; against the voltage held from each sample it correlates at
    # once (and splits by voltage sign), against the voltage that drove the reading (held
    # up to the sample) it does not.
    rng = np.random.default_rng(2)
    e = rng.normal(size=3 * N)
    reference = _stairs(rng, 3 * N)
    held = 0.5 * reference - 0.8 * e
    index = np.arange(held.size)
    from_now = residual_tests_of(_segments([e], [voltage_that_drove(held, index, True)]), 1.0)
    assert not from_now.uncorrelated_with_input and from_now.cross_correlation[0] < -0.3
    drove = voltage_that_drove(held, index, False)
    assert drove[0] == 0.0 and np.array_equal(drove[1:], held[:-1])    # from rest
    before = residual_tests_of(_segments([e], [drove]), 1.0)
    assert before.passes


@pytest.mark.parametrize('rate_hz', [50.0, 1000.0])
def test_a_mismatch_brief_after_each_step_is_found_where_the_whole_rms_misses_it(rate_hz):
    """A residual of 3 noise RMS for 0.2 s after each voltage change (a lag of a few
    samples, a mode ringing), noise elsewhere: the whole RMS stays within 1.3 noise RMS,
    the test after the changes fails; plain noise passes it, at 50 Hz and at 1 kHz."""
    from ipmc_identification.diagnosis.residual_tests import TRANSIENT_S
    rng = np.random.default_rng(4)
    t = np.arange(int(40 * rate_hz)) / rate_hz
    v = np.where((t // 5) % 2 == 0, 2.0, -2.0)
    since = t % 5
    noise = rng.normal(0, 1.0, t.size)
    brief = noise + np.where(since < 0.2, 3.0 * np.sign(v), 0.0)
    for residual, quiet in ((noise, True), (brief, False)):
        test = residual_tests_of([Segment(t, residual, v)], 1.0)
        assert test.transient_quiet is quiet
        assert test.transient_samples == 7 * int(round(TRANSIENT_S * rate_hz))
    assert np.sqrt(np.mean(brief ** 2)) < 1.3
