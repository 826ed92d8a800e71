"""compare: the gain-scheduled controller against the fixed PID (chapter section 2.4.6).

    compare --config config/gs_vs_pid.yaml --out out/compare [--pid-from out/tune/tuning.json]

Runs every reference of `compare: references` once with the PID (gains from the config, or
the final gains of a `tune` run with --pid-from) and once per cut-off of `cutoffs_m` in
gain-scheduled mode (schedule from `schedule_file`, else the controller's own), through the
experiment runner; the plan and the report are ipmc_control.studies.comparison. Writes into
--out: compare.json, report.md (J, overshoot and settling time beside the chapter's J) and
one plot per reference, all from the samples in the runner's results.
Exit 0 when every run succeeded, 1 otherwise, 2 on a bad config.
"""
import argparse
import json
import sys

import rclpy
from rclpy.action import ActionClient
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parameter_files import load_document
from ipmc_interfaces.action import RunExperiment

from ..messages import record_from_msg, reference_to_msg
from ..plots import plot_comparison
from ..studies.comparison import STEP_KINDS, load_compare, report_markdown, step_summary
from .actions import client_node, run_goal


def set_controller(node, client, values: dict):
    future = client.set_parameters([Parameter(k, value=float(v)) for k, v in values.items()])
    rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
    if future.result() is None or not all(r.successful for r in future.result().results):
        reasons = [r.reason for r in future.result().results] if future.result() else ['timeout']
        raise ConfigError(f'the controller refused {sorted(values)}: {reasons}')


def _main(argv):
    parser = argparse.ArgumentParser(prog='compare', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with a compare: section')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--check', action='store_true',
                        help='only validate the config (exit 0 or 2), touch nothing')
    parser.add_argument('--pid-from', help="tuning.json of a tune run: its final gains")
    args = parser.parse_args(argv)
    try:
        plan = load_compare(load_document(args.config), args.pid_from)
        out = output_folder(args.out, check_only=args.check)
    except ConfigError as err:
        print(f'compare: {args.config}: {err}', file=sys.stderr)
        return 2
    if args.check:
        return 0
    rows, records, ok = {}, {}, True
    gains = plan.gains
    try:
        with client_node('compare') as node:
            client = ActionClient(node, RunExperiment, 'run_experiment')
            params = AsyncParameterClient(node, 'controller')
            if not params.wait_for_services(timeout_sec=20.0):
                print('compare: the controller does not answer', file=sys.stderr)
                return 1
            if plan.schedule:
                set_controller(node, params, plan.schedule)
            for name, reference, duration in plan.runs:
                rows[name], records[name] = {}, {}
                for label, cutoff in plan.controllers():
                    if cutoff is not None:
                        set_controller(node, params, {'schedule_cutoff_m': cutoff})
                    goal = RunExperiment.Goal(
                        duration_s=duration, sample_rate_hz=plan.sample_rate_hz,
                        mode='pid' if cutoff is None else 'gain_scheduled',
                        kp=gains.kp, ki=gains.ki, kd=gains.kd,
                        label=f"{name}_{label.replace(' ', '_')}")
                    reference_to_msg(reference, goal.reference)
                    result, cancelled = run_goal(node, client, goal, 'compare')
                    if cancelled:
                        return 1
                    if result is None or not result.success:
                        ok = False
                        print(f'compare: {name} {label} failed', file=sys.stderr)
                        continue
                    record = record_from_msg(result.samples, result.bag_path)
                    records[name][label] = record
                    rows[name][label] = {
                        'cost_j': result.cost_j, 'bag_path': result.bag_path,
                        'steps': step_summary(record) if reference.kind in STEP_KINDS else []}
                    print(f'compare: {name:22s} {label:10s} J = {result.cost_j:.4g} m^2',
                          flush=True)
    except ConfigError as err:
        print(f'compare: {err}', file=sys.stderr)
        return 1
    (out / 'compare.json').write_text(json.dumps({
        'pid_gains': gains.__dict__, 'cutoffs_m': plan.cutoffs_m, 'runs': rows},
        indent=1) + '\n')
    complete = {n: r for n, r in rows.items() if len(r) == len(plan.controllers())}
    (out / 'report.md').write_text(report_markdown(complete, gains, plan.cutoffs_m))
    for name in complete:
        plot_comparison(name, records[name], out / f'{name}.png')
    print((out / 'report.md').read_text())
    return 0 if ok else 1


def main(argv=None):
    with writes_reported('compare'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
