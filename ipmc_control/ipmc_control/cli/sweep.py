"""sweep: IFT at every target of a list, our Table 2.3, and the fitted gain schedule.

    sweep --config config/ift_sweep.yaml --out out/sweep

Tunes with the config's `tune:` section once per target of `sweep: targets_m` (through the
ift_supervisor), then fits K = a ln(r) + b (eqs. 2.21-2.23) to the tuned gains at the
targets at or above `schedule_cutoff_m`, and writes into --out:
  table_2_3.md    our Table 2.3 beside the chapter's, and the fit with its R^2;
  sweep.json      every session's gains and J;
  schedule.yaml   the schedule as a `controller: ros__parameters:` file for the graph;
  schedule.png    gains against target with the fit (as Fig. 2.23).
Exit 0 when every target tuned, 1 otherwise, 2 on a bad config.
"""
import argparse
from dataclasses import replace
import json
import pathlib
import sys

from rclpy.action import ActionClient
import yaml

from ipmc_common.checks import check_range
from ipmc_common.parameter_files import load_document
from ipmc_interfaces.action import Tune

from ..chapter import TABLE_2_3
from ..errors import ConfigError
from ..experiment_file import section
from ..messages import tune_goal_from_spec
from ..pid import Gains
from ..plots import plot_schedule
from ..schedule import CHAPTER_COEFFICIENTS, fit_log_schedule, schedule_parameters
from ..tuning_file import load_tune
from .actions import client_node, run_goal
from .tune import on_feedback

SECTION = 'sweep'
KEYS = {'targets_m', 'schedule_cutoff_m'}
CHAPTER_TARGETS_M = (1e-4, 2e-4, 3e-4, 5e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3, 3e-3)


def load_sweep(document):
    params = section(document, SECTION, KEYS)
    targets = params.get('targets_m', list(CHAPTER_TARGETS_M))
    if not isinstance(targets, list) or not targets:
        raise ConfigError("'targets_m' must be a non-empty list of displacements [m]")
    targets = [check_range(f'targets_m[{i}]', t, 0.0, 0.05, 'm', low_open=True)
               for i, t in enumerate(targets)]
    cutoff = check_range('schedule_cutoff_m', params.get('schedule_cutoff_m', 3e-4),
                         0.0, 0.05, 'm', low_open=True)
    return targets, cutoff


def chapter_row(target_m):
    """Table 2.3's row for this target, or None."""
    near = min(TABLE_2_3, key=lambda r: abs(r - target_m))
    return TABLE_2_3[near] if abs(near - target_m) < 1e-9 else None


def table_markdown(rows, fit) -> str:
    lines = ['| target [mm] | Kp [V/m] | Ki [V/(m s)] | Kd [V s/m] | J initial [1e-9 m^2] | '
             'J final [1e-9 m^2] | improvement [%] | chapter Kp / Ki / Kd | chapter J '
             'initial / final [1e-9] | chapter improvement [%] |',
             '|' + '---|' * 10]
    for row in rows:
        ch = chapter_row(row['target_m'])
        theirs = (f"{ch[0]:.0f} / {ch[1]:.0f} / {ch[2]:.0f} | {ch[3] * 1e9:.4g} / "
                  f"{ch[4] * 1e9:.4g} | {ch[5]:.1f}" if ch else '- | - | -')
        lines.append(f"| {row['target_m'] * 1e3:g} | {row['kp']:.1f} | {row['ki']:.1f} | "
                     f"{row['kd']:.1f} | {row['cost_j_initial'] * 1e9:.4g} | "
                     f"{row['cost_j_final'] * 1e9:.4g} | {row['improvement_percent']:.1f} | "
                     f"{theirs} |")
    used = ', '.join(f'{t * 1e3:g}' for t in fit.targets_m)
    lines += ['', f'Fit K = a ln(r) + b over the targets {used} mm (r in m; gains held below '
              f'{fit.schedule.cutoff_m * 1e3:g} mm):', '',
              '| gain | a | b | R^2 | rms residual | chapter a | chapter b |',
              '|---|---|---|---|---|---|---|']
    for name in ('kp', 'ki', 'kd'):
        a, b = getattr(fit.schedule, name)
        theirs = CHAPTER_COEFFICIENTS[name]
        lines.append(f'| {name} | {a:.2f} | {b:.1f} | {fit.r_squared[name]:.3f} | '
                     f'{fit.rms[name]:.1f} | {theirs[0]} | {theirs[1]} |')
    return '\n'.join(lines) + '\n'


def main(argv=None):
    parser = argparse.ArgumentParser(prog='sweep', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with tune: and sweep: sections')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--check', action='store_true',
                        help='only validate the config (exit 0 or 2), touch nothing')
    args = parser.parse_args(argv)
    try:
        document = load_document(args.config)
        base = load_tune(document)
        targets, cutoff = load_sweep(document)
        specs = [replace(base, settings=replace(base.settings, target_m=t),
                         label=f'{base.label or "sweep"}_{t * 1e6:.0f}um') for t in targets]
    except ConfigError as err:
        print(f'sweep: {args.config}: {err}', file=sys.stderr)
        return 2
    if args.check:
        return 0
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with client_node('sweep') as node:
        client = ActionClient(node, Tune, 'ift_supervisor/tune')
        rows, failed = [], []
        for spec in specs:
            print(f'sweep: target {spec.settings.target_m * 1e3:g} mm', flush=True)
            result, cancelled = run_goal(node, client, tune_goal_from_spec(spec, Tune.Goal()),
                                         'sweep', on_feedback, 7200.0)
            if cancelled:
                return 1
            if result is None or not result.success:
                failed.append(spec.settings.target_m)
                print(f'sweep: {spec.settings.target_m * 1e3:g} mm failed: '
                      f'{result.message if result else "no result"}', flush=True)
                continue
            rows.append({'target_m': spec.settings.target_m, 'kp': result.final_kp,
                         'ki': result.final_ki, 'kd': result.final_kd,
                         'cost_j_initial': result.cost_j[0],
                         'cost_j_final': result.final_cost_j,
                         'improvement_percent': result.improvement_percent,
                         'history': {'kp': list(result.kp), 'ki': list(result.ki),
                                     'kd': list(result.kd), 'cost_j': list(result.cost_j)},
                         'bag_paths': list(result.bag_paths)})
            print(f'sweep: {spec.settings.target_m * 1e3:g} mm: {result.message}', flush=True)
    (out / 'sweep.json').write_text(json.dumps({'rows': rows, 'failed_targets_m': failed},
                                               indent=1) + '\n')
    targets = [row['target_m'] for row in rows]
    gains = [Gains(row['kp'], row['ki'], row['kd']) for row in rows]
    try:
        fit = fit_log_schedule(targets, gains, cutoff)
    except ValueError as err:
        print(f'sweep: no schedule: {err}', file=sys.stderr)
        return 1
    (out / 'table_2_3.md').write_text(table_markdown(rows, fit))
    (out / 'schedule.yaml').write_text(
        '# Gain schedule fitted by `sweep` (eqs. 2.21-2.23 form); load with --params-file.\n'
        + yaml.safe_dump({'controller': {'ros__parameters':
                                         schedule_parameters(fit.schedule)}}))
    plot_schedule(targets, gains, fit, out / 'schedule.png', TABLE_2_3)
    print((out / 'table_2_3.md').read_text())
    print(f'sweep: table, schedule and plot in {out}')
    return 0 if not failed else 1


if __name__ == '__main__':
    sys.exit(main())
