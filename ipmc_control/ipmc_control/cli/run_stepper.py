"""run_stepper: run the stepper motor's program once, recorded, and judge every step.

    run_stepper --config config/stepper_motor_2.yaml --out out/stepper [--check]

Before anything moves the program (the config's `stepper_sequencer` section) is dry-run on
the motor's model (its `plant_sim` section): a program that would not turn is refused with
why and the step times that would (exit 2). Then, on the graph rig.sh starts (plant_sim, or
with --hardware the driver of `channels` strips; stepper_sequencer, recorder): the plant is
reset to rest (a real rig cannot be: the run starts half a second after its latest state,
the strips where they are), the recorder opens a bag of the
run's device states and commands (kind "device", under OUT/bags), the sequencer is armed
for the same first sample, and the recorder's status is followed until the bag closes.
Writes result.json (the bag, every step: made or missed, how far the shaft turned) and
stepper.png (every strip's voltage and laser displacement and the shaft angle, from the
bag, as the chapter's Figs. 2.14 and 2.18). Ctrl-C or SIGTERM: 0 V on every strip, the bag
closed. Exit 0 when every step was made, 1 when one was missed or the run failed.
"""
import argparse
import datetime
import json
import math
import pathlib
import sys
import time

from ipmc_recordings.bags import read_experiment
from std_srvs.srv import Trigger
import yaml

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parameter_files import load_document, section
from ipmc_common.ros.qos import SAMPLE_QOS, STATUS_QOS
from ipmc_interfaces.msg import DeviceState, RecorderStatus
from ipmc_interfaces.srv import ResetPlant, StartRecording, StartStepper, StopRecording

from ..node_settings import SEQUENCER_SETTINGS
from ..run_check import stepper_program
from ..stepper_sequence import step_outcomes
from .actions import SIGNALS, call_once, client_node, spin_for

START_MARGIN_S = 0.5          # real time: from arming to the first sample [s]
WALL_LIMIT_FACTOR = 4.0       # give up at this many times the program's length, + a minute


def _main(argv):
    parser = argparse.ArgumentParser(prog='run_stepper', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with plant_sim (device '
                        'stepper_motor), stepper_sequencer and recorder sections')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--check', action='store_true',
                        help='only validate the config and dry-run the program (exit 0 or 2)')
    args = parser.parse_args(argv)
    try:
        document = load_document(args.config)
        program, _ = stepper_program(document)
        out = output_folder(args.out, check_only=args.check)
    except ConfigError as err:
        print(f'run_stepper: {args.config}: {err}', file=sys.stderr)
        return 2
    if args.check:
        return 0
    # The sequencer's rate, which stepper_program has checked is the motor's.
    rate = float(section(document, 'stepper_sequencer').get(
        'rate_hz', SEQUENCER_SETTINGS['rate_hz'].default))
    samples = round(program.duration_s * rate)
    with client_node('run_stepper') as node:
        return _run(node, program, samples, rate, args, out)


def _first_sequence(node, rate: float, latest) -> int:
    """The run's first sample: the simulated plant reset to rest (in lockstep it waits at
    that sample), or on a real rig, which cannot be reset, START_MARGIN_S after the latest
    state (the strips are where the last run left them: start from rest by hand)."""
    reset = call_once(node, ResetPlant, 'plant_sim/reset', ResetPlant.Request(), 2.0)
    if reset is not None:
        if not reset.success:
            raise RuntimeError(f'the plant did not reset: {reset.message}')
        return reset.next_sequence + (0 if reset.lockstep else
                                      math.ceil(START_MARGIN_S * rate))
    end = time.monotonic() + 5.0
    while latest['sequence'] is None and time.monotonic() < end:
        spin_for(node, 0.05)
    if latest['sequence'] is None:
        raise RuntimeError('no plant_sim to reset and no device_state from a driver in 5 s')
    return latest['sequence'] + math.ceil(START_MARGIN_S * rate)


