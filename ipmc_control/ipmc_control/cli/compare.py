"""compare: the gain-scheduled controller against the fixed PID (chapter section 2.4.6).

    compare --config config/gs_vs_pid.yaml --out out/compare [--pid-from out/tune/tuning.json]

Runs every reference of `compare: references` once with the PID (gains from the config, or
the final gains of a `tune` run with --pid-from) and once per cut-off of `cutoffs_m` in
gain-scheduled mode (schedule from `schedule_file`, else the controller's own), through the
experiment runner. Writes into --out: compare.json, report.md (J, overshoot and settling
time beside the chapter's J) and one plot per reference.
Exit 0 when every run succeeded, 1 otherwise, 2 on a bad config.
"""
import argparse
import json
import pathlib
import sys

import rclpy
from rclpy.action import ActionClient
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from ipmc_common.checks import check_range
from ipmc_common.parameter_files import load_document, section
from ipmc_interfaces.action import RunExperiment

from ..bags import read_experiment
from ..chapter import GS_VS_PID
from ..errors import ConfigError
from ..experiment_file import reference_from_dict, section_with_named_entries
from ..messages import reference_to_msg
from ..metrics import step_figures
from ..pid import Gains
from ..plots import plot_comparison
from .actions import client_node, run_goal

SECTION = 'compare'
KEYS = {'references', 'kp', 'ki', 'kd', 'schedule_file', 'cutoffs_m', 'sample_rate_hz'}


def load_compare(document, pid_from=None):
    params, names = section_with_named_entries(document, SECTION, 'references', KEYS,
                                               'duration_s and reference')
    runs = []
    for name in names:
        item = params.get(name)
        if not isinstance(item, dict) or set(item) - {'reference', 'duration_s'}:
            raise ConfigError(f"'{name}' must be a mapping with reference and duration_s")
        runs.append((name, reference_from_dict(item.get('reference')),
                     check_range(f'{name}.duration_s', item.get('duration_s', 60.0),
                                 0.0, 86400.0, 's', low_open=True)))
    if pid_from:
        final = json.loads(pathlib.Path(pid_from).read_text())['final']
        gains = Gains(final['kp'], final['ki'], final['kd'])
    else:
        gains = Gains(params.get('kp', 1480.53), params.get('ki', 1903.93),
                      params.get('kd', 476.95))
    cutoffs = params.get('cutoffs_m', [3e-4, 5e-4])
    if not isinstance(cutoffs, list):
        raise ConfigError("'cutoffs_m' must be a list of cut-offs [m]")
    cutoffs = [check_range(f'cutoffs_m[{i}]', c, 0.0, 0.05, 'm', low_open=True)
               for i, c in enumerate(cutoffs)]
    schedule = {}
    if params.get('schedule_file'):
        controller = section(load_document(params['schedule_file']), 'controller')
        schedule = {k: v for k, v in controller.items()
                    if k.startswith('schedule_') and k != 'schedule_cutoff_m'}
    rate = check_range('sample_rate_hz', params.get('sample_rate_hz', 10.0), 1.0, 1000.0, 'Hz')
    return runs, gains, cutoffs, schedule, rate


def set_controller(node, client, values: dict):
    future = client.set_parameters([Parameter(k, value=float(v)) for k, v in values.items()])
    rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
    if future.result() is None or not all(r.successful for r in future.result().results):
        reasons = [r.reason for r in future.result().results] if future.result() else ['timeout']
        raise ConfigError(f'the controller refused {sorted(values)}: {reasons}')


def step_summary(bag, rate_hz: float):
    ctrl = read_experiment(bag).topics['/controller_state']
    t = ctrl['experiment_sample'] / rate_hz
    return [f.__dict__ for f in step_figures(t, ctrl['reference'], ctrl['measurement'])]


