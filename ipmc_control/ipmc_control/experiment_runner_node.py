"""experiment_runner: runs one normal experiment end to end, as the action `run_experiment`.

1. rest: call the plant's reset service (`plant_reset_service`); on a real rig (service
   empty or absent) wait until the laser reading is still: the means of the two halves of
   the last `rest_window_s` differ by at most `rest_tolerance_m` (means, so that sensor
   noise does not count as motion);
2. arm the recorder (new bag under `bag_root`) and the controller for the same first sample;
3. play: feedback after every sample (samples done, error, J so far);
4. stop the recorder once every sample is in; result: id, bag, J (eq. 2.15), samples.
Cancel, or no sample for `sample_timeout_s`: the controller is stopped (0 V) and the bag
closed, so what was recorded stays readable.
"""
import datetime
import math
import subprocess
import time

import rclpy
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger
import yaml

from ipmc_interfaces.action import RunExperiment
from ipmc_interfaces.msg import ActuatorState, ControllerState
from ipmc_interfaces.srv import ResetPlant, StartExperiment, StartRecording, StopRecording
from ipmc_sim.ros_qos import SAMPLE_QOS as QOS
from ipmc_sim.ros_params import ParameterError, declare, fail_at_startup, reject_unknown_overrides

from .errors import ConfigError
from .messages import reference_from_msg
from .rest import at_rest

NODE_NAME = 'experiment_runner'


class ExperimentFailed(Exception):
    pass


def git_revision() -> str:
    try:
        rev = subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                             timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=no'],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return rev + ('-dirty' if dirty else '')
    except (OSError, subprocess.SubprocessError):
        return 'unknown'


class ExperimentRunnerNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        self.bag_root = d('bag_root', 'bags', 'directory the experiment bags go under')
        self.reset_name = d('plant_reset_service', 'plant_sim/reset', 'reset service of a '
                            'simulated plant; empty: wait for the rig to be at rest')
        self.rest_window_s = d('rest_window_s', 5.0, 'rest detection window [s]', 0.1, 600.0)
        self.rest_tolerance_m = d('rest_tolerance_m', 5e-6, 'largest drift of the mean '
                                  'reading across the window at rest [m]', 0.0, 1e-3)
        self.rest_timeout_s = d('rest_timeout_s', 120.0, 'longest wait for rest [s]',
                                1.0, 3600.0)
        self.start_margin_s = d('start_margin_s', 0.5, 'real-time mode: delay from arming '
                                'to the first sample [s]', 0.05, 10.0)
        self.sample_timeout_s = d('sample_timeout_s', 10.0, 'abort when no sample arrives '
                                  'for this long [s]', 0.1, 600.0)
        self.config_files = d('config_files', [''], 'parameter YAML files of this graph, '
                              'copied into every bag')
        reject_unknown_overrides(self)
        self.config_text = self._read_configs()
        self.revision = git_revision()

        group = ReentrantCallbackGroup()
        self.reset_client = (self.create_client(ResetPlant, self.reset_name, callback_group=group)
                             if self.reset_name else None)
        self.start_client = self.create_client(StartExperiment, 'controller/start_experiment',
                                               callback_group=group)
        self.stop_client = self.create_client(Trigger, 'controller/stop', callback_group=group)
        self.rec_start = self.create_client(StartRecording, 'recorder/start',
                                            callback_group=group)
        self.rec_stop = self.create_client(StopRecording, 'recorder/stop',
                                           callback_group=group)
        self.create_subscription(ControllerState, 'controller_state', self.on_controller_state,
                                 QOS, callback_group=group)
        self.create_subscription(ActuatorState, 'actuator_state', self.on_actuator_state, QOS,
                                 callback_group=group)
        self.latest_state = None
        self.readings = []               # (monotonic time, displacement), for rest detection
        self.active = None               # the running experiment's progress
        self.count = 0
        ActionServer(self, RunExperiment, 'run_experiment', self.execute,
                     cancel_callback=lambda _: CancelResponse.ACCEPT, callback_group=group)

    def _read_configs(self) -> str:
        texts = {}
        for path in self.config_files:
            if path:
                try:
                    with open(path) as f:
                        texts[path] = f.read()
                except OSError as err:
                    raise ParameterError(f"parameter 'config_files': cannot read {path}: "
                                         f"{err}") from err
        return texts

    # --- inputs -----------------------------------------------------------------------------
    def on_actuator_state(self, msg):
        self.latest_state = msg
        self.readings.append((time.monotonic(), msg.displacement))
        cutoff = time.monotonic() - self.rest_window_s
        while self.readings and self.readings[0][0] < cutoff:
            self.readings.pop(0)

    def on_controller_state(self, msg):
        run = self.active
        if run is None or msg.sequence < run['first'] or msg.sequence in run['seen']:
            return
        run['seen'].add(msg.sequence)
        run['sum_sq'] += msg.error ** 2
        run['saturated'] += int(msg.saturated)
        run['last_error'] = msg.error
        run['last_time'] = time.monotonic()
        done = len(run['seen'])
        if done % run['feedback_every'] and done != run['samples']:
            return
        feedback = RunExperiment.Feedback()
        feedback.samples_done = len(run['seen'])
        feedback.samples_total = run['samples']
        feedback.error_m = msg.error
        feedback.cost_j = run['sum_sq'] / (2 * len(run['seen']))
        run['goal'].publish_feedback(feedback)

    # --- the experiment ---------------------------------------------------------------------
    async def call(self, client, request, what: str, timeout_s: float = 5.0):
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise ExperimentFailed(f'{what}: service {client.srv_name} not available')
        return await client.call_async(request)

    async def execute(self, goal_handle):
        goal = goal_handle.request
        result = RunExperiment.Result()
        try:
            reference = reference_from_msg(goal.reference)
            if not (goal.duration_s > 0 and goal.sample_rate_hz > 0
                    and math.isfinite(goal.duration_s * goal.sample_rate_hz)):
                raise ConfigError(f"'duration_s' and 'sample_rate_hz' must be > 0, got "
                                  f"{goal.duration_s!r} s, {goal.sample_rate_hz!r} Hz")
            samples = int(round(goal.duration_s * goal.sample_rate_hz))
            self.count += 1
            stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%S')
            label = ''.join(c if c.isalnum() or c in '-_' else '_' for c in goal.label)
            experiment_id = f'{stamp}_{self.count:03d}' + (f'_{label}' if label else '')
            result.experiment_id = experiment_id
            first = await self.rest(goal.sample_rate_hz)
            bag = f'{self.bag_root}/{experiment_id}'
            metadata = yaml.safe_dump({
                'experiment_id': experiment_id, 'label': goal.label, 'git_revision': self.revision,
                'mode': goal.mode, 'gains': {'kp': goal.kp, 'ki': goal.ki, 'kd': goal.kd},
                'reference': {'kind': reference.kind, 'amplitude_m': reference.amplitude_m,
                              'hold_s': reference.hold_s, 'frequency_hz': reference.frequency_hz,
                              'levels_m': list(reference.levels_m)},
                'duration_s': goal.duration_s, 'sample_rate_hz': goal.sample_rate_hz,
                'samples': samples, 'first_sequence': first, 'config_files': self.config_text},
                sort_keys=False)
            rec = await self.call(self.rec_start, StartRecording.Request(
                bag_path=bag, metadata_yaml=metadata, first_sequence=first, samples=samples),
                'recorder')
            if not rec.accepted:
                raise ExperimentFailed(f'recorder refused: {rec.message}')
            result.bag_path = rec.message
            self.active = {'goal': goal_handle, 'first': first, 'samples': samples,
                           'seen': set(), 'sum_sq': 0.0, 'saturated': 0, 'last_error': 0.0,
                           'last_time': time.monotonic(),
                           # feedback at most ~10 times per experiment second
                           'feedback_every': max(1, int(goal.sample_rate_hz // 10))}
            start = StartExperiment.Request(samples=samples, sample_rate_hz=goal.sample_rate_hz,
                                            first_sequence=first, mode=goal.mode,
                                            kp=goal.kp, ki=goal.ki, kd=goal.kd)
            start.reference = goal.reference
            started = time.monotonic()
            armed = await self.call(self.start_client, start, 'controller')
            if not armed.accepted:
                await self.call(self.rec_stop, StopRecording.Request(timeout_s=0.0), 'recorder')
                raise ExperimentFailed(f'controller refused: {armed.message}')
            outcome = await self.wait_for_samples(goal_handle)
            result.wall_time_s = self.active['last_time'] - started
            stopped = await self.call(self.rec_stop, StopRecording.Request(timeout_s=5.0),
                                      'recorder')
            run, self.active = self.active, None
            done = len(run['seen'])
            result.samples_recorded = stopped.controller_states
            result.cost_j = run['sum_sq'] / (2 * done) if done else float('nan')
            result.saturated_fraction = run['saturated'] / done if done else 0.0
            if outcome != 'done':
                await self.call(self.stop_client, Trigger.Request(), 'controller')
            result.success = outcome == 'done' and stopped.complete
            result.message = (f'{outcome}: {done}/{samples} samples, recorder: '
                              f'{stopped.message}')
            if outcome == 'canceled':
                goal_handle.canceled()
            elif result.success:
                goal_handle.succeed()
            else:
                goal_handle.abort()
        except (ConfigError, ExperimentFailed) as err:
            self.active = None
            result.success, result.message = False, str(err)
            goal_handle.abort()
        self.get_logger().info(f'experiment {result.experiment_id}: {result.message}, '
                               f'J = {result.cost_j:.4g} m^2')
        return result

    async def rest(self, rate_hz: float) -> int:
        """Bring the plant to rest; returns the sequence of the experiment's first sample."""
        if self.reset_client is not None and self.reset_client.wait_for_service(timeout_sec=2.0):
            reply = await self.reset_client.call_async(ResetPlant.Request())
            if not reply.success:
                raise ExperimentFailed(f'plant reset failed: {reply.message}')
            if reply.lockstep:
                return reply.next_sequence
            return reply.next_sequence + math.ceil(self.start_margin_s * rate_hz)
        deadline = time.monotonic() + self.rest_timeout_s
        while time.monotonic() < deadline:
            if at_rest(self.readings, self.rest_window_s, self.rest_tolerance_m):
                return self.latest_state.sequence + math.ceil(self.start_margin_s * rate_hz)
            await self.sleep(0.1)
        raise ExperimentFailed(f'the rig did not come to rest within {self.rest_timeout_s:g} s '
                               f'(drift above {self.rest_tolerance_m:g} m)')

    async def wait_for_samples(self, goal_handle) -> str:
        run = self.active
        while len(run['seen']) < run['samples']:
            if goal_handle.is_cancel_requested:
                return 'canceled'
            if time.monotonic() - run['last_time'] > self.sample_timeout_s:
                return f'no sample for {self.sample_timeout_s:g} s'
            await self.sleep(0.01)
        return 'done'

    async def sleep(self, seconds: float):
        """Yield to the executor for `seconds` without blocking it."""
        future = rclpy.task.Future()
        timer = self.create_timer(seconds, lambda: future.done() or future.set_result(True))
        await future
        self.destroy_timer(timer)


def main(args=None):
    rclpy.init(args=args)
    try:
        node = ExperimentRunnerNode()
    except ParameterError as err:
        rclpy.try_shutdown()
        raise SystemExit(fail_at_startup(NODE_NAME, err))
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
