"""The case list, deterministic from a seed: every library effect at two severities on the
lab's usual protocol, the confounding protocols on the effects each makes hard to tell
apart, `none` over protocols and strips, and effects beyond the library.

A case is built from (seed, index) alone: its strip, sample rate, noise, session and the
effect's parameters, sized from a quick nominal probe of that strip so that `mild` is small
but above the noise somewhere and `strong` is plain.
"""
from dataclasses import dataclass
import math
from typing import List

import numpy as np

from .effects import CoreHooks, Faradaic, Hydration
from .protocols import gap_for, session_plans
from .session import Noise, Session
from .strips import draw_strip, probe

LIBRARY = ('dehydration_drift', 'direction_asymmetry', 'electrode_resistance_strain',
           'electrolysis_current', 'beam_inertia', 'sensor_delay', 'driver_current_limit',
           'driver_dead_band')
BEYOND = ('laser_zero_creep', 'laser_mount_play', 'joule_heating', 'stress_relaxation',
          'clamp_leakage')
REALISATIONS = {
    'dehydration_drift': ('linear', 'exponential', 'saturating'),
    'direction_asymmetry': ('cathode_gain', 'swelling_side', 'interface_area'),
    'electrode_resistance_strain': ('strain_linear', 'curvature_power', 'strain_exponential',
                                    'curvature_linear', 'strain_power',
                                    'curvature_exponential'),
    'electrolysis_current': ('linear', 'tafel', 'tafel_series'),
    'beam_inertia': ('single', 'two', 'drag'),
    'sensor_delay': ('transport', 'lag', 'average'),
    'driver_current_limit': ('hard', 'resistance', 'hard_resistance'),
    'driver_dead_band': ('hard', 'tanh', 'diode'),
}
# Which effects each protocol makes hard to tell apart (our judgement, README.md):
CONFOUNDED = (
    # voltage and operating time rise together: drift, cracking, electrolysis, a limited
    # driver and a dead band all change the response with the level and the hour
    ('ascending_only', 'dehydration_drift', 'strong'),
    ('ascending_only', 'electrode_resistance_strain', 'mild'),
    ('ascending_only', 'electrolysis_current', 'mild'),
    ('ascending_only', 'driver_current_limit', 'strong'),
    ('ascending_only', 'driver_dead_band', 'mild'),
    # the negative step last: a weaker direction or a strip that has dried by then
    ('late_negative', 'direction_asymmetry', 'mild'),
    ('late_negative', 'direction_asymmetry', 'strong'),
    ('late_negative', 'dehydration_drift', 'mild'),
    # no force channel to time the coupling against: a laser lag, a mode and cracking
    # have only the displacement (and the current) to show in
    ('no_blocked', 'sensor_delay', 'mild'),
    ('no_blocked', 'sensor_delay', 'strong'),
    ('no_blocked', 'beam_inertia', 'mild'),
    ('no_blocked', 'beam_inertia', 'strong'),
    ('no_blocked', 'electrode_resistance_strain', 'strong'),
    # a long session: slow drift grows, repeats at the same level compare across the hour
    ('long_session', 'dehydration_drift', 'mild'),
    ('long_session', 'direction_asymmetry', 'mild'),
    # handed over out of order: anything that depends on when a recording was made
    ('out_of_order', 'dehydration_drift', 'strong'),
    ('out_of_order', 'electrode_resistance_strain', 'mild'),
    ('out_of_order', 'direction_asymmetry', 'strong'),
)
NONE_PROTOCOLS = ('lab_usual', 'lab_usual', 'ascending_only', 'late_negative', 'no_blocked',
                  'long_session', 'out_of_order')
BEYOND_CASES = (('lab_usual', 'laser_zero_creep'), ('long_session', 'laser_zero_creep'),
                ('lab_usual', 'laser_mount_play'), ('lab_usual', 'joule_heating'),
                ('lab_usual', 'stress_relaxation'), ('lab_usual', 'clamp_leakage'))
