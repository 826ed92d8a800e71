"""The model's linear blocks over a held series, compiled (numba).

Every linear block of the model (an electrode section, the coupling C_EM) has two states
and, while the voltage is held, constant coefficients with two real distinct eigenvalues,
so over s in a run of held voltage its state moves exactly as

    x(s) = x_ss + sum_j exp(lam_j s) P_j (x0 - x_ss),

P_1 = (A - lam_2 I) / (lam_1 - lam_2), P_2 = I - P_1 its spectral projectors. All samples
are one period h apart, so the transition over h, worked out once per run (the element
values once per distinct |V|), carries a block from each sample to the next: a few
multiply-adds per sample. Written as array operations that cost a Python call per
operation, per recording; here a recording is one call per block.

The result is exact for the held input: it does not depend on h except through the input
itself and rounding (about one unit in the last place per sample, and the blocks are
stable, so that stays below 1e-12 relative over 10^4 samples; the tests hold the blocks to
closed forms, to scipy's matrix exponential and to ODE solves).

Compiled functions are cached on disk (numba's cache beside this file, or its user-wide
cache where that is read-only): the first import in a fresh install compiles them, a few
seconds once.
"""
import math

from numba import njit
import numpy as np


@njit(cache=True)
def _section_modes(w0, w1, r0, r1):
    """(ok, lam_1, lam_2, P_1) of a section's dx/dt = A x + b V from its node equation's
    w (V_sec = v V + w . x) and its branches' rates r_k = G_k / C_k: A = diag(r) (w 1^T -
    I). ok is False where the eigenvalues are not real and distinct."""
    a00, a01, a10, a11 = r0 * (w0 - 1.0), r0 * w1, r1 * w0, r1 * (w1 - 1.0)
    half_trace = 0.5 * (a00 + a11)
    det = a00 * a11 - a01 * a10
    disc = half_trace * half_trace - det
    if disc <= 1e-12 * max(half_trace * half_trace, abs(det)):
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    root = math.sqrt(disc)
    lam0, lam1 = half_trace + root, half_trace - root
    gap = lam0 - lam1
    return True, lam0, lam1, (a00 - lam1) / gap, a01 / gap, a10 / gap, (a11 - lam1) / gap


