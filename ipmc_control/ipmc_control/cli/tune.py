"""tune: auto-tune the PID on the rig by IFT through the ift_supervisor, and keep the result.

    tune --config config/ift_tune_1p5mm.yaml --out out/tune

The config's `tune: ros__parameters:` section is the goal (target, iterations, initial gains,
step sizes...; README). Prints a line per experiment, then writes `tuning.json` (gains and
J per iteration, bags, wall time of the session) and `tuning.png` into --out. Ctrl-C
cancels (0 V; the session state keeps the last completed iteration, and the same command
resumes from it).
Exit 0 on success, 1 on a failed session, 2 on a bad config.
"""
import argparse
import json
import sys
import time

from rclpy.action import ActionClient

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parameter_files import load_document
from ipmc_interfaces.action import Tune

from ..messages import record_from_msg, tune_goal_from_spec
from ..node_settings import measured_signal
from ..plots import plot_tuning
from ..signals import SIGNALS, gain_units
from ..tuning_file import load_tune
from .actions import client_node, run_goal


def feedback_printer(unit: str):
    """A line per experiment, J in unit^2 (m, or rad for a loop on a joint's angle)."""
    def on_feedback(fb):
        f = fb.feedback
        if f.phase == 'start':
            # Where the supervisor starts: a resumed session is not at the initial gains.
            print(f'tune: {f.message}: iteration {f.iteration} from Kp {f.kp:g} Ki {f.ki:g} '
                  f'Kd {f.kd:g}', flush=True)
            return
        line = (f'  [{f.experiments_done:2d}] iteration {f.iteration} {f.phase:9s} '
                f'J {f.cost_j:.4e} {unit}^2  next Kp {f.kp:8.1f} Ki {f.ki:8.1f} '
                f'Kd {f.kd:7.1f}')
        print(line + (f'  ({f.message})' if f.message else ''), flush=True)
    return on_feedback


def _main(argv):
    parser = argparse.ArgumentParser(prog='tune', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='parameter YAML with a tune: section')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--check', action='store_true',
                        help='only validate the config (exit 0 or 2), touch nothing')
    parser.add_argument('--timeout', type=float, default=7200.0, help='seconds to wait')
    args = parser.parse_args(argv)
    try:
        document = load_document(args.config)
        spec, signal = load_tune(document), measured_signal(document)
        out = output_folder(args.out, check_only=args.check)
    except ConfigError as err:
        print(f'tune: {args.config}: {err}', file=sys.stderr)
        return 2
    if args.check:
        return 0
    unit = SIGNALS[signal].unit           # of the target, J and the gains: m, or rad
    with client_node('tune') as node:
        client = ActionClient(node, Tune, 'ift_supervisor/tune')
        s = spec.settings
        plan = (f'online, {spec.online_periods} periods, every {spec.online_every}th a '
                'gradient experiment' if spec.online_every else f'{s.iterations} iterations')
        print(f'tune: IFT at {s.target_m * 1e3:g} m{unit}, {plan}', flush=True)
        start = time.monotonic()
        result, _ = run_goal(node, client, tune_goal_from_spec(spec, Tune.Goal()), 'tune',
                             feedback_printer(unit), args.timeout)
        wall_time_s = time.monotonic() - start
        if result is None:
            return 1
    # The normal experiment of every iteration, then the final one, as the result holds
    # them (rejected tries left out): no file of the supervisor's is read.
    normal_runs = [record_from_msg(run) for run in result.iterations]
    summary = {
        'success': result.success, 'message': result.message, 'target_m': s.target_m,
        'measured_signal': signal,
        'kp': list(result.kp), 'ki': list(result.ki), 'kd': list(result.kd),
        'cost_j': list(result.cost_j),
        'tracking_cost_j': [run.cost_j for run in normal_runs],
        'final': {
            'kp': result.final_kp, 'ki': result.final_ki, 'kd': result.final_kd,
            'cost_j': result.final_cost_j}, 'improvement_percent': result.improvement_percent,
        'bag_paths': list(result.bag_paths), 'state_file': result.state_file,
        'wall_time_s': wall_time_s}
    if spec.online_every:
        summary['online'] = {'every': spec.online_every, 'periods': list(result.period_kind),
                             'period_cost_j': list(result.period_cost_j),
                             'deviation_percent': result.online_deviation_percent}
    (out / 'tuning.json').write_text(json.dumps(summary, indent=2) + '\n')
    print(f'tune: {result.message}')
    if result.success and not spec.online_every:
        plot_tuning(normal_runs, list(result.cost_j),
                    {k: list(getattr(result, k)) for k in ('kp', 'ki', 'kd')},
                    out / 'tuning.png', signal=signal)
        print(f'plot: {out / "tuning.png"}')
    if result.success:
        units = gain_units(unit)
        print(f"tuned gains: Kp {result.final_kp:.2f} {units['kp']}, Ki {result.final_ki:.2f} "
              f"{units['ki']}, Kd {result.final_kd:.2f} {units['kd']}")
    return 0 if result.success else 1


def main(argv=None):
    with writes_reported('tune'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