RATES_HZ = (50.0, 100.0, 200.0, 250.0, 500.0, 1000.0)
RATE_WEIGHTS = (0.25, 0.25, 0.15, 0.1, 0.1, 0.15)
# Effects that build up over a hold (strain, drying, steady currents) are recorded at up to
# 250 Hz: at 1 kHz a recording of a few thousand samples holds a step for a second or two.
SLOW_RATES_HZ = (50.0, 100.0, 200.0, 250.0)
SLOW_WEIGHTS = (0.3, 0.35, 0.2, 0.15)
FAST_OK = ('none', 'sensor_delay', 'beam_inertia', 'driver_current_limit', 'driver_dead_band',
           'laser_mount_play')
DEFAULT_SEED = 20270301


@dataclass(frozen=True)
class CaseSpec:
    index: int
    name: str
    effect: str           # the effect put in (a library name, 'none', or beyond's)
    severity: str         # mild | strong | n/a
    protocol: str
    realisation: str

    @property
    def truth(self) -> str:
        """What a right verdict names."""
        return 'unexplained' if self.effect in BEYOND else self.effect


@dataclass
class Case:
    spec: CaseSpec
    seed: int
    session: Session
    order: List[str]
    v_max: float
    notes: dict


def case_specs() -> List[CaseSpec]:
    rows = [('lab_usual', e, s) for e in LIBRARY for s in ('mild', 'strong')]
    rows += list(CONFOUNDED)
    rows += [(p, 'none', 'n/a') for p in NONE_PROTOCOLS]
    rows += [(p, e, 'n/a') for p, e in BEYOND_CASES]
    used = {e: 0 for e in REALISATIONS}
    specs = []
    for i, (protocol, effect, severity) in enumerate(rows):
        if effect in REALISATIONS:
            forms = REALISATIONS[effect]
            realisation = forms[used[effect] % len(forms)]
            used[effect] += 1
        else:
            realisation = effect if effect in BEYOND else 'nominal'
        tail = effect if severity == 'n/a' else f'{effect}_{severity}'
        specs.append(CaseSpec(i, f'{i + 1:02d}_{protocol}_{tail}', effect, severity, protocol,
                              realisation))
    return specs


def spec_named(name: str) -> CaseSpec:
    for s in case_specs():
        if s.name == name or s.name.startswith(name + '_') or f'{s.index + 1:02d}' == name:
            return s
    raise KeyError(f'no case {name!r}')


# ------------------------------------------------------------------ building a case

def _u(rng, low, high):
    return float(rng.uniform(low, high))


def _rate_for(spec: CaseSpec, rng, f1_hz: float) -> float:
    if spec.effect == 'beam_inertia':
        fast = [r for r in (100.0, 200.0, 250.0, 500.0) if r >= 20.0 * f1_hz]
        return float(rng.choice(fast or [500.0]))
    if spec.effect == 'sensor_delay':   # a few samples at 50 Hz, or at 1 kHz
        return 50.0 if spec.index % 2 == 0 else 1000.0
    if spec.effect in FAST_OK:
        return float(rng.choice(RATES_HZ, p=RATE_WEIGHTS))
    return float(rng.choice(SLOW_RATES_HZ, p=SLOW_WEIGHTS))