@njit(cache=True)
def electrode_section(gains, rate, voltage, length, level_of_run, h, x0):
    """An electrode section (circuit.py) over every run: per |V| level its node equation at
    the polymer, V_sec = v V + w . x and I = d V + e . x, as gains (7, L) = (v, w0, w1, d,
    e0, e1, 1 / (1 + R G_ss)), and its branches' rates G_k / C_k (2, L) [1/s], both from
    section_gains; the runs' voltage [V], length and level, the sample period h [s], the
    capacitor voltages x0 (2,) [V] at the start.

    The branches C_k dv_k/dt = G_k (V_sec - v_k) make dx/dt = A x + b V; A's eigenvalues
    lam (real and distinct) and spectral projectors P_j = (A - lam_other I) / (lam_j -
    lam_other) give exp(A s) = sum_j exp(lam_j s) P_j; both capacitors charge toward
    x_ss = V / (1 + R G_ss). Per run the transition over one sample, then the
    recurrence, and the run's current as the exponential sum I(s) = d V + e . x_ss +
    sum_j (e . P_j (x_start - x_ss)) exp(lam_j s).

    Returns (bad, states (2, n + 1), current (n,), polymer voltage (n,), and the current's
    segments: constant (R,), amplitude (2, R), rate (2, R)); bad is -1, or the first level
    whose eigenvalues are not real and distinct (nothing else is then meaningful)."""
    levels = gains.shape[1]
    lam = np.empty((2, levels))
    proj = np.empty((2, 2, 2, levels))          # P[j, row, column, level]
    for lv in range(levels):
        ok, lam0, lam1, p00, p01, p10, p11 = _section_modes(gains[1, lv], gains[2, lv],
                                                            rate[0, lv], rate[1, lv])
        if not ok:
            return (lv, np.empty((2, 0)), np.empty(0), np.empty(0), np.empty(0),
                    np.empty((2, 0)), np.empty((2, 0)))
        lam[0, lv], lam[1, lv] = lam0, lam1
        proj[0, 0, 0, lv], proj[0, 0, 1, lv], proj[0, 1, 0, lv], proj[0, 1, 1, lv] = \
            p00, p01, p10, p11
        proj[1, 0, 0, lv], proj[1, 0, 1, lv], proj[1, 1, 0, lv], proj[1, 1, 1, lv] = \
            1.0 - p00, -p01, -p10, 1.0 - p11
    runs = length.size
    n = length.sum()
    states = np.empty((2, n + 1))
    current = np.empty(n)
    polymer = np.empty(n)
    constant = np.empty(runs)
    amplitude = np.empty((2, runs))
    rate = np.empty((2, runs))
    a0, a1 = x0[0], x0[1]
    k = 0
    for r in range(runs):
        lv, v = level_of_run[r], voltage[r]
        steady = v * gains[6, lv]
        d, e0, e1 = gains[3, lv], gains[4, lv], gains[5, lv]
        decay0, decay1 = math.exp(lam[0, lv] * h), math.exp(lam[1, lv] * h)
        f00 = decay0 * proj[0, 0, 0, lv] + decay1 * proj[1, 0, 0, lv]
        f01 = decay0 * proj[0, 0, 1, lv] + decay1 * proj[1, 0, 1, lv]
        f10 = decay0 * proj[0, 1, 0, lv] + decay1 * proj[1, 1, 0, lv]
        f11 = decay0 * proj[0, 1, 1, lv] + decay1 * proj[1, 1, 1, lv]
        # The run's current as an exponential sum, from its start state.
        s0, s1 = a0 - steady, a1 - steady
        constant[r] = d * v + (e0 + e1) * steady
        for j in range(2):
            c0 = proj[j, 0, 0, lv] * s0 + proj[j, 0, 1, lv] * s1
            c1 = proj[j, 1, 0, lv] * s0 + proj[j, 1, 1, lv] * s1
            amplitude[j, r] = e0 * c0 + e1 * c1
            rate[j, r] = lam[j, lv]
        for _ in range(length[r]):
            states[0, k], states[1, k] = a0, a1
            current[k] = d * v + e0 * a0 + e1 * a1
            polymer[k] = gains[0, lv] * v + gains[1, lv] * a0 + gains[2, lv] * a1
            d0, d1 = a0 - steady, a1 - steady
            a0 = steady + f00 * d0 + f01 * d1
            a1 = steady + f10 * d0 + f11 * d1
            k += 1
    states[0, k], states[1, k] = a0, a1
    return -1, states, current, polymer, constant, amplitude, rate


@njit(cache=True)
def _section_at(section, steady, v_abs):
    """A section's gains at one |V| [V] (electrode_section's seven, then the rates G_f / C_f
    and G_s / C_s [1/s]) from its coefficients (circuit.ElectrodeSection.coefficients) and
    those of the steady conductivity (circuit.steady_conductivity_constants): the element
    values of ElectrodeSection.elements, steady_conductivity and node_equation, the same
    operations in the same order (a test holds the two to the same numbers)."""
    g, R = section[0], section[1]
    a, g_C, g_B, R_e = steady[0], steady[1], steady[2], steady[3]
    c = a * v_abs ** 2
    qa = g_C * g_B * R_e
    qb = g_C + g_B - c * R_e * g_B
    root = math.sqrt(qb * qb + 4.0 * qa * c)
    if qb >= 0:
        y = 2.0 * c / (qb + root if qb + root > 0 else 1.0)
    else:
        y = (root - qb) / (2.0 * qa)
    G_f = g / (section[2] * v_abs + section[3])
    G_s = g / (section[4] * v_abs + section[5])
    C_f = g * (section[6] * v_abs + section[7])
    C_s = g * (section[8] * v_abs + section[9])
    G_ss = g * y
    G_total = G_ss + G_f + G_s
    D = 1.0 + R * G_total
    w0, w1 = R * G_f / D, R * G_s / D
    return (1.0 / D, w0, w1, G_total / D, G_total * w0 - G_f, G_total * w1 - G_s,
            1.0 / (1.0 + R * G_ss), G_f / C_f, G_s / C_s)


@njit(cache=True)
def section_gains(section, steady, levels):
    """electrode_section's gains (7, L) and rates (2, L) at the |V| levels [V] of a run,
    from the section's coefficients and the steady conductivity's (_section_at): in one
    call, where the element values, the steady conductivity and the node equation as array
    operations cost some thirty NumPy calls of a few elements each per section."""
    gains = np.empty((7, levels.size))
    rate = np.empty((2, levels.size))
    for lv in range(levels.size):
        g = _section_at(section, steady, levels[lv])
        for i in range(7):
            gains[i, lv] = g[i]
        rate[0, lv], rate[1, lv] = g[7], g[8]
    return gains, rate


