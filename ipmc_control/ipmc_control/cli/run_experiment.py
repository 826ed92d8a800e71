"""run_experiment: send one experiment to the experiment runner and keep its outputs.

    run_experiment --config config/pid_stairs_1mm.yaml --out out/run1

The config's `run_experiment: ros__parameters:` section is the goal (reference, duration,
rate, mode, gains, label; see README). Prints progress, then writes `result.json` and a plot
of the bag (`experiment.png`) into --out. Ctrl-C cancels the experiment (0 V, bag closed).
Exit 0 on success, 1 on a failed experiment, 2 on a bad config.
"""
import argparse
import json
import sys

from rclpy.action import ActionClient

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parameter_files import load_document
from ipmc_interfaces.action import RunExperiment

from ..experiment_file import load_goal
from ..messages import record_from_msg, reference_to_msg
from ..node_settings import measured_signal
from ..plots import plot_experiment
from ..signals import SIGNALS
from .actions import client_node, run_goal


def _main(argv):
    parser = argparse.ArgumentParser(prog='run_experiment', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='experiment parameter YAML')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--check', action='store_true',
                        help='only validate the config (exit 0 or 2), touch nothing')
    parser.add_argument('--timeout', type=float, default=3600.0, help='seconds to wait')
    args = parser.parse_args(argv)
    try:
        document = load_document(args.config)
        goal_spec, signal = load_goal(document), measured_signal(document)
        out = output_folder(args.out, check_only=args.check)
    except ConfigError as err:
        print(f'run_experiment: {args.config}: {err}', file=sys.stderr)
        return 2
    if args.check:
        return 0
    unit = SIGNALS[signal].unit           # of the error and J: m, or rad for a joint's angle

    with client_node('run_experiment') as node:
        client = ActionClient(node, RunExperiment, 'run_experiment')
        goal = RunExperiment.Goal(duration_s=goal_spec.duration_s,
                                  sample_rate_hz=goal_spec.sample_rate_hz, mode=goal_spec.mode,
                                  kp=goal_spec.kp, ki=goal_spec.ki, kd=goal_spec.kd,
                                  label=goal_spec.label)
        reference_to_msg(goal_spec.reference, goal.reference)
        printed = [0]                   # tenths of the experiment printed so far

        def on_feedback(fb):
            f = fb.feedback
            tenth = 10 * f.samples_done // max(1, f.samples_total)
            if tenth > printed[0]:          # a line each time another tenth is done
                printed[0] = tenth
                print(f'  sample {f.samples_done}/{f.samples_total}: error '
                      f'{f.error_m * 1e6:+.1f} u{unit}, J so far {f.cost_j:.3e} {unit}^2',
                      flush=True)
        result, _ = run_goal(node, client, goal, 'run_experiment', on_feedback, args.timeout)
        if result is None:
            return 1
    summary = {k: getattr(result, k) for k in ('success', 'message', 'experiment_id',
                                                 'bag_path', 'cost_j', 'samples_recorded',
                                                 'saturated_fraction', 'wall_time_s')}
    (out / 'result.json').write_text(json.dumps(summary, indent=2) + '\n')
    print(f'{result.experiment_id}: {result.message}; J = {result.cost_j:.4e} {unit}^2, '
          f'{result.samples_recorded} samples, bag {result.bag_path}')
    if result.samples_recorded:
        plot_experiment(record_from_msg(result.samples, result.bag_path),
                        out / 'experiment.png', signal=signal)
        print(f'plot: {out / "experiment.png"}')
    return 0 if result.success else 1


def main(argv=None):
    with writes_reported('run_experiment'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
