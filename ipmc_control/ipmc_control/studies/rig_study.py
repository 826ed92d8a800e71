"""Which features of the rig make IFT tune as it did on the chapter's rig (pure, offline).

For every variant of a `rig_study:` section (plant_sim settings laid over the document's
plant_sim section: beam mode, laser delay and filter, noise, sample rate...; with
`plant_model: first_order_delay`, the chapter case's yardstick strip instead of the IPMC,
ipmc_sim.devices.first_order) the IFT
session of the `tune:` section runs in-process (the same Tuner and SimulatedRig the graph
runs, so the results equal a graph sweep with the same seed) at every target, and the
chapter's trends are checked on the tuned gains:
  kp_falls      Kp falls with the target (fitted a < 0; Table 2.3: a = -840 V/m);
  kp_range      Kp between 500 and 5000 V/m over 0.3-3 mm (chapter: 980-3093);
  ki_falls      Ki falls with the target (chapter: a = -808);
  kd_hundreds   Kd between 100 and 1000 V s/m at every target >= 0.3 mm (chapter: 273-708);
  improves      J improves by 30-70% at every target >= 0.3 mm (chapter: 39-65%);
  low_snr       Kp at 0.1 and 0.2 mm no higher than at 0.3 mm (chapter: kept low there).
"""
from dataclasses import dataclass, replace
from typing import Callable, Dict, List

from ipmc_common.checks import check_choice, check_range
from ipmc_common.parallel import Workers
from ipmc_common.parameter_files import section
from ipmc_sim.devices.first_order import (
    FIRST_ORDER_SETTINGS,
    PLANT_MODELS,
    first_order_rig_from_settings,
)
from ipmc_sim.rig import PLANT_NODE_SETTINGS, RIG_SETTINGS, rig_from_plant_section

from ..closed_loop import loop_runner
from ..errors import ConfigError
from ..experiment_file import section_with_named_entries
from ..pid import Gains, PidConfig, config_from_parameters
from ..schedule import fit_log_schedule
from ..tuning import Tuner, TuningSettings, TuningStopped
from ..tuning_file import load_tune

SECTION = 'rig_study'
TREND_NAMES = ('kp_falls', 'kp_range', 'ki_falls', 'kd_hundreds', 'improves', 'low_snr')
MAIN_TARGET_M = 3e-4          # the chapter's trends hold from here up


@dataclass(frozen=True)
class StudyPlan:
    variants: Dict[str, dict]          # name -> full plant_sim settings
    overrides: Dict[str, dict]         # name -> what the variant changes
    targets_m: List[float]
    controller: PidConfig
    tuning: TuningSettings


def load_study(document) -> StudyPlan:
    """The plan of a study file; every variant's rig is built once, so a bad setting stops
    here, before any tuning."""
    params, names = section_with_named_entries(document, SECTION, 'variants', {'targets_m'},
                                               'plant_sim settings')
    targets = [check_range(f'targets_m[{i}]', t, 0.0, 0.05, 'm', low_open=True)
               for i, t in enumerate(params.get('targets_m', []))]
    if not targets:
        raise ConfigError("'targets_m' must list at least one target [m]")
    plant = dict(section(document, 'plant_sim'))
    variants, overrides = {}, {}
    for name in names:
        changes = params.get(name) or {}
        if not isinstance(changes, dict):
            raise ConfigError(f"'{name}' must be a mapping of plant_sim settings")
        variants[name] = {**plant, **changes}
        overrides[name] = {k: v for k, v in changes.items() if plant.get(k) != v}
        try:
            study_rig(variants[name])
        except ConfigError as err:
            raise ConfigError(f"variant '{name}': {err}") from err
    return StudyPlan(variants, overrides, targets,
                     config_from_parameters(section(document, 'controller')),
                     load_tune(document).settings)




def study_rig(settings: dict):
    """The rig of a variant's settings: the SimulatedRig, or with `plant_model:
    first_order_delay` the yardstick (its own keys and the rig's it shares)."""
    settings = dict(settings)
    model = check_choice('plant_model', settings.pop('plant_model', 'ipmc'), PLANT_MODELS)
    if model == 'ipmc':
        return rig_from_plant_section(settings)
    unknown = sorted(set(settings) - set(RIG_SETTINGS) - set(FIRST_ORDER_SETTINGS)
                     - set(PLANT_NODE_SETTINGS))
    if unknown:
        raise ConfigError(f"unknown first_order_delay setting(s): {', '.join(unknown)} "
                          f"(its own: {', '.join(FIRST_ORDER_SETTINGS)}, and the rig's)")
    return first_order_rig_from_settings(settings)


