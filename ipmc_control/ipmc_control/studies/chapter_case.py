"""The chapter's closed-loop results as measurements of its rig, against a simulated rig (pure).

Nobody here recorded the chapter's rig, but the chapter reports what its loops scored: J of
eq. 2.15 for the IFT stair step at seven targets with the initial gains and with the tuned
ones (Table 2.3), and for the PID tuned at 1.5 mm and the gain schedule on a random stair
step and four sines (section 2.4.6). Each of these 24 experiments is replayed here on a
simulated rig, in-process (the same PID, references and SimulatedRig as the graph), and
compared as the ratio J simulated / J chapter:

- `chapter_runs()`: the 24 experiments, each with the chapter's J;
- `run_all(variant, ...)`: a rig variant's J for every one;
- `regimes(rows)`: where the variant departs (geometric-mean ratio per table, target size
  and gains), the "locate" step;
- `step_response(variant)`: its open-loop laser reading after 1 V and 3 V steps, noise
  off: the shape the J judge, side by side with the yardstick's;
- `fit_variant(...)`: a variant's free settings fitted to Table 2.3's 14 J (least squares
  on log ratios, Nelder-Mead in log coordinates within the bounds given); section 2.4.6's
  10 J are held out and only scored.

A variant is plant_sim settings laid over the document's plant_sim section, plus the
material's `transport_thickness_exponent` (model/parameters.py), electrode sheet
resistance `R_S_ohm_per_square` or Young's modulus `E_Pa`, varied here without writing a
material file. With `plant_model: first_order_delay` the strip is the yardstick of
ipmc_sim.devices.first_order instead (its `gain_m_per_v` and `time_constant_s`, and the rig's driver
limit, dead band, delay and laser); `fit_on: all` fits a variant to all 24 J (nothing held
out: what the plant can reach at best), `table_2_3` (the default) to Table 2.3's.
docs/chapter-case.md has the results.
"""
from dataclasses import dataclass, replace
import math
from typing import Dict, List, Optional, Tuple

import numpy as np
from scipy.optimize import minimize

from ipmc_common.checks import check_choice, check_range
from ipmc_common.parallel import Workers
from ipmc_common.parameter_files import section
from ipmc_sim.devices.first_order import (
    FIRST_ORDER_SETTINGS,
    PLANT_MODELS,
    first_order_rig_from_settings,
)
from ipmc_sim.model.augmented import load_model
from ipmc_sim.model.parameters import TRANSPORT_EXPONENT_RANGE
from ipmc_sim.rig import RIG_DEFAULTS, RIG_SETTINGS, rig_from_plant_section

from ..chapter import GS_VS_PID, TABLE_2_3
from ..closed_loop import run_loop
from ..cost import tracking_cost
from ..errors import ConfigError
from ..experiment_file import section_with_named_entries
from ..pid import Gains, Pid, PidConfig, config_from_parameters
from ..reference import Reference
from ..schedule import LogGainSchedule

SECTION = 'chapter_case'
# Material keys a variant may set (parameter-file key: field, accepted range).
MATERIAL_KEYS = {'transport_thickness_exponent': ('transport_thickness_exponent',
                                                  *TRANSPORT_EXPONENT_RANGE),
                 'R_S_ohm_per_square': ('sheet_resistance_ohm_per_square', 0.1, 1000.0),
                 'E_Pa': ('youngs_modulus_pa', 1e6, 1e11)}
