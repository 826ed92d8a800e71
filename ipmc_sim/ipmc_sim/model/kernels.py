"""The model's loops over samples, compiled (numba).

While the voltage is held every linear block of the model has constant coefficients, and
all samples are one period h apart, so one exact transition over h, worked out once per
run of held voltage, carries a block from each sample to the next. The component modules
work out those transitions with array operations (every exponential of a run at once: a
vectorised exponential costs a tenth of a compiled scalar one); what is left here is the
sequential part, a few multiply-adds per sample, which as array operations would cost a
Python call per sample.

The result is exact for the held input, as the closed forms of lti.py are: it does not
depend on h except through the input itself and rounding (about one unit in the last
place per sample, and the blocks are stable, so that stays below 1e-12 relative over
10^4 samples; tests hold both to the closed forms).

Compiled functions are cached on disk (numba's cache beside this file, or its user-wide
cache where that is read-only): the first import in a fresh install compiles them, a few
seconds once.
"""
import math

from numba import njit
import numpy as np


@njit(cache=True)
def section_response(transition, x_ss, length, x0, voltage, current_gain, current_state,
                     polymer_gain, polymer_state):
    """An electrode section over each sample of run r: its capacitor voltages x move as
    x -> x_ss[r] + transition[:, :, r] (x - x_ss[r]) (both charge toward the same x_ss);
    its current is d V + e . x and its polymer voltage v V + w . x.

    transition (2, 2, R) the exact transition over one sample period at run r's |V|,
    x_ss (R,) the steady capacitor voltage [V], length (R,) samples per run, x0 (2,) [V];
    voltage (R,) [V], current_gain d (R,) [S], current_state e (2, R) [S], polymer_gain
    v (R,), polymer_state w (2, R). Returns the states (2, n + 1) at every sample and after
    the last [V], the current (n,) [A] and the polymer voltage (n,) [V] at every sample."""
    n = length.sum()
    states = np.empty((2, n + 1))
    current = np.empty(n)
    polymer = np.empty(n)
    a0, a1 = x0[0], x0[1]
    k = 0
    for r in range(length.size):
        p00, p01 = transition[0, 0, r], transition[0, 1, r]
        p10, p11 = transition[1, 0, r], transition[1, 1, r]
        steady, v = x_ss[r], voltage[r]
        for _ in range(length[r]):
            states[0, k], states[1, k] = a0, a1
            current[k] = current_gain[r] * v + current_state[0, r] * a0 \
                + current_state[1, r] * a1
            polymer[k] = polymer_gain[r] * v + polymer_state[0, r] * a0 \
                + polymer_state[1, r] * a1
            d0, d1 = a0 - steady, a1 - steady
            a0 = steady + p00 * d0 + p01 * d1
            a1 = steady + p10 * d0 + p11 * d1
            k += 1
    states[0, k], states[1, k] = a0, a1
    return states, current, polymer


@njit(cache=True)
def modal_states(decay, residue, constant_weight, constant, amplitude_weight, amplitude,
                 amplitude_step, length, q0):
    """States of two first-order modes, dq_i/dt = m_i q_i + b_i u, driven over each run r by
    u(s) = c_r + sum_j a_jr exp(r_jr s), s the time since the run's start (the coupling's
    modal form, its input the beam current: segments.ExponentialSegments).

    Over one sample from offset s: q_i -> decay_i q_i + b_i (c W0_i + sum_j a_j
    exp(r_j s) W_ij), with decay_i = exp(m_i h), W0_i and W_ij the integrals over [0, h] of
    exp(m_i (h - t)) and of exp(m_i (h - t)) exp(r_j t), and exp(r_j s) carried from sample
    to sample by amplitude_step_j = exp(r_j h).

    decay, residue (b), constant_weight (W0): (2, R); constant (R,); amplitude_weight (W):
    (2, J, R); amplitude, amplitude_step: (J, R); length (R,); q0 (2,). Returns the states
    (2, n + 1) at every sample and after the last."""
    inputs = amplitude.shape[0]
    states = np.empty((2, length.sum() + 1))
    grown = np.empty(inputs)
    q0_, q1_ = q0[0], q0[1]
    k = 0
    for r in range(length.size):
        for j in range(inputs):
            grown[j] = amplitude[j, r]
        for _ in range(length[r]):
            states[0, k], states[1, k] = q0_, q1_
            w0 = constant[r] * constant_weight[0, r]
            w1 = constant[r] * constant_weight[1, r]
            for j in range(inputs):
                w0 += grown[j] * amplitude_weight[0, j, r]
                w1 += grown[j] * amplitude_weight[1, j, r]
                grown[j] *= amplitude_step[j, r]
            q0_ = decay[0, r] * q0_ + residue[0, r] * w0
            q1_ = decay[1, r] * q1_ + residue[1, r] * w1
            k += 1
    states[0, k], states[1, k] = q0_, q1_
    return states


@njit(cache=True)
def displacement_at_x(moment, segment_m, segments, rigidity, x_m):
    """y [m] where the segmented beam under a uniform moment (per sample, [N m]) crosses
    the line x = x_m (a fixed laser spot), NaN where it does not reach it: Beam.shape's
    chaining (every segment turned by phi = M ds / (E I) from the one before, its end at
    ds + i M ds^2 / (2 E I) in its own frame), then ElasticCurve.displacement_at_x's
    interpolation, without keeping the curve."""
    out = np.empty(moment.size)
    xs = np.empty(segments + 1)
    ys = np.empty(segments + 1)
    for k in range(moment.size):
        turn = np.exp(1j * (moment[k] * (segment_m / rigidity)))
        chord = segment_m + 1j * (moment[k] * (segment_m ** 2 / (2.0 * rigidity)))
        z = 0j
        direction = 1.0 + 0j
        xs[0], ys[0] = 0.0, 0.0
        before = 1 if x_m > 0.0 else 0          # nodes with x < x_m
        for i in range(segments):
            z = z + direction * chord
            direction = direction * turn
            xs[i + 1], ys[i + 1] = z.real, z.imag
            if z.real < x_m:
                before += 1
        if before == 0 or before == segments + 1:
            out[k] = math.nan
        else:
            x0, x1 = xs[before - 1], xs[before]
            y0, y1 = ys[before - 1], ys[before]
            out[k] = y0 + (y1 - y0) * (x_m - x0) / (x1 - x0)
    return out