def _run(node, program, samples, rate, args, out) -> int:
    status, latest = {'last': None}, {'sequence': None}
    node.create_subscription(RecorderStatus, 'recorder/status',
                             lambda msg: status.update(last=msg), STATUS_QOS)
    node.create_subscription(DeviceState, 'device_state',
                             lambda msg: latest.update(sequence=msg.sequence), SAMPLE_QOS)
    try:
        first = _first_sequence(node, rate, latest)
    except RuntimeError as err:
        print(f'run_stepper: {err}', file=sys.stderr)
        return 1
    stamp = datetime.datetime.now(datetime.timezone.utc)
    run_id = f"{stamp.strftime('%Y%m%dT%H%M%S')}_stepper"
    bag = pathlib.Path(out).resolve() / 'bags' / run_id
    metadata = yaml.safe_dump({
        'experiment_id': run_id, 'kind': 'stepper', 'mode': 'stepper',
        'started_at': stamp.isoformat(timespec='milliseconds'),
        'first_sequence': first, 'samples': samples, 'sample_rate_hz': rate,
        'program': {'actuator_count': program.actuator_count, 'voltage_v': program.voltage_v,
                    'step_time_s': program.step_time_s, 'pause_s': program.pause_s,
                    'steps': len(program.pushes), 'pair_angle_rad': program.pair_angle_rad,
                    'settle_s': program.settle_s,
                    'strips_by_step': [p.strip for p in program.pushes]},
        'config_files': {str(args.config): pathlib.Path(args.config).read_text()}},
        sort_keys=False)
    rec = call_once(node, StartRecording, 'recorder/start', StartRecording.Request(
        bag_path=str(bag), metadata_yaml=metadata, first_sequence=first, samples=samples,
        kind='device'), 10.0)
    if rec is None or not rec.accepted:
        print(f"run_stepper: the recorder refused: {rec.message if rec else 'no answer'}",
              file=sys.stderr)
        return 1
    armed = call_once(node, StartStepper, 'stepper_sequencer/start', StartStepper.Request(
        first_sequence=first, samples=samples, sample_rate_hz=rate), 10.0)
    if armed is None or not armed.accepted:
        print(f"run_stepper: the sequencer refused: {armed.message if armed else 'no answer'}",
              file=sys.stderr)
        call_once(node, StopRecording, 'recorder/stop', StopRecording.Request(force=True))
        return 1
    outcome = _follow(node, status, rec.message, samples, program.duration_s)
    if outcome != 'done':
        call_once(node, Trigger, 'stepper_sequencer/stop', Trigger.Request())
    stopped = call_once(node, StopRecording, 'recorder/stop',
                        StopRecording.Request(force=outcome != 'done'), 10.0)
    bag_path = stopped.bag_path if stopped is not None else rec.message
    wall = stopped.wall_time_s if stopped is not None else float('nan')
    return _report(program, bag_path, outcome, out, rate, wall)


def _follow(node, status, bag_path: str, samples: int, duration_s: float) -> str:
    """Spin until the recorder closes the bag ('done'), a signal comes ('canceled') or the
    run takes too long."""
    limit = time.monotonic() + WALL_LIMIT_FACTOR * duration_s + 60.0
    shown = -1
    while time.monotonic() < limit:
        spin_for(node, 0.05)
        if SIGNALS.take():
            return 'canceled'
        last = status['last']
        if last is not None and last.bag_path == bag_path:
            done = last.controller_states
            if done // max(1, samples // 10) != shown:
                shown = done // max(1, samples // 10)
                print(f'run_stepper: {done} of {samples} samples', file=sys.stderr,
                      flush=True)
            if last.closed:
                return 'done'
    return f'no end within {WALL_LIMIT_FACTOR:g} x the program and a minute'


def _report(program, bag_path: str, outcome: str, out, rate: float, wall_s: float) -> int:
    data = read_experiment(bag_path, ['/device_state', '/device_command'])
    states = data.topics.get('/device_state', {})
    commands = data.topics.get('/device_command', {})
    if not states or not commands:
        print(f'run_stepper: {outcome}; the bag {bag_path} holds no device state',
              file=sys.stderr)
        return 1
    # The program's time of each state: the sample its command played (a state dropped in
    # real time delays the program, it skips none of it).
    played = dict(zip(commands['sequence'].tolist(), commands['experiment_sample'].tolist()))
    times = [played[int(s)] / rate for s in states['sequence']]
    angles = [float(a) for a in states['angle']]
    outcomes = step_outcomes(program, times, angles)
    missed = [o for o in outcomes if not o.made]
    result = {
        'outcome': outcome, 'bag_path': bag_path,
        'steps': [{'step': o.step + 1, 'strip': o.strip, 'made': o.made,
                   'turned_deg': math.degrees(o.turned_rad),
                   'angle_deg': math.degrees(o.angle_rad)} for o in outcomes],
        'steps_made': len(outcomes) - len(missed), 'steps_planned': len(program.pushes),
        'final_angle_deg': math.degrees(angles[-1]),
        # From the first to the last message the recorder wrote [s]: simulated time over
        # it is the lockstep run's real-time factor.
        'wall_time_s': wall_s, 'simulated_s': (len(angles) - 1) / rate,
    }
    (out / 'result.json').write_text(json.dumps(result, indent=1) + '\n')
    from ..stepper_plots import plot_stepper_run  # matplotlib: only here
    plot_stepper_run(times, states['applied_voltage'], states['displacement'], angles,
                     out / 'stepper.png', f'{pathlib.Path(bag_path).name}: '
                     f"{result['steps_made']} of {len(program.pushes)} steps")
    for o in missed:
        print(f'run_stepper: missed step {o.step + 1} (strip {o.strip}): the shaft turned '
              f'{math.degrees(o.turned_rad):.1f} of 45 deg', file=sys.stderr)
    print(f"run_stepper: {outcome}: {result['steps_made']} of {len(program.pushes)} steps, "
          f"shaft at {result['final_angle_deg']:.1f} deg; bag {bag_path}")
    return 0 if outcome == 'done' and not missed and len(outcomes) == len(program.pushes) else 1


def main(argv=None):
    with writes_reported('run_stepper'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