FIT_ON = ('table_2_3', 'all')
WITHIN = 1.3                     # the goal: J within 30% of the chapter's
MICRO_M = 0.5e-3                 # targets up to here are micro (the chapter's word)
INITIAL = Gains(1000.0, 500.0, 0.0)                  # section 2.4.4
PID_1P5MM = Gains(*TABLE_2_3[1.5e-3][:3])            # section 2.4.6 compares this PID
# Section 2.4.6's references, as config/gs_vs_pid.yaml runs them (Fig. 2.24's levels are
# not printed; these have its micro targets at 30 s and 90 s).
STAIR_LEVELS_M = (1.5e-3, 2.5e-3, 3.0e-4, -1.0e-3, 3.0e-3, 1.0e-3, 2.0e-4, 2.0e-3)
SECTION_2_4_6 = {
    'random_stair_step': (Reference('levels', hold_s=15.0, levels_m=STAIR_LEVELS_M), 120.0),
    'sine_0p033Hz_500um': (Reference('sine', 5e-4, frequency_hz=0.033), 60.0),
    'sine_0p033Hz_3mm': (Reference('sine', 3e-3, frequency_hz=0.033), 60.0),
    'sine_0p1Hz_500um': (Reference('sine', 5e-4, frequency_hz=0.1), 60.0),
    'sine_0p1Hz_3mm': (Reference('sine', 3e-3, frequency_hz=0.1), 60.0),
}


@dataclass(frozen=True)
class ChapterRun:
    """One experiment the chapter reports a J for."""

    name: str                    # e.g. 'table_2_3 1.5 mm tuned', 'sine_0p1Hz_3mm GS'
    table: str                   # 'table_2_3' or 'section_2_4_6'
    reference: Reference
    duration_s: float
    gains: Optional[Gains]       # None: the chapter's gain schedule (eqs. 2.21-2.23)
    size_m: float                # target or amplitude [m] (the stair step: its largest)
    controller: str              # 'initial', 'tuned', 'PID' or 'GS'
    chapter_j: float             # [m^2]


def chapter_runs() -> List[ChapterRun]:
    runs = []
    for target, (kp, ki, kd, j_initial, j_final, _) in TABLE_2_3.items():
        ref = Reference('stairs', amplitude_m=target)
        for label, gains, j in (('initial', INITIAL, j_initial),
                                ('tuned', Gains(kp, ki, kd), j_final)):
            runs.append(ChapterRun(f'table_2_3 {target * 1e3:g} mm {label}', 'table_2_3', ref,
                                   60.0, gains, target, label, j))
    for name, (ref, duration) in SECTION_2_4_6.items():
        size = max(abs(v) for v in ref.levels_m) if ref.kind == 'levels' else ref.amplitude_m
        for label, gains in (('PID', PID_1P5MM), ('GS', None)):
            runs.append(ChapterRun(f'{name} {label}', 'section_2_4_6', ref, duration, gains,
                                   size, label, GS_VS_PID[name][label.lower()]))
    return runs


@dataclass(frozen=True)
class Variant:
    """A rig to compare: plant_sim settings and material changes (by MaterialParameters
    field); `free` maps the settings to fit (config keys) to their (low, high) bounds
    (empty: nothing to fit)."""

    name: str
    plant: dict
    material: dict
    free: Dict[str, Tuple[float, float]]
    plant_model: str = 'ipmc'          # or 'first_order_delay' (ipmc_sim.devices.first_order)
    fit_on: str = 'table_2_3'          # the J the free settings are fitted to, or 'all'

    def with_values(self, values: Dict[str, float]) -> 'Variant':
        plant, material = dict(self.plant), dict(self.material)
        for key, value in values.items():
            _place(key, value, plant, material)
        return replace(self, plant=plant, material=material, free={})


def _place(key: str, value, plant: dict, material: dict):
    """A variant's value where it acts: on the material (by field) or the plant_sim settings."""
    if key in MATERIAL_KEYS:
        material[MATERIAL_KEYS[key][0]] = value
    else:
        plant[key] = value


@dataclass(frozen=True)
class CasePlan:
    variants: List[Variant]
    controller: PidConfig
    max_evaluations: int


