"""IFT at every target of a list (chapter section 2.4.5): the `sweep:` section, the tuning
goal per target, and our Table 2.3 beside the chapter's with the schedule fit (pure).

Targets are in the unit of the signal the controller measures (signals.py): displacements
[m] on the laser, angles [rad] on a rotary joint (the keys keep their `_m` names); the
chapter's columns stand beside a displacement's table only."""
from dataclasses import replace
from typing import List, Tuple

from ipmc_common.checks import check_range
from ipmc_common.parameter_files import section

from ..chapter import TABLE_2_3
from ..errors import ConfigError
from ..node_settings import measured_signal
from ..schedule import CHAPTER_COEFFICIENTS, FIT_METHODS
from ..signals import SIGNALS, gain_units, micro_label
from ..tuning_file import TuneSpec

SECTION = 'sweep'
KEYS = {'targets_m', 'schedule_cutoff_m', 'schedule_fit'}
CHAPTER_TARGETS_M = (1e-4, 2e-4, 3e-4, 5e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3, 3e-3)


def load_sweep(document) -> Tuple[List[float], float, str]:
    """(targets, schedule cut-off [both m, or rad], schedule fit method) of the `sweep:`
    section."""
    params = section(document, SECTION, KEYS)
    s = SIGNALS[measured_signal(document)]
    targets = params.get('targets_m', list(CHAPTER_TARGETS_M))
    if not isinstance(targets, list) or not targets:
        raise ConfigError(f"'targets_m' must be a non-empty list of {s.what}s [{s.unit}]")
    targets = [check_range(f'targets_m[{i}]', t, 0.0, s.limit, s.unit, low_open=True)
               for i, t in enumerate(targets)]
    cutoff = check_range('schedule_cutoff_m', params.get('schedule_cutoff_m', 3e-4),
                         0.0, s.limit, s.unit, low_open=True)
    method = params.get('schedule_fit', 'least_squares')
    if method not in FIT_METHODS:
        raise ConfigError(f"'schedule_fit' must be one of {', '.join(FIT_METHODS)}, got "
                          f'{method!r}')
    return targets, cutoff, method


def specs_per_target(base: TuneSpec, targets) -> List[TuneSpec]:
    """The tuning goal of `base` at each target, each with a label (and state file) of its
    own."""
    unit = base.settings.unit
    return [replace(base, settings=replace(base.settings, target_m=t),
                    label=f'{base.label or "sweep"}_{micro_label(t, unit)}') for t in targets]


def chapter_row(target_m):
    """Table 2.3's row for this target, or None."""
    near = min(TABLE_2_3, key=lambda r: abs(r - target_m))
    return TABLE_2_3[near] if abs(near - target_m) < 1e-9 else None


def table_markdown(rows, fit, effort_weight: float = 0.0, unit: str = 'm') -> str:
    """rows: per target {'target_m', 'kp', 'ki', 'kd', 'cost_j_initial', 'cost_j_final',
    'improvement_percent'} (the criterion IFT minimised), with 'tracking_cost_j_initial'
    and 'tracking_cost_j_final' (eq. 2.15) where known; fit: fit_log_schedule's result;
    `unit` of the targets (m, or rad on a joint: no chapter columns, the chapter tuned a
    displacement). The J columns are eq. 2.15's, as the chapter's; with an effort weight
    lambda [unit^2/V^2] the criterion's own fall is given beside them."""
    effort, chapter = effort_weight > 0.0, unit == 'm'
    g = gain_units(unit)
    # J in 1e-9 m^2 as the chapter's table; a joint's angles are larger: 1e-6 rad^2.
    scale = 1e9 if chapter else 1e6
    lines = [f'| target [m{unit}] | Kp [{g["kp"]}] | Ki [{g["ki"]}] | Kd [{g["kd"]}] | '
             f'J initial [{1 / scale:g} {unit}^2] | J final [{1 / scale:g} {unit}^2] | '
             'improvement [%] |'
             + (' criterion improvement [%] |' if effort else '')
             + (' chapter Kp / Ki / Kd | chapter J initial / final [1e-9] | '
                'chapter improvement [%] |' if chapter else ''),
             '|' + '---|' * (7 + effort + 3 * chapter)]
    for row in rows:
        theirs = ''
        if chapter:
            ch = chapter_row(row['target_m'])
            theirs = (f" {ch[0]:.0f} / {ch[1]:.0f} / {ch[2]:.0f} | {ch[3] * 1e9:.4g} / "
                      f"{ch[4] * 1e9:.4g} | {ch[5]:.1f} |" if ch else ' - | - | - |')
        j0 = row.get('tracking_cost_j_initial', row['cost_j_initial'])
        j1 = row.get('tracking_cost_j_final', row['cost_j_final'])
        criterion = f" {row['improvement_percent']:.1f} |" if effort else ''
        lines.append(f"| {row['target_m'] * 1e3:g} | {row['kp']:.1f} | {row['ki']:.1f} | "
                     f"{row['kd']:.1f} | {j0 * scale:.4g} | {j1 * scale:.4g} | "
                     f"{100.0 * (1.0 - j1 / j0):.1f} |{criterion}{theirs}")
    if effort:
        lines += ['', f'J is eq. 2.15\'s; IFT minimised J + lambda/(2N) sum u^2 with lambda '
                  f'= {effort_weight:g} {unit}^2/V^2 (the criterion improvement).']
    used = ', '.join(f'{t * 1e3:g}' for t in fit.targets_m)
    how = 'Theil-Sen' if fit.method == 'theil_sen' else 'least squares'
    lines += ['', f'Fit K = a ln(r) + b ({how}) over the targets {used} m{unit} (r in {unit}; '
              f'gains held below {fit.schedule.cutoff_m * 1e3:g} m{unit}):', '',
              '| gain | a | b | R^2 | rms residual |'
              + (' chapter a | chapter b |' if chapter else ''),
              '|' + '---|' * (5 + 2 * chapter)]
    for name in ('kp', 'ki', 'kd'):
        a, b = getattr(fit.schedule, name)
        theirs = ' {} | {} |'.format(*CHAPTER_COEFFICIENTS[name]) if chapter else ''
        lines.append(f'| {name} | {a:.2f} | {b:.1f} | {fit.r_squared[name]:.3f} | '
                     f'{fit.rms[name]:.1f} |{theirs}')
    return '\n'.join(lines) + '\n'