def build_case(spec: CaseSpec, seed: int = DEFAULT_SEED) -> Case:
    rng = np.random.default_rng([seed, spec.index])
    medium = 'air' if spec.effect == 'dehydration_drift' else 'water'
    v_range = (2.4, 3.0) if spec.effect == 'electrolysis_current' else (1.5, 3.0)
    band = accept = None
    drawn = {}        # what was drawn with the strip and sizes the effect
    laser_std = _u(rng, 1e-6, 5e-6)
    if spec.effect == 'beam_inertia':
        # a lab that looks for ringing uses a quiet laser; the strip must ring visibly: the
        # jump of the reading's speed at a switch over omega is the ringing's amplitude
        laser_std = _u(rng, 1e-6, 2.5e-6)
        band, above = ((4.0, 15.0), 6.0) if spec.severity == 'mild' else ((1.0, 5.0), 25.0)

        def accept(strip, p):
            return p.peak_rate_m_per_s / strip.first_mode_rad_per_s() >= above * laser_std
    if spec.effect == 'sensor_delay':
        # the delay as a lab meets it (a few samples at 50 Hz, tens at 1 kHz), on a strip
        # that moves fast enough after a switch for the mild one to show
        laser_std = _u(rng, 1e-6, 2.5e-6)
        rate = 50.0 if spec.index % 2 == 0 else 1000.0
        if spec.severity == 'mild':
            delay_s = (_u(rng, 2.0, 3.0) if rate == 50.0 else _u(rng, 10.0, 20.0)) / rate
        else:
            delay_s = (_u(rng, 6.0, 10.0) if rate == 50.0 else _u(rng, 50.0, 100.0)) / rate
        drawn['delay_s'] = delay_s

        shift = 8.0 if spec.severity == 'mild' else 20.0     # noise widths, at a switch

        def accept(strip, p):
            return p.peak_rate_m_per_s * min(delay_s, 0.1) >= shift * laser_std
    strip, v_max, nominal, slowest = draw_strip(rng, medium, v_range, band, accept,
                                                thin=spec.effect == 'sensor_delay')
    rate = _rate_for(spec, rng, strip.first_mode_rad_per_s() / (2 * math.pi))
    log_voltage = spec.effect != 'driver_current_limit' and bool(rng.uniform() < 0.5)
    sampled = 'before_switch' if rng.uniform() < 0.25 else 'after_switch'
    plans, order = session_plans(spec.protocol, rng, rate, v_max, gap_for(slowest),
                                 log_voltage, sampled)
    noise = Noise(laser_std_m=laser_std,
                  laser_resolution_m=float(rng.choice([0.0, 0.5e-6, 1e-6])),
                  current_std_a=max(5e-5, _u(rng, 0.001, 0.003) * nominal.peak_current_a),
                  current_resolution_a=1e-5,
                  # a load cell of a range for this strip: 0.3-1 % of its force
                  force_std_n=max(5e-6, _u(rng, 0.003, 0.01) * nominal.peak_force_n),
                  force_resolution_n=1e-6)
    wall_s = sum(p.duration_s for p in plans) + sum(p.gap_before_s for p in plans[1:])
    # the effects are sized on the session's own steps (as long as it holds them)
    on_s = max(1.0, plans[0].segments[1][1]) if plans[0].segments else 10.0
    nominal = probe(strip, v_max, seconds=on_s)
    low = probe(strip, round(v_max / 3.0, 3), seconds=on_s)
    params, notes = _effect_parameters(spec, rng, strip, v_max, nominal, low, noise, wall_s,
                                       drawn)
    effect = {'effect': spec.effect, 'realisation': spec.realisation, 'parameters': params}
    day = int(rng.integers(1, 28))
    started = f'2027-03-{day:02d}T{int(rng.integers(8, 17)):02d}:{int(rng.integers(0, 60)):02d}:00Z'
    notes.update(first_mode_hz=strip.first_mode_rad_per_s() / (2 * math.pi),
                 slowest_time_constant_s=slowest, session_wall_s=wall_s,
                 nominal_peak_current_a=nominal.peak_current_a,
                 nominal_peak_reading_m=nominal.peak_reading_m)
    session = Session(strip, effect, noise, plans, started, seed=seed * 1000 + spec.index)
    return Case(spec, seed, session, order, v_max, notes)


