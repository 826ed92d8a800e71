"""experiment_runner: runs one normal experiment end to end, as the action `run_experiment`.

1. rest: call the plant's reset service (`plant_reset_service`); on a real rig (service
   empty or absent) wait until the laser reading is still: the means of the two halves of
   the last `rest_window_s` differ by at most `rest_tolerance_m` (means, so that sensor
   noise does not count as motion);
2. arm the recorder (new bag under `bag_root`) and the controller for the same first sample;
3. play: the recorder's status topic (samples, J so far, latest error) is the feedback,
   ~10 Hz;
4. the recorder closes the bag once every sample is in; its stop service then gives the
   samples it wrote. Result: id, bag, J (eq. 2.15) over the recorded samples, counts, wall
   time, and the samples themselves (ExperimentSamples), so a client far from the
   recorder's disk has everything the bag has of the loop.
Cancel, or no new sample for `sample_timeout_s`: the controller is stopped (0 V) and the
bag closed, so what was recorded stays readable. A recorder that falls silent (no status for
`recorder_timeout_s`: killed, hung) stops the experiment too (0 V): nothing unrecorded is
played, and the result names the bag it left and the command that recovers it.

The action runs in its own thread (MultiThreadedExecutor, reentrant group) and waits on
events, so service replies and the executor keep running meanwhile; nothing spins.
"""
import datetime
import math
import subprocess
import threading
import time

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from std_srvs.srv import Trigger
import yaml

from ipmc_common.ros.node import run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_common.ros.qos import SAMPLE_QOS, STATUS_QOS
from ipmc_interfaces.action import RunExperiment
from ipmc_interfaces.msg import ActuatorState, RecorderStatus
from ipmc_interfaces.srv import ResetPlant, StartExperiment, StartRecording, StopRecording

from .errors import ConfigError
from .messages import reference_from_msg
from .node_settings import RUNNER_SETTINGS
from .rest import at_rest
from .ros_calls import CallFailed, call_service