def load_case(document) -> CasePlan:
    """The plan of a chapter_case file: every variant's rig is built once here, so a bad
    setting stops before any run. A variant value [low, high] is fitted in those bounds."""
    params, names = section_with_named_entries(
        document, SECTION, 'variants', {'max_evaluations'}, 'plant_sim settings')
    base = dict(section(document, 'plant_sim'))
    variants = []
    for name in names:
        entry = params.get(name) or {}
        if not isinstance(entry, dict):
            raise ConfigError(f"'{name}' must be a mapping of plant_sim settings")
        entry = dict(entry)
        plant_model = check_choice(f'{name}.plant_model', entry.pop('plant_model', 'ipmc'),
                                   PLANT_MODELS)
        fit_on = check_choice(f'{name}.fit_on', entry.pop('fit_on', 'table_2_3'), FIT_ON)
        own = FIRST_ORDER_SETTINGS if plant_model == 'first_order_delay' else MATERIAL_KEYS
        plant, material, free = dict(base), {}, {}
        for key, value in entry.items():
            if key not in RIG_SETTINGS and key not in own:
                raise ConfigError(f"'{name}.{key}' is neither a plant_sim setting nor one of "
                                  f'{sorted(own)} (plant_model {plant_model})')
            if isinstance(value, list):
                free[key] = low, high = _bounds(f'{name}.{key}', value)
                value = math.sqrt(low * high) if low > 0 else 0.5 * (low + high)
            for v in free.get(key, (value,)):      # both bounds: a fit reaches them
                if key in MATERIAL_KEYS:
                    check_range(f'{name}.{key}', v, *MATERIAL_KEYS[key][1:], '')
                else:
                    (own.get(key) or RIG_SETTINGS[key]).check(f'{name}.{key}', v)
            _place(key, value, plant, material)
        variant = Variant(name, plant, material, free, plant_model, fit_on)
        try:
            build_rig(variant)
        except ConfigError as err:
            raise ConfigError(f"variant '{name}': {err}") from err
        variants.append(variant)
    evaluations = int(check_range('max_evaluations', params.get('max_evaluations', 60),
                                  1, 1000, 'evaluations'))
    return CasePlan(variants, config_from_parameters(section(document, 'controller')),
                    evaluations)


def _bounds(where: str, value) -> Tuple[float, float]:
    if len(value) != 2 or not all(isinstance(v, (int, float)) for v in value) \
            or not value[0] < value[1]:
        raise ConfigError(f"'{where}' must be a number or [low, high] with low < high, got "
                          f'{value!r}')
    return float(value[0]), float(value[1])


def build_rig(variant: Variant):
    """The SimulatedRig of a variant (its material changes applied to the parameter file's
    material), or its first-order rig (ipmc_sim.devices.first_order)."""
    if variant.plant_model == 'first_order_delay':
        return first_order_rig_from_settings(variant.plant)
    params = None
    if variant.material:
        file = variant.plant.get('parameters_file', RIG_DEFAULTS['parameters_file'])
        params = replace(load_model(file)[0], **variant.material)
    return rig_from_plant_section(variant.plant, params)


def run_one(job) -> float:
    """J of one chapter experiment on a variant's rig, from rest."""
    variant, run, config = job
    rig = build_rig(variant)
    samples = int(round(run.duration_s / config.period_s))
    reference = run.reference.sample(samples, config.period_s)
    schedule = LogGainSchedule() if run.gains is None else None
    pid = Pid(run.gains or schedule.gains(reference[0]), config)
    record = run_loop(rig, pid, reference, schedule)
    return tracking_cost(record.reference_m - record.measurement_m)


def run_all(variant: Variant, config: PidConfig, pool=None, runs=None) -> List[dict]:
    """One row per chapter experiment (or per one of `runs`): its fields, the simulated J
    and the ratio."""
    runs = chapter_runs() if runs is None else runs
    jobs = [(variant, run, config) for run in runs]
    costs = list(pool.map(run_one, jobs)) if pool else [run_one(j) for j in jobs]
    return [{'name': r.name, 'table': r.table, 'controller': r.controller,
             'size_m': r.size_m, 'chapter_j': r.chapter_j, 'simulated_j': j,
             'ratio': j / r.chapter_j} for r, j in zip(runs, costs)]