def _effect_parameters(spec, rng, strip, v_max, nominal, low, noise, wall_s, drawn):
    """(parameters of the effect's hooks, notes on how they were sized)."""
    e, r, mild = spec.effect, spec.realisation, spec.severity == 'mild'
    if e == 'none':
        return {}, {}
    if e == 'dehydration_drift':
        return _dehydration(rng, strip, v_max, nominal, r, mild, wall_s)
    if e == 'direction_asymmetry':
        delta = _u(rng, 0.06, 0.10) if mild else _u(rng, 0.3, 0.45)
        p = {'form': r, 'delta': delta, 'weak_sign': float(rng.choice([-1.0, 1.0]))}
        if r == 'interface_area':
            p['delta_cap'] = delta * _u(rng, 0.5, 1.0)
        return p, {}
    if e == 'electrode_resistance_strain':
        return _cracking(rng, strip, nominal, r, mild)
    if e == 'electrolysis_current':
        return _electrolysis(rng, strip, v_max, nominal, r, mild)
    if e == 'beam_inertia':
        p = {'form': r, 'omega_rad_per_s': strip.first_mode_rad_per_s(),
             'zeta': _u(rng, 0.12, 0.2) if mild else _u(rng, 0.03, 0.07)}
        if r == 'drag':
            p['drag'] = _u(rng, 0.5, 2.0)
        return p, {}
    if e == 'sensor_delay':       # the delay was drawn with the strip (build_case)
        rate = 50.0 if spec.index % 2 == 0 else 1000.0
        d = drawn['delay_s']
        key = {'transport': 'delay_s', 'lag': 'lag_s', 'average': 'average_s'}[r]
        # an averaging window of T delays by T / 2
        return {key: d * (2.0 if r == 'average' else 1.0)}, {'delay_samples': d * rate}
    if e == 'driver_current_limit':
        i_pk, g = nominal.peak_current_a, nominal.peak_current_a / v_max
        frac = _u(rng, 0.6, 0.75) if mild else _u(rng, 0.2, 0.35)
        sag = _u(rng, 0.08, 0.12) if mild else _u(rng, 0.35, 0.5)
        if r == 'hard':
            return {'form': r, 'limit_a': frac * i_pk}, {}
        if r == 'resistance':
            return {'form': r, 'output_ohm': sag / ((1 - sag) * g)}, {'sag_at_switch': sag}
        return ({'form': r, 'limit_a': min(1.0, frac * 1.15) * i_pk,
                 'output_ohm': 0.5 * sag / ((1 - 0.5 * sag) * g)}, {})
    if e == 'driver_dead_band':
        if r != 'diode':
            return {'form': r, 'width_v': _u(rng, 0.1, 0.2) if mild else _u(rng, 0.4, 0.6)}, {}
        # a diode's drop grows with the log of the current: its width is given at the
        # geometric mean of the lowest step's peak and steady currents
        ref = math.sqrt(max(low.end_current_a, 1e-6) * low.peak_current_a)
        return {'form': r, 'width_v': _u(rng, 0.1, 0.15) if mild else _u(rng, 0.35, 0.5),
                'diode_n_v': _u(rng, 0.03, 0.05) if mild else _u(rng, 0.04, 0.07),
                'reference_a': ref}, {}
    return _beyond(rng, spec, strip, v_max, nominal, low, noise)


def _dehydration(rng, strip, v_max, nominal, form, mild, wall_s):
    """Exponents drawn, then the water left at the session's end found so that a step at
    the top voltage then bends `loss` less (bisection on probes at a held h)."""
    loss = _u(rng, 0.12, 0.18) if mild else _u(rng, 0.40, 0.55)
    exps = {'exp_cond': _u(rng, 1.0, 2.0), 'exp_cap': _u(rng, 0.3, 0.8),
            'exp_gain': _u(rng, 0.8, 1.5), 'exp_stiff': _u(rng, 0.3, 0.8)}
    lo, hi = 0.02, 1.0
    for _ in range(18):
        h = 0.5 * (lo + hi)
        held = CoreHooks(hydration=Hydration('constant', floor=h, **exps))
        ratio = (probe(strip, v_max, held, nominal.seconds).peak_curvature_per_m
                 / nominal.peak_curvature_per_m)
        lo, hi = (h, hi) if ratio < 1.0 - loss else (lo, h)
    h_end = 0.5 * (lo + hi)
    p = {'form': form, **exps}
    if form == 'linear':
        p['rate_per_s'] = (1.0 - h_end) / wall_s
    elif form == 'exponential':
        p['tau_s'] = -wall_s / math.log(h_end)
    else:     # saturating: mostly dried to the floor by the end (tau a third of the session)
        p['tau_s'] = wall_s / 3.0
        p['floor'] = (h_end - math.exp(-3.0)) / (1.0 - math.exp(-3.0))
    return p, {'actuation_loss_at_end': loss, 'water_left_at_end': h_end}