def tune_one(job):
    """One IFT session in-process: (variant, target, Table 2.3 row, or why it stopped)."""
    variant, settings, target, config, base = job
    rig = study_rig(settings)
    s = replace(base, target_m=target)
    tuner = Tuner(s, config)
    try:
        tuner.run(loop_runner(rig, config, s.samples))
    except TuningStopped as err:
        return variant, target, str(err)
    return variant, target, tuner.table_row()


def run_study(plan: StudyPlan, jobs: int = 2,
              on_result: Callable[[str, float, object], None] = None) -> dict:
    """Every variant at every target, `jobs` sessions at a time; returns per variant its
    overrides, rows (Table 2.3 columns), failed targets and trend checks."""
    work = [(name, settings, t, plan.controller, plan.tuning)
            for name, settings in plan.variants.items() for t in plan.targets_m]
    results = {name: {'overrides': plan.overrides[name], 'rows': [], 'failed': []}
               for name in plan.variants}
    with Workers(jobs) as pool:
        for variant, target, row in pool.imap(tune_one, work):
            if isinstance(row, str):
                results[variant]['failed'].append((target, row))
            else:
                results[variant]['rows'].append(row)
            if on_result:
                on_result(variant, target, row)
    for res in results.values():
        res['trends'] = {k: bool(v) for k, v in trends(res['rows']).items()}
    return results


def trends(rows) -> dict:
    """The chapter's trends (module docstring) for one variant's rows; a trend the rows
    cannot show (too few targets) is left out."""
    main = [r for r in rows if r['target_m'] >= MAIN_TARGET_M * (1 - 1e-9)]
    low = [r for r in rows if r['target_m'] < MAIN_TARGET_M * (1 - 1e-9)]
    out = {}
    if len(main) >= 2:
        fit = fit_log_schedule([r['target_m'] for r in main],
                               [Gains(r['kp'], r['ki'], r['kd']) for r in main])
        out['kp_falls'] = fit.schedule.kp[0] < 0
        out['ki_falls'] = fit.schedule.ki[0] < 0
    out['kp_range'] = all(500 <= r['kp'] <= 5000 for r in main)
    out['kd_hundreds'] = all(100 <= r['kd'] <= 1000 for r in main)
    out['improves'] = all(30 <= r['improvement_percent'] <= 70 for r in main)
    at_main = [r['kp'] for r in main if abs(r['target_m'] - MAIN_TARGET_M) < 1e-9]
    if low and at_main:
        out['low_snr'] = all(r['kp'] <= at_main[0] for r in low)
    return out


def study_markdown(results) -> str:
    lines = ['# Which rig features reproduce the chapter\'s IFT trends', '']
    lines += ['| variant | ' + ' | '.join(TREND_NAMES) + ' | matched |',
              '|' + '---|' * (len(TREND_NAMES) + 2)]
    for name, res in results.items():
        t = res['trends']
        cells = ['yes' if t.get(k) else ('no' if k in t else '-') for k in TREND_NAMES]
        lines.append(f'| {name} | ' + ' | '.join(cells) + f' | {sum(map(bool, t.values()))}'
                     f'/{len(t)} |')
    for name, res in results.items():
        lines += ['', f'## {name}', '', f"settings: {res['overrides'] or 'the base plant'}",
                  '', '| target [mm] | Kp | Ki | Kd | J initial | J final | improvement [%] |',
                  '|---|---|---|---|---|---|---|']
        for r in res['rows']:
            lines.append(f"| {r['target_m'] * 1e3:g} | {r['kp']:.0f} | {r['ki']:.0f} | "
                         f"{r['kd']:.0f} | {r['cost_j_initial']:.3g} | "
                         f"{r['cost_j_final']:.3g} | {r['improvement_percent']:.1f} |")
        for target, why in res['failed']:
            lines.append(f'| {target * 1e3:g} | failed: {why} | | | | | |')
    return '\n'.join(lines) + '\n'