def log_rms(rows, table: Optional[str] = None) -> float:
    """Root mean square of ln(J simulated / J chapter) over the rows (of one table)."""
    x = [math.log(r['ratio']) for r in rows if table in (None, r['table'])]
    return float(np.sqrt(np.mean(np.square(x))))


def summary(rows) -> dict:
    return {'within_30_percent': sum(1 / WITHIN <= r['ratio'] <= WITHIN for r in rows),
            'runs': len(rows), 'log_rms_table_2_3': log_rms(rows, 'table_2_3'),
            'log_rms_section_2_4_6': log_rms(rows, 'section_2_4_6'),
            'worst_ratio': max((r['ratio'] for r in rows), key=lambda x: abs(math.log(x)))}


def regimes(rows) -> List[dict]:
    """Geometric-mean ratio per table, size (micro up to 0.5 mm, macro above) and controller:
    where the rig departs and in which direction."""
    groups = {}
    for r in rows:
        size = 'micro' if r['size_m'] <= MICRO_M * (1 + 1e-9) else 'macro'
        groups.setdefault((r['table'], size, r['controller']), []).append(r['ratio'])
    return [{'table': t, 'size': s, 'controller': c, 'runs': len(v),
             'geometric_mean_ratio': float(np.exp(np.mean(np.log(v))))}
            for (t, s, c), v in groups.items()]


STEP_VOLTAGES_V = (1.0, 3.0)
STEP_TIMES_S = (0.5, 1.0, 2.0, 3.0, 5.0, 10.0)


def step_response(variant: Variant) -> Dict[str, List[float]]:
    """The variant's laser reading [m] at STEP_TIMES_S after a step of each of
    STEP_VOLTAGES_V from rest, open loop, with the laser's noise off (NaN: off its range),
    at the rig's own sample rate. Keys: '1 V', '3 V'. A fresh rig per step: a reset one
    keeps its operating time (a drying strip would have dried)."""
    out = {}
    for volts in STEP_VOLTAGES_V:
        rig = build_rig(variant.with_values({'laser_noise_m': 0.0}))
        period = rig.sample_period_s
        readings = [rig.advance((volts,)).displacement_m
                    for _ in range(int(round(max(STEP_TIMES_S) / period)))]
        out[f'{volts:g} V'] = [float(readings[int(round(t / period)) - 1])
                               for t in STEP_TIMES_S]
    return out


def fit_variant(variant: Variant, config: PidConfig, max_evaluations: int, pool=None,
                on_step=None, runs=None) -> Tuple[Variant, dict]:
    """Fit a variant's free settings to Table 2.3 (or to the table_2_3 ones of `runs`; to
    all of them with fit_on 'all') by least squares on ln ratios, each setting kept in its
    bounds by a logistic map (in log for positive bounds); returns the fitted variant and
    the fit's record."""
    runs = [r for r in (chapter_runs() if runs is None else runs)
            if variant.fit_on == 'all' or r.table == 'table_2_3']
    names = sorted(variant.free)
    logs = [variant.free[n][0] > 0 for n in names]

    def to_values(x):
        values = {}
        for name, z, log in zip(names, x, logs):
            low, high = variant.free[name]
            u = 1.0 / (1.0 + math.exp(-z))              # (0, 1), smooth at the bounds
            values[name] = (math.exp(math.log(low) + u * math.log(high / low)) if log
                            else low + u * (high - low))
        return values

    evaluations = []

    def loss(x):
        values = to_values(x)
        value = log_rms(run_all(variant.with_values(values), config, pool, runs))
        evaluations.append((values, value))
        if on_step:
            on_step(values, value)
        return value

    result = minimize(loss, np.zeros(len(names)), method='Nelder-Mead',
                      options={'maxfev': max_evaluations, 'xatol': 0.02, 'fatol': 1e-3,
                               'initial_simplex': _simplex(len(names))})
    best = min(evaluations, key=lambda e: e[1])
    return variant.with_values(best[0]), {'fitted': best[0], 'fit_on': variant.fit_on,
                                          'log_rms_fitted': best[1],
                                          'evaluations': len(evaluations),
                                          'converged': bool(result.success)}


