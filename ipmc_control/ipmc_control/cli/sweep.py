"""sweep: IFT at every target of a list, our Table 2.3, and the fitted gain schedule.

    sweep --config config/ift_sweep.yaml --out out/sweep

Tunes with the config's `tune:` section once per target of `sweep: targets_m` (through the
ift_supervisor; displacements [m], or angles [rad] when the controller measures a joint's
angle, config/rotary_joint_sweep.yaml), then fits K = a ln(r) + b (eqs. 2.21-2.23) to
the tuned gains at the targets at or above `schedule_cutoff_m` (plan and table:
ipmc_control.studies.sweep), and writes into --out:
  table_2_3.md    our Table 2.3 beside the chapter's, and the fit with its R^2;
  sweep.json      every session's gains and J;
  schedule.yaml   the schedule as a `controller: ros__parameters:` file for the graph;
  schedule.png    gains against target with the fit (as Fig. 2.23).
Exit 0 when every target tuned, 1 otherwise, 2 on a bad config.
"""
import argparse
import json
import sys

from rclpy.action import ActionClient
import yaml

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parameter_files import load_document
from ipmc_interfaces.action import Tune

from ..chapter import TABLE_2_3
from ..messages import record_from_msg, tune_goal_from_spec
from ..pid import Gains
from ..plots import plot_schedule
from ..schedule import fit_log_schedule, schedule_parameters
from ..signals import milli
from ..studies.sweep import load_sweep, specs_per_target, table_markdown
from ..tuning import tracking_costs
from ..tuning_file import load_tune
from .actions import client_node, run_goal
from .tune import feedback_printer


def _main(argv):
    parser = argparse.ArgumentParser(prog='sweep', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with tune: and sweep: sections')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--check', action='store_true',
                        help='only validate the config (exit 0 or 2), touch nothing')
    args = parser.parse_args(argv)
    try:
        document = load_document(args.config)
        targets, cutoff, method = load_sweep(document)
        specs = specs_per_target(load_tune(document), targets)
        out = output_folder(args.out, check_only=args.check)
    except ConfigError as err:
        print(f'sweep: {args.config}: {err}', file=sys.stderr)
        return 2
    if args.check:
        return 0
    unit = specs[0].settings.unit          # of the targets, J and the gains: m, or rad
    on_feedback = feedback_printer(unit)
    with client_node('sweep') as node:
        client = ActionClient(node, Tune, 'ift_supervisor/tune')
        rows, failed = [], []
        for spec in specs:
            print(f'sweep: target {milli(spec.settings.target_m, unit)}', flush=True)
            result, cancelled = run_goal(node, client, tune_goal_from_spec(spec, Tune.Goal()),
                                         'sweep', on_feedback, 7200.0)
            if cancelled:
                return 1
            if result is None or not result.success:
                failed.append(spec.settings.target_m)
                print(f'sweep: {milli(spec.settings.target_m, unit)} failed: '
                      f'{result.message if result else "no result"}', flush=True)
                continue
            rows.append({'target_m': spec.settings.target_m, 'kp': result.final_kp,
                         'ki': result.final_ki, 'kd': result.final_kd,
                         'cost_j_initial': result.cost_j[0],
                         'cost_j_final': result.final_cost_j,
                         'improvement_percent': result.improvement_percent,
                         **tracking_costs(*(record_from_msg(result.iterations[i])
                                            for i in (0, -1))),
                         'history': {'kp': list(result.kp), 'ki': list(result.ki),
                                     'kd': list(result.kd), 'cost_j': list(result.cost_j)},
                         'bag_paths': list(result.bag_paths)})
            print(f'sweep: {milli(spec.settings.target_m, unit)}: {result.message}', flush=True)
    (out / 'sweep.json').write_text(json.dumps({'rows': rows, 'failed_targets_m': failed,
                                                'schedule_fit': method,
                                                'measured_signal': specs[0].settings.signal},
                                               indent=1) + '\n')
    targets = [row['target_m'] for row in rows]
    gains = [Gains(row['kp'], row['ki'], row['kd']) for row in rows]
    try:
        fit = fit_log_schedule(targets, gains, cutoff, method)
    except ValueError as err:
        print(f'sweep: no schedule: {err}', file=sys.stderr)
        return 1
    (out / 'table_2_3.md').write_text(
        table_markdown(rows, fit, specs[0].settings.effort_weight, unit))
    (out / 'schedule.yaml').write_text(
        '# Gain schedule fitted by `sweep` (eqs. 2.21-2.23 form); load with --params-file.\n'
        + yaml.safe_dump({'controller': {'ros__parameters':
                                         schedule_parameters(fit.schedule)}}))
    plot_schedule(targets, gains, fit, out / 'schedule.png',
                  TABLE_2_3 if unit == 'm' else None, unit)
    print((out / 'table_2_3.md').read_text())
    print(f'sweep: table, schedule and plot in {out}')
    return 0 if not failed else 1


def main(argv=None):
    with writes_reported('sweep'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