@njit(cache=True)
def _switch_current(v, x, sections, steady):
    """The strip's current [A] just after switching to v [V] from capacitor voltages x
    (section, capacitor): I = d V + e . x of each section at |v|."""
    total = 0.0
    for s in range(2):
        gain = _section_at(sections[s], steady, abs(v))
        total += gain[3] * v + gain[4] * x[s, 0] + gain[5] * x[s, 1]
    return total


@njit(cache=True)
def _increasing_root(a, b, c, low, high, scale, x, sections, steady, tolerance, iterations):
    """The voltage v in [low, high] where f(v) = a I(v) + b v - c is 0, I the current at
    the switch to v (_switch_current, rising with v; a, b >= 0): regula falsi with the
    Illinois step, bracketed (f(low) <= 0 <= f(high), a bound f cannot cross taken as its
    end), to `tolerance` of `scale` [the unit of f] in at most `iterations`."""
    f_low = min(a * _switch_current(low, x, sections, steady) + b * low - c, 0.0)
    f_high = max(a * _switch_current(high, x, sections, steady) + b * high - c, 0.0)
    side = 0.0                      # +1: high moved last, -1: low
    v = high
    for _ in range(iterations):
        span = f_high - f_low
        v = (low * f_high - high * f_low) / span if span > 0 else 0.5 * (low + high)
        f = a * _switch_current(v, x, sections, steady) + b * v - c
        if abs(f) <= tolerance * scale:
            break
        if f > 0:
            if side > 0:
                f_low *= 0.5
            high, f_high, side = v, f, 1.0
        else:
            if side < 0:
                f_high *= 0.5
            low, f_low, side = v, f, -1.0
    return v


@njit(cache=True)
def driver_run(command, limited, sections, steady, limit, resistance, rail, h, tolerance,
               iterations):
    """The voltage [V] a driver whose output depends on its current holds over each
    sample of a run from rest (driver.current_driven_input), sample by sample where
    `limited` (elsewhere the command): behind an output resistance [ohm] (> 0), the v with
    v = command - resistance I(v); then, where the current at the switch exceeds `limit`
    [A] (inf: none), the voltage within +-rail at which it is +-limit (both to `tolerance`
    of 1 V or of the limit, _increasing_root); then both sections carried over h at that
    voltage exactly. sections (2, 10): ElectrodeSection.coefficients of the clamped and
    the beam section; steady (4,): steady_conductivity_constants. Returns (bad, voltage
    (n,)): bad is -1, or the sample at whose voltage a section's eigenvalues are not real
    and distinct."""
    n = command.size
    out = np.empty(n)
    x = np.zeros((2, 2))
    for k in range(n):
        v = command[k]
        if limited[k]:
            if resistance > 0:
                current = _switch_current(v, x, sections, steady)
                # v + R I(v) rises with v: the root lies between v - R I(v) and v.
                end = min(max(v - resistance * current, -rail), rail)
                low, high = (end, v) if current > 0 else (v, end)
                if current != 0:
                    v = _increasing_root(resistance, 1.0, v, low, high, 1.0, x, sections,
                                         steady, tolerance, iterations)
            current = _switch_current(v, x, sections, steady)
            if abs(current) > limit:
                target = limit if current > 0 else -limit
                low, high = (-rail, v) if current > 0 else (v, rail)
                v = _increasing_root(1.0, 0.0, target, low, high, limit, x, sections,
                                     steady, tolerance, iterations)
        out[k] = v
        for s in range(2):
            gain = _section_at(sections[s], steady, abs(v))
            ok, lam0, lam1, p00, p01, p10, p11 = _section_modes(gain[1], gain[2], gain[7],
                                                                gain[8])
            if not ok:
                return k, out
            steady_v = v * gain[6]
            decay0, decay1 = math.exp(lam0 * h), math.exp(lam1 * h)
            d0, d1 = x[s, 0] - steady_v, x[s, 1] - steady_v
            x[s, 0] = steady_v + (decay0 * p00 + decay1 * (1.0 - p00)) * d0 \
                + (decay0 * p01 - decay1 * p01) * d1
            x[s, 1] = steady_v + (decay0 * p10 - decay1 * p10) * d0 \
                + (decay0 * p11 + decay1 * (1.0 - p11)) * d1
    return -1, out