def _simplex(n):
    # Steps of 1.5 in the logistic coordinate: the first simplex spans most of each range.
    return np.vstack([np.zeros(n)] + [1.5 * np.eye(n)[i] for i in range(n)])


def run_case(plan: CasePlan, jobs: int = 2, on_step=None) -> dict:
    """Every variant (fitted first where it has free settings): rows, summary, regimes."""
    results = {}
    with Workers(jobs) as pool:
        for variant in plan.variants:
            fit = None
            if variant.free:
                variant, fit = fit_variant(
                    variant, plan.controller, plan.max_evaluations, pool,
                    (lambda v, j, name=variant.name: on_step(name, v, j)) if on_step else None)
            rows = run_all(variant, plan.controller, pool)
            results[variant.name] = {'fit': fit, 'material': variant.material,
                                     'settings': dict(variant.plant),
                                     'rows': rows, 'summary': summary(rows),
                                     'regimes': regimes(rows),
                                     'step_response_m': step_response(variant)}
    return results


def case_markdown(results) -> str:
    names = list(results)
    first, last = names[0], names[-1]
    lines = ['# The chapter\'s rig against the simulated rig', '',
             'J of eq. 2.15 [m^2]; ratio = simulated / chapter; goal: 0.77-1.3 (within 30%).',
             '', '| variant | within 30% | ln-ratio rms, Table 2.3 (fitted on) | '
             'ln-ratio rms, section 2.4.6 (held out) | worst ratio | fitted |',
             '|---|---|---|---|---|---|']
    for name, res in results.items():
        s, fit = res['summary'], res['fit']
        fitted = ', '.join(f'{k} = {v:.4g}' for k, v in fit['fitted'].items()) if fit else '-'
        if fit and fit['fit_on'] == 'all':
            fitted = f'on all 24 (nothing held out): {fitted}'
        lines.append(f"| {name} | {s['within_30_percent']}/{s['runs']} | "
                     f"{s['log_rms_table_2_3']:.3f} | {s['log_rms_section_2_4_6']:.3f} | "
                     f"{s['worst_ratio']:.3g} | {fitted} |")
    lines += ['', f'## Per experiment: {first} (before) and {last} (after)', '',
              '| experiment | chapter J | J before | ratio | J after | ratio |',
              '|---|---|---|---|---|---|']
    for a, b in zip(results[first]['rows'], results[last]['rows']):
        lines.append(f"| {a['name']} | {a['chapter_j']:.3g} | {a['simulated_j']:.3g} | "
                     f"{a['ratio']:.2f} | {b['simulated_j']:.3g} | {b['ratio']:.2f} |")
    lines += ['', '## Open loop: the laser reading after a voltage step from rest [mm]', '',
              'Noise off; "-": off the laser\'s range. A rig the J accept and a rig they '
              'reject differ here in shape: how far in the first second, whether it settles.',
              '', '| variant | step | ' + ' | '.join(f'{t:g} s' for t in STEP_TIMES_S) + ' |',
              '|' + '---|' * (2 + len(STEP_TIMES_S))]
    for name, res in results.items():
        for step, ys in res['step_response_m'].items():
            cells = ['-' if not math.isfinite(y) else f'{y * 1e3:.2f}' for y in ys]
            lines.append(f'| {name} | {step} | ' + ' | '.join(cells) + ' |')
    lines += ['', '## Where they depart: geometric-mean ratio per regime', '',
              '| table | size | controller | runs | ' + ' | '.join(names) + ' |',
              '|' + '---|' * (4 + len(names))]
    for k, g in enumerate(results[first]['regimes']):
        cells = [f"{results[n]['regimes'][k]['geometric_mean_ratio']:.2f}" for n in names]
        lines.append(f"| {g['table']} | {g['size']} | {g['controller']} | {g['runs']} | "
                     + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'