def _cracking(rng, strip, nominal, realisation, mild):
    measure, law = realisation.split('_')
    target = _u(rng, 1.3, 1.5) if mild else _u(rng, 3.0, 5.0)    # R_e / R_e0 at the peak
    faces = str(rng.choice(['tension', 'both']))
    ref = 0.005 if measure == 'strain' else 10.0        # 0.5 % strain, or 10 1/m
    scale = strip.thickness_m / 2.0 if measure == 'strain' else 1.0
    x = nominal.peak_curvature_per_m * scale / ref
    f = 2.0 * target - 1.0 if faces == 'tension' else target       # the tension face's r
    p = {'measure': measure, 'law': law, 'reference': ref, 'faces': faces}
    if law == 'linear':
        p['coefficient'] = (f - 1.0) / x
    elif law == 'power':
        p['power'] = _u(rng, 1.5, 3.0)
        p['coefficient'] = (f - 1.0) / x ** p['power']
    else:
        p['coefficient'] = math.log(f) / x
    return p, {'resistance_ratio_at_nominal_peak': target}


def _faradaic_at(strip, v_max, p, seconds) -> float:
    hooks = CoreHooks(faradaic=Faradaic(**p))
    return probe(strip, v_max, hooks, seconds).end_current_a


def _electrolysis(rng, strip, v_max, nominal, form, mild):
    """Onset and slope drawn, the coefficient found so that at the end of a step at the top
    voltage the Faradaic current is `share` of the strip's own (secant on its log)."""
    share = _u(rng, 0.15, 0.3) if mild else _u(rng, 1.0, 2.0)
    target = share * nominal.end_current_a
    p = {'form': form, 'onset_v': _u(rng, 1.23, 1.6)}
    if form != 'linear':
        p['slope_v'] = _u(rng, 0.08, 0.2)
    area = strip.length_total_m * strip.width_m
    over = v_max - p['onset_v']
    if form == 'tafel_series':      # a third to a half of the overpotential lost in series
        p['series_ohm_m2'] = _u(rng, 0.3, 0.5) * over / (target / area)
    coef = target / area / (over if form == 'linear' else math.expm1(over / p['slope_v']))
    log_c = [math.log(coef)]
    err = []
    for _ in range(8):
        p['coefficient'] = math.exp(log_c[-1])
        got = _faradaic_at(strip, v_max, p, nominal.seconds) - nominal.end_current_a
        err.append(math.log(max(got, 1e-12) / target))
        if abs(err[-1]) < 0.02:
            break
        if len(err) == 1:
            log_c.append(log_c[-1] - err[-1])
        else:
            slope = (err[-1] - err[-2]) / (log_c[-1] - log_c[-2])
            log_c.append(log_c[-1] - err[-1] / (slope if abs(slope) > 0.05 else 1.0))
    p['coefficient'] = math.exp(log_c[len(err) - 1])
    return p, {'faradaic_share_at_top': share}


def _beyond(rng, spec, strip, v_max, nominal, low, noise):
    e = spec.effect
    if e == 'laser_zero_creep':
        return {'kind': e, 'creep_amplitude_m': float(rng.choice([-1, 1])) * _u(rng, 25e-6, 60e-6),
                'creep_tau_s': _u(rng, 400.0, 1200.0),
                'creep_rate_m_per_s': _u(rng, -1.5e-6, 1.5e-6) / 60.0}, {}
    if e == 'laser_mount_play':
        return {'kind': e, 'play_m': max(_u(rng, 8e-6, 20e-6),
                                         _u(rng, 6.0, 10.0) * noise.laser_std_m)}, {}
    if e == 'joule_heating':
        power = v_max * nominal.end_current_a
        rise = _u(rng, 8.0, 15.0)
        r_th = rise / power
        return {'kind': e, 'r_th_k_per_w': r_th, 'c_th_j_per_k': _u(rng, 5.0, 15.0) / r_th,
                'alpha_per_k': _u(rng, 0.02, 0.03)}, {'steady_rise_k_at_top': rise}
    if e == 'stress_relaxation':
        return {'kind': e, 'fraction': _u(rng, 0.2, 0.35), 'tau_s': _u(rng, 3.0, 10.0)}, {}
    if e == 'clamp_leakage':
        v1 = low.voltage_v
        leak = _u(rng, 2.0, 4.0) * low.end_current_a
        return {'kind': e, 'leak_ohm': v1 / leak}, {'leak_over_strip_at_lowest': leak /
                                                     low.end_current_a}
    raise ValueError(f'unknown effect {e!r}')