@njit(cache=True)
def _exp_convolution(a, b, h):
    """The integral over [0, h] of exp(a (h - s)) exp(b s), as exp(max(a, b) h)
    (1 - exp(-|a - b| h)) / |a - b|: nothing overflows for long intervals, and a == b (the
    limit h exp(a h)) is filled in."""
    gap = abs(a - b)
    ratio = -math.expm1(-gap * h) / gap if gap != 0.0 else h
    return ratio * math.exp(max(a, b) * h)


@njit(cache=True)
def coupling_response(decay_rate, residue, constant, amplitude, rate, length, level_of_run, h,
                      q0):
    """The coupling's two modes (coupling.py: dq_i/dt = m_i q_i + A_i u) over every run:
    their poles m (2, L) and residues A (2, L) per |V| level, the input's segments per run
    (constant (R,), amplitude and rate (J, R)), the runs' length and level, the sample
    period h [s], q0 (2,). The weights of modal_states worked out per run here. Returns
    the states (2, n + 1)."""
    runs, inputs = length.size, amplitude.shape[0]
    decay = np.empty((2, runs))
    res = np.empty((2, runs))
    constant_weight = np.empty((2, runs))
    amplitude_weight = np.empty((2, inputs, runs))
    amplitude_step = np.empty((inputs, runs))
    for r in range(runs):
        lv = level_of_run[r]
        for i in range(2):
            m = decay_rate[i, lv]
            decay[i, r] = math.exp(m * h)
            res[i, r] = residue[i, lv]
            constant_weight[i, r] = _exp_convolution(m, 0.0, h)
            for j in range(inputs):
                amplitude_weight[i, j, r] = _exp_convolution(m, rate[j, r], h)
        for j in range(inputs):
            amplitude_step[j, r] = math.exp(rate[j, r] * h)
    return modal_states(decay, res, constant_weight, constant, amplitude_weight, amplitude,
                        amplitude_step, length, q0)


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
    interpolation (between the nodes before and after the last of those short of x_m),
    without keeping the curve.

    While the whole beam turns by less than pi / 2 every segment advances in x, so the
    first node at or beyond x_m ends the walk (the nodes past the laser are not needed);
    a beam curled further is walked to its tip."""
    out = np.empty(moment.size)
    xs = np.empty(segments + 1)
    ys = np.empty(segments + 1)
    for k in range(moment.size):
        out[k] = math.nan
        if x_m <= 0.0:
            continue
        phi = moment[k] * (segment_m / rigidity)
        turn = np.exp(1j * phi)
        chord = segment_m + 1j * (moment[k] * (segment_m ** 2 / (2.0 * rigidity)))
        z = 0j
        direction = 1.0 + 0j
        if abs(phi) * segments < 0.5 * math.pi:
            before = z
            for _ in range(segments):
                z = z + direction * chord
                direction = direction * turn
                if z.real >= x_m:
                    out[k] = before.imag + (z.imag - before.imag) * (x_m - before.real) \
                        / (z.real - before.real)
                    break
                before = z
            continue
        xs[0], ys[0] = 0.0, 0.0
        count = 1                                # nodes with x < x_m
        for i in range(segments):
            z = z + direction * chord
            direction = direction * turn
            xs[i + 1], ys[i + 1] = z.real, z.imag
            if z.real < x_m:
                count += 1
        if count < segments + 1:
            x0, x1 = xs[count - 1], xs[count]
            y0, y1 = ys[count - 1], ys[count]
            out[k] = y0 + (y1 - y0) * (x_m - x0) / (x1 - x0)
    return out


@njit(cache=True)
def second_order_filter(b, a, x):
    """y = lfilter(b, a, x) for a second-order section with a[0] = 1 (scipy.signal's
    direct form II transposed, the same operations in the same order), from rest."""
    y = np.empty(x.size)
    z0 = z1 = 0.0
    for k in range(x.size):
        y[k] = z0 + b[0] * x[k]
        z0 = z1 + b[1] * x[k] - a[1] * y[k]
        z1 = b[2] * x[k] - a[2] * y[k]
    return y


@njit(cache=True)
def _tip_loaded_chain(moment, force, s, rigidity, x_arms, xs, ys, thetas):
    """Beam._chain for one sample with one point force [N] at the tip (the last of the
    nodes s): one pass along the segments with moment arms from x_arms, into xs, ys,
    thetas (the same operations in the same order)."""
    last = s.size - 1
    xs[0], ys[0], thetas[0] = 0.0, 0.0, 0.0
    for i in range(last):
        ds = s[i + 1] - s[i]
        m_end = moment + force * (x_arms[last] - x_arms[i + 1])
        c, sn = math.cos(thetas[i]), math.sin(thetas[i])
        p_local = force * c
        v = m_end * (ds ** 2 / (2 * rigidity)) + p_local * (ds ** 3 / (3 * rigidity))
        phi = m_end * (ds / rigidity) + p_local * (ds ** 2 / (2 * rigidity))
        xs[i + 1] = xs[i] + ds * c - v * sn
        ys[i + 1] = ys[i] + ds * sn + v * c
        thetas[i + 1] = thetas[i] + phi


@njit(cache=True)
def tip_loaded_shape(moment, force, s, rigidity, tolerance_m, iterations):
    """Beam.shape of one sample under a uniform moment [N m] and a point force [N, +y] at
    the tip, on the nodes s: the same fixed point on the deformed x (from the straight
    beam, until no node's x moves by tolerance_m), as (x, y, theta) of every node; x is
    empty when it did not converge in `iterations`."""
    x_arms = s.copy()
    xs, ys, thetas = np.empty(s.size), np.empty(s.size), np.empty(s.size)
    for _ in range(iterations):
        _tip_loaded_chain(moment, force, s, rigidity, x_arms, xs, ys, thetas)
        change = 0.0
        for i in range(s.size):
            change = max(change, abs(xs[i] - x_arms[i]))
            x_arms[i] = xs[i]
        if change < tolerance_m:
            return xs, ys, thetas
    return np.empty(0), ys, thetas


@njit(cache=True)
def tip_force_for_displacement(moment, target_m, s, length, rigidity, shape_tolerance_m,
                               force_tolerance_m, iterations):
    """Beam.tip_force_for_displacement for one sample: the force [N, +y] at the tip that
    holds it at y = target_m, by the same secant steps from the same linear start; NaN
    where a shape or the secant does not converge."""
    last = s.size - 1
    compliance = length ** 3 / (3 * rigidity)
    force = (target_m - moment * length ** 2 / (2 * rigidity)) / compliance
    xs, ys, _ = tip_loaded_shape(moment, force, s, rigidity, shape_tolerance_m, iterations)
    if xs.size == 0:
        return math.nan
    error = ys[last] - target_m
    prev_force = force + 1e-3 * length / compliance
    xs, ys, _ = tip_loaded_shape(moment, prev_force, s, rigidity, shape_tolerance_m,
                                 iterations)
    if xs.size == 0:
        return math.nan
    prev_error = ys[last] - target_m
    for _ in range(iterations):
        if abs(error) < force_tolerance_m:
            return force
        step = force - prev_force
        slope = (error - prev_error) / step if step != 0.0 else math.nan
        if not (math.isfinite(slope) and abs(slope) > 0.1 * compliance):
            slope = compliance
        prev_force, prev_error = force, error
        force = force - error / slope
        xs, ys, _ = tip_loaded_shape(moment, force, s, rigidity, shape_tolerance_m,
                                     iterations)
        if xs.size == 0:
            return math.nan
        error = ys[last] - target_m
    return math.nan


def load_all() -> None:
    """Load every kernel's compiled code (from numba's cache, or compiled on a first
    install) by a call on tiny inputs of the model's types: the first call of each
    otherwise pays for it, in each worker process a fit starts (about half a second)."""
    one, ones = np.ones(1), np.ones(1, dtype=np.int64)
    electrode_section(np.full((7, 1), 0.5), np.ones((2, 1)), one, ones, ones * 0, 0.1,
                      np.zeros(2))
    coupling_response(-np.ones((2, 1)), np.ones((2, 1)), one, np.ones((2, 1)),
                      -np.ones((2, 1)), ones, ones * 0, 0.1, np.zeros(2))
    displacement_at_x(one * 1e-9, 1e-3, 3, 1.0, 1e-3)
    driver_run(one, np.ones(1, dtype=np.bool_), np.ones((2, 10)), np.ones(4), 1.0, 1.0, 1.0,
               0.1, 1e-9, 1)
    section_gains(np.ones(10), np.ones(4), one)
    second_order_filter(np.ones(3), np.ones(3), one)
    nodes = np.linspace(0.0, 0.01, 3)
    tip_force_for_displacement(1e-6, 1e-4, nodes, 0.01, 1e-6, 1e-13, 1e-12, 100)