NODE_NAME = 'experiment_runner'
WAKE_S = 0.05     # longest wait between looks at cancel and the sample timeout [s]
RECORDER_LOST = 'the recorder stopped answering'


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
        p = declare_settings(self, RUNNER_SETTINGS)
        self.bag_root, self.reset_name = p['bag_root'], p['plant_reset_service']
        self.rest_window_s, self.rest_tolerance_m = p['rest_window_s'], p['rest_tolerance_m']
        self.rest_timeout_s, self.start_margin_s = p['rest_timeout_s'], p['start_margin_s']
        self.sample_timeout_s, self.config_files = p['sample_timeout_s'], p['config_files']
        self.recorder_timeout_s = p['recorder_timeout_s']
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
        self.rec_stop = self.create_client(StopRecording, 'recorder/stop', callback_group=group)
        self.group = group
        self.status, self.status_changed = None, threading.Event()
        self.followed = None             # the last status taken in by follow()
        self.create_subscription(RecorderStatus, 'recorder/status', self.on_status, STATUS_QOS,
                                 callback_group=group)
        self.readings = []               # (monotonic time, displacement), for rest detection
        self.latest_sequence = None
        self.rest_subscription = None    # only when rest must be detected (a real rig)
        if not self.reset_name:
            self.watch_rest()
        self.count = 0
        # One experiment at a time: a goal that arrives while one runs is rejected.
        self.busy, self.busy_lock = False, threading.Lock()
        ActionServer(self, RunExperiment, 'run_experiment', self.execute,
                     goal_callback=self.on_goal, cancel_callback=self.on_cancel,
                     callback_group=group)

    def on_goal(self, goal):
        with self.busy_lock:
            if self.busy:
                self.get_logger().warning('experiment refused: another one is running')
                return GoalResponse.REJECT
            self.busy = True
            return GoalResponse.ACCEPT

    def _read_configs(self) -> dict:
        texts = {}
        for path in self.config_files:
            if path:
                try:
                    with open(path) as f:
                        texts[path] = f.read()
                except OSError as err:
                    raise ConfigError(f"parameter 'config_files': cannot read {path}: "
                                         f"{err}") from err
        return texts

    def on_cancel(self, _):
        self.status_changed.set()          # wake the experiment's thread now, not at WAKE_S
        return CancelResponse.ACCEPT

    def on_status(self, msg):
        self.status = msg
        self.status_changed.set()

    def watch_rest(self):
        if self.rest_subscription is None:
            self.rest_subscription = self.create_subscription(
                ActuatorState, 'actuator_state', self.on_actuator_state, SAMPLE_QOS,
                callback_group=self.group)

    def on_actuator_state(self, msg):
        now = time.monotonic()
        self.latest_sequence = msg.sequence
        self.readings.append((now, msg.displacement))
        while self.readings and self.readings[0][0] < now - self.rest_window_s:
            self.readings.pop(0)

    def call(self, client, request, what: str, timeout_s: float = 10.0, attempts: int = 1):
        try:
            return call_service(client, request, what, timeout_s, attempts)
        except CallFailed as err:
            raise ExperimentFailed(str(err)) from err

    def execute(self, goal_handle):
        try:
            return self._execute(goal_handle)
        finally:
            with self.busy_lock:
                self.busy = False

    def _execute(self, goal_handle):
        goal = goal_handle.request
        result = RunExperiment.Result(cost_j=float('nan'))    # NaN until a J is known
        controller_armed, recording = False, ''

        try:
            reference = reference_from_msg(goal.reference)
            if not (goal.duration_s > 0 and goal.sample_rate_hz > 0
                    and math.isfinite(goal.duration_s * goal.sample_rate_hz)):
                raise ConfigError(f"'duration_s' and 'sample_rate_hz' must be > 0, got "
                                  f"{goal.duration_s!r} s, {goal.sample_rate_hz!r} Hz")
            samples = int(round(goal.duration_s * goal.sample_rate_hz))
            self.count += 1
            now = datetime.datetime.now(datetime.timezone.utc)
            stamp = now.strftime('%Y%m%dT%H%M%S')
            label = ''.join(c if c.isalnum() or c in '-_' else '_' for c in goal.label)
            result.experiment_id = f'{stamp}_{self.count:03d}' + (f'_{label}' if label else '')
            first = self.rest(goal.sample_rate_hz)
            metadata = yaml.safe_dump({
                'experiment_id': result.experiment_id, 'label': goal.label,
                'started_at': now.isoformat(timespec='milliseconds'),   # wall clock, UTC
                'git_revision': self.revision, 'mode': goal.mode,
                'gains': {'kp': goal.kp, 'ki': goal.ki, 'kd': goal.kd},
                'reference': reference.as_dict(),
                'duration_s': goal.duration_s, 'sample_rate_hz': goal.sample_rate_hz,
                'samples': samples, 'first_sequence': first, 'config_files': self.config_text},
                sort_keys=False)
            rec = self.call(self.rec_start, StartRecording.Request(
                bag_path=f'{self.bag_root}/{result.experiment_id}', metadata_yaml=metadata,
                first_sequence=first, samples=samples), 'recorder', attempts=2)
            if not rec.accepted:
                raise ExperimentFailed(f'recorder refused: {rec.message}')
            recording = rec.message             # the bag's path, as the recorder names it
            start = StartExperiment.Request(samples=samples, sample_rate_hz=goal.sample_rate_hz,
                                            first_sequence=first, mode=goal.mode,
                                            kp=goal.kp, ki=goal.ki, kd=goal.kd)
            start.reference = goal.reference
            armed = self.call(self.start_client, start, 'controller')
            if not armed.accepted:
                raise ExperimentFailed(f'controller refused: {armed.message}')
            controller_armed = True
            outcome = self.follow(goal_handle, samples, recording)
        except (ConfigError, ExperimentFailed) as err:
            outcome = str(err)
        if outcome != 'done' and controller_armed:
            # 0 V whatever went wrong (best effort: report, do not raise).
            try:
                self.call(self.stop_client, Trigger.Request(), 'controller')
            except ExperimentFailed as err:
                self.get_logger().error(str(err))
        status = None
        if outcome.startswith(RECORDER_LOST):
            # Nobody is left to close the bag (bag_recover will): the last status says what
            # was written.
            status = self.status if self.status and self.status.bag_path == recording else None
            result.bag_path = recording
        elif recording:
            # The bag closed by itself when done; otherwise it is closed now. Either way the
            # reply holds what was written, samples included.
            try:
                status = self.call(self.rec_stop, StopRecording.Request(force=outcome != 'done'),
                                   'recorder')
            except ExperimentFailed as err:
                self.get_logger().error(str(err))
        if status is not None:
            result.bag_path = status.bag_path
            result.cost_j = status.cost_j
            result.samples_recorded = status.controller_states
            result.saturated_fraction = status.saturated_fraction
            result.wall_time_s = status.wall_time_s
            if isinstance(status, StopRecording.Response):   # a status message has no samples
                result.samples = status.samples
        result.success = outcome == 'done' and status is not None and status.complete
        result.message = outcome if status is None or outcome.startswith(RECORDER_LOST) else (
            f'{outcome}: {status.controller_states} samples, recorder: {status.message}')
        if outcome == 'canceled':
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        self.get_logger().info(f'experiment {result.experiment_id}: {result.message}, '
                               f'J = {result.cost_j:.4g} (m^2, or rad^2 on a joint)')
        return result

    def follow(self, goal_handle, samples: int, bag_path: str) -> str:
        """Follow the recorder's status until the bag is closed: 'done', 'canceled' or why
        the experiment stopped."""
        last_count, last_change = -1, time.monotonic()
        last_heard = time.monotonic()
        while True:
            self.status_changed.wait(WAKE_S)
            self.status_changed.clear()
            status = self.status
            if status is not None and status.bag_path == bag_path:
                if status is not self.followed:
                    self.followed, last_heard = status, time.monotonic()
                if status.controller_states != last_count:
                    last_count, last_change = status.controller_states, time.monotonic()
                    goal_handle.publish_feedback(RunExperiment.Feedback(
                        samples_done=status.controller_states, samples_total=samples,
                        error_m=status.last_error_m, cost_j=status.cost_j))
                if status.closed:
                    return 'done'
            if goal_handle.is_cancel_requested:
                return 'canceled'
            if time.monotonic() - last_heard > self.recorder_timeout_s:
                return (f'{RECORDER_LOST} (no status for {self.recorder_timeout_s:g} s): '
                        f'stopped at 0 V; what it wrote is in {bag_path}, recover it with: '
                        f'ros2_ws/run.sh ipmc_recordings bag_recover {bag_path}')
            if time.monotonic() - last_change > self.sample_timeout_s:
                return f'no sample for {self.sample_timeout_s:g} s'

    def rest(self, rate_hz: float) -> int:
        """Bring the plant to rest; returns the sequence of the experiment's first sample."""
        if self.reset_client is not None and self.reset_client.wait_for_service(timeout_sec=2.0):
            reply = self.call(self.reset_client, ResetPlant.Request(), 'plant reset')
            if not reply.success:
                raise ExperimentFailed(f'plant reset failed: {reply.message}')
            if reply.lockstep:
                return reply.next_sequence
            return reply.next_sequence + math.ceil(self.start_margin_s * rate_hz)
        self.watch_rest()
        deadline = time.monotonic() + self.rest_timeout_s
        while not at_rest(list(self.readings), self.rest_window_s, self.rest_tolerance_m):
            if time.monotonic() > deadline:
                raise ExperimentFailed(f'the rig did not come to rest within '
                                       f'{self.rest_timeout_s:g} s (drift above '
                                       f'{self.rest_tolerance_m:g} m)')
            time.sleep(0.1)
        return self.latest_sequence + math.ceil(self.start_margin_s * rate_hz)


def main(args=None):
    run_node(ExperimentRunnerNode, NODE_NAME, args, threads=2)


if __name__ == '__main__':
    main()