def report_markdown(rows, gains, cutoffs) -> str:
    labels = ['PID'] + [f'GS {c * 1e6:.0f} um' for c in cutoffs]
    lines = ['# GS against PID (chapter section 2.4.6) on this rig', '',
             f'PID gains: Kp {gains.kp:.1f} V/m, Ki {gains.ki:.1f} V/(m s), Kd {gains.kd:.1f} '
             'V s/m. J of eq. 2.15 [m^2].', '',
             '| reference | ' + ' | '.join(f'J {x}' for x in labels)
             + ' | GS/PID (ours, 300 um) | chapter J PID | chapter J GS | GS/PID (chapter) | '
             'same direction |', '|' + '---|' * (len(labels) + 6)]
    for name, row in rows.items():
        j = [row[x]['cost_j'] for x in labels]
        ours = j[1] / j[0]
        theirs = GS_VS_PID.get(name)
        if theirs:
            ratio = theirs['gs'] / theirs['pid']
            agree = 'yes' if (ours < 1) == (ratio < 1) else 'no'
            chapter = f"{theirs['pid']:.3g} | {theirs['gs']:.3g} | {ratio:.2f} | {agree}"
        else:
            chapter = '- | - | - | -'
        lines.append(f'| {name} | ' + ' | '.join(f'{v:.3g}' for v in j)
                     + f' | {ours:.2f} | {chapter} |')
    for name, row in rows.items():
        steps = {x: row[x]['steps'] for x in labels}
        if len(steps['PID']) < 2:
            continue
        lines += ['', f'## {name}: overshoot [%] / settling time into +-5% [s] per set-point '
                  'change', '', '| t [s] | from -> to [mm] | ' + ' | '.join(labels) + ' |',
                  '|' + '---|' * (len(labels) + 2)]
        for k, step in enumerate(steps['PID']):
            cells = []
            for x in labels:
                s = steps[x][k]
                cells.append(f"{s['overshoot_percent']:.0f} / {s['settling_s']:.1f}")
            lines.append(f"| {step['time_s']:.0f} | {step['from_m'] * 1e3:g} -> "
                         f"{step['to_m'] * 1e3:g} | " + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


def main(argv=None):
    parser = argparse.ArgumentParser(prog='compare', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with a compare: section')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--check', action='store_true',
                        help='only validate the config (exit 0 or 2), touch nothing')
    parser.add_argument('--pid-from', help="tuning.json of a tune run: its final gains")
    args = parser.parse_args(argv)
    try:
        runs, gains, cutoffs, schedule, rate = load_compare(
            load_document(args.config), args.pid_from)
    except ConfigError as err:
        print(f'compare: {args.config}: {err}', file=sys.stderr)
        return 2
    if args.check:
        return 0
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, ok = {}, True
    try:
        with client_node('compare') as node:
            client = ActionClient(node, RunExperiment, 'run_experiment')
            params = AsyncParameterClient(node, 'controller')
            if not params.wait_for_services(timeout_sec=20.0):
                print('compare: the controller does not answer', file=sys.stderr)
                return 1
            if schedule:
                set_controller(node, params, schedule)
            for name, reference, duration in runs:
                rows[name] = {}
                controllers = [('PID', None)] + [(f'GS {c * 1e6:.0f} um', c) for c in cutoffs]
                for label, cutoff in controllers:
                    if cutoff is not None:
                        set_controller(node, params, {'schedule_cutoff_m': cutoff})
                    goal = RunExperiment.Goal(duration_s=duration, sample_rate_hz=rate,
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
                    steps = (step_summary(result.bag_path, rate)
                             if reference.kind in ('stairs', 'levels', 'step') else [])
                    rows[name][label] = {'cost_j': result.cost_j, 'bag_path': result.bag_path,
                                         'steps': steps}
                    print(f'compare: {name:22s} {label:10s} J = {result.cost_j:.4g} m^2',
                          flush=True)
    except ConfigError as err:
        print(f'compare: {err}', file=sys.stderr)
        return 1
    (out / 'compare.json').write_text(json.dumps({
        'pid_gains': gains.__dict__, 'cutoffs_m': cutoffs, 'runs': rows}, indent=1) + '\n')
    complete = {n: r for n, r in rows.items() if len(r) == 1 + len(cutoffs)}
    (out / 'report.md').write_text(report_markdown(complete, gains, cutoffs))
    for name, row in complete.items():
        plot_comparison(name, {label: run['bag_path'] for label, run in row.items()},
                        out / f'{name}.png')
    print((out / 'report.md').read_text())
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
