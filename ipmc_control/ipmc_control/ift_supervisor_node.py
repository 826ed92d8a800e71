"""ift_supervisor: tunes the PID on the rig by IFT, as the action `~/tune` (Tune.action).

A thin adapter around tuning.Tuner: every experiment the tuner asks for goes to the
experiment runner's `run_experiment` action (normal and gradient experiments alike, each
in its own bag); the samples come back in the action's result (ExperimentSamples), so the
supervisor needs no access to the disk the bags are on. Before the first experiment the
controller's own parameters (rate, output limits, derivative form and filter) are read, so
the IFT filters are those of the controller actually in the loop.

The session state is saved after every iteration (`state_dir`/<label>.json, or the goal's
state_file); a goal matching a saved state resumes there. Cancel: the running experiment is
cancelled (the runner stops the controller: 0 V) and the state stays as last saved.
"""
import math
import pathlib
import threading
import time
from typing import Tuple

from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.action import ActionClient, ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

from ipmc_common.ros.node import destroy_with_waitables, run_node
from ipmc_common.ros.params import declare_settings, reject_unknown_overrides
from ipmc_interfaces.action import RunExperiment, Tune
from ipmc_interfaces.msg import ExperimentSamples

from .errors import ConfigError
from .loop_record import LoopRecord
from .messages import record_from_msg, record_to_msg, reference_to_msg, tune_spec_from_goal
from .node_settings import SUPERVISOR_SETTINGS
from .online import run_online
from .pid import PidConfig, config_from_parameters
from .ros_calls import CallFailed, call_service
from .signals import micro_label
from .tuning import Tuner, TuningStopped
from .tuning_state import load_state, save_state

NODE_NAME = 'ift_supervisor'
CONTROLLER_PARAMETERS = ('rate_hz', 'output_min_v', 'output_max_v', 'anti_windup',
                         'tracking_time_s', 'derivative_filter_s', 'derivative_on',
                         'report_lag_samples', 'measured_signal')


class Cancelled(Exception):
    pass


class RunnerVanished(CallFailed):
    """The experiment runner left the graph while an experiment ran."""


SLICE_S = 0.02      # the tuning thread looks at cancel and the runner this often [s]
VANISHED_S = 0.5    # a runner missing from the graph this long is gone [s]


class IftSupervisorNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        p = declare_settings(self, SUPERVISOR_SETTINGS)
        self.state_dir = pathlib.Path(p['state_dir'])
        self.controller, self.timeout_s = p['controller_node'], p['experiment_timeout_s']
        reject_unknown_overrides(self)
        group = ReentrantCallbackGroup()
        # The experiment runner's client lives on a node of its own, spun only by the
        # tuning thread that sends the goals: rclpy 7.1.6's ActionClient drops a goal
        # response that another executor thread takes before send_goal_async has recorded
        # the request (ros2/rclpy#1123, fixed after this release).
        self.client_node = rclpy.create_node(f'{NODE_NAME}_runner_client',
                                             context=self.context)
        self.client_executor = SingleThreadedExecutor(context=self.context)
        self.client_executor.add_node(self.client_node)
        self.runner = ActionClient(self.client_node, RunExperiment, 'run_experiment')
        self.params = self.create_client(GetParameters, f'{self.controller}/get_parameters',
                                         callback_group=group)
        self.stop_client = self.create_client(Trigger, f'{self.controller}/stop',
                                              callback_group=group)
        self.busy = threading.Lock()
        ActionServer(self, Tune, '~/tune', self.execute, callback_group=group,
                     cancel_callback=lambda _: CancelResponse.ACCEPT)

    def controller_config(self) -> Tuple[PidConfig, str]:
        """The controller's PID configuration, and the signal it measures (the unit of the
        session's target, J and gains)."""
        reply = call_service(self.params, GetParameters.Request(
            names=list(CONTROLLER_PARAMETERS)), 'controller parameters')
        get = {}
        for name, value in zip(CONTROLLER_PARAMETERS, reply.values):
            field = {ParameterType.PARAMETER_DOUBLE: 'double_value',
                     ParameterType.PARAMETER_INTEGER: 'integer_value',
                     ParameterType.PARAMETER_STRING: 'string_value'}.get(value.type)
            if field is None:
                raise ConfigError(f"the controller '{self.controller}' has no parameter "
                                  f"'{name}'")
            get[name] = getattr(value, field)
        if len(get) != len(CONTROLLER_PARAMETERS):
            raise ConfigError(f"the controller '{self.controller}' did not report its "
                              'parameters')
        signal = get.pop('measured_signal')
        return config_from_parameters(get), signal

    def execute(self, goal_handle):
        result = Tune.Result()
        if not self.busy.acquire(blocking=False):
            result.message = 'another tuning session is running'
            goal_handle.abort()
            return result
        try:
            self._tune(goal_handle, result)
        finally:
            self.busy.release()
        self.get_logger().info(f'tuning: {result.message}')
        return result

    def _tune(self, goal_handle, result):
        goal, bags = goal_handle.request, []
        try:
            config, signal = self.controller_config()
            spec = tune_spec_from_goal(goal, signal)
            if config.derivative_on != 'error':
                raise ConfigError(f"the controller's 'derivative_on' is "
                                  f"{config.derivative_on!r}: IFT (eq. 2.20) tunes the 1-DOF "
                                  "PID, set it to 'error'")
            def run(request):
                return self._experiment(goal_handle, spec, request, bags)
            if spec.online_every:
                self._online(goal_handle, spec, config, run, bags, result)
                return
            name = spec.label or f'target_{micro_label(spec.settings.target_m, spec.settings.unit)}'
            path = pathlib.Path(spec.state_file or self.state_dir / f'{name}.json')
            result.state_file = str(path)
            state = load_state(path)
            tuner = Tuner(spec.settings, config, state)
            start = tuner.state
            note = (f'resuming {path} at iteration {start.iteration}' if state is not None
                    else f'new session, state in {path}')
            self.get_logger().info(note)
            # Where the session starts (a resumed one is not at the goal's initial gains).
            goal_handle.publish_feedback(Tune.Feedback(
                iteration=start.iteration, phase='start', experiments_done=0,
                kp=start.gains.kp, ki=start.gains.ki, kd=start.gains.kd, message=note))
            state = tuner.run(run, save=lambda s: save_state(path, s),
                              report=lambda event: self._feedback(goal_handle, event,
                                                                  tuner.state.bags))
        except RunnerVanished as err:
            result.message = str(err)
            self.stop_controller()
            goal_handle.abort()
            return
        except (ConfigError, TuningStopped, CallFailed) as err:
            result.message = str(err)
            goal_handle.abort()
            return
        except Cancelled:
            result.message = ('cancelled' if spec.online_every else
                              'cancelled; the state file keeps the last completed iteration')
            result.bag_paths = bags
            goal_handle.canceled()
            return
        runs = state.history + [state.final]
        for k in ('kp', 'ki', 'kd'):
            setattr(result, k, [getattr(run.gains, k) for run in runs])
            setattr(result, f'final_{k}', getattr(state.final.gains, k))
        result.cost_j = [run.cost_j for run in runs]
        result.final_cost_j = state.final.cost_j
        result.iterations = [record_to_msg(run.normal, ExperimentSamples()) for run in runs]
        result.improvement_percent = tuner.table_row()['improvement_percent']
        result.bag_paths = state.bags          # those before a resume too
        result.success = True
        lam, unit = spec.settings.effort_weight, spec.settings.unit
        criterion = f'J + lambda u^2 (lambda {lam:g} {unit}^2/V^2)' if lam else 'J'
        result.message = (f'{len(state.history)} iterations: {criterion} {result.cost_j[0]:.4g} '
                          f'-> {result.final_cost_j:.4g} {unit}^2 '
                          f'({result.improvement_percent:.1f}%)')
        goal_handle.succeed()

    def _online(self, goal_handle, spec, config, run, bags, result):
        """Online IFT: every k-th period of normal operation is a gradient experiment."""
        def report(period):
            fb = Tune.Feedback(iteration=len(result.period_kind), phase=period.kind,
                               experiments_done=len(bags), cost_j=period.cost_vs_reference,
                               kp=period.gains.kp, ki=period.gains.ki, kd=period.gains.kd,
                               message=period.note)
            result.period_kind.append(period.kind)
            result.period_cost_j.append(period.cost_vs_reference)
            goal_handle.publish_feedback(fb)
        online = run_online(spec.settings, config, run, spec.online_periods,
                            spec.online_every, report)
        # The gains of the last normal period: a step after it is not yet tried.
        normal = [p for p in online.periods if p.kind == 'normal']
        for k in ('kp', 'ki', 'kd'):
            setattr(result, k, [getattr(p.gains, k) for p in normal])
            setattr(result, f'final_{k}', getattr(normal[-1].gains, k))
        result.cost_j = [p.cost_vs_reference for p in normal]
        result.final_cost_j = normal[-1].cost_vs_reference
        result.improvement_percent = 100.0 * (1.0 - result.final_cost_j / result.cost_j[0])
        result.online_deviation_percent = online.deviation_percent
        result.bag_paths = bags
        result.success = True
        result.message = (f'online, one period in {spec.online_every} of '
                          f'{spec.online_periods} a gradient experiment: J of the normal '
                          f'periods {result.cost_j[0]:.4g} -> {result.final_cost_j:.4g} '
                          f'{spec.settings.unit}^2; '
                          f'J over the whole run {online.deviation_percent:.0f}% above that '
                          'of the normal periods alone')
        goal_handle.succeed()

    def _experiment(self, goal_handle, spec, request, bags) -> LoopRecord:
        s = spec.settings
        goal = RunExperiment.Goal(duration_s=s.duration_s, sample_rate_hz=s.sample_rate_hz,
                                  mode='pid', kp=request.gains.kp, ki=request.gains.ki,
                                  kd=request.gains.kd,
                                  label=f'{spec.label}_{request.label}' if spec.label
                                  else request.label)
        reference_to_msg(request.reference, goal.reference)
        if not self.runner.wait_for_server(timeout_sec=10.0):
            raise CallFailed('no experiment_runner answers run_experiment')
        # The runner takes one experiment at a time: one still running (say, sent by a
        # supervisor that was killed) is waited for.
        deadline = time.monotonic() + self.timeout_s
        while True:
            sent = self.runner.send_goal_async(goal)
            if not self.spin_until(sent, 10.0):
                raise CallFailed('the experiment runner did not answer the experiment goal')
            if sent.result().accepted:
                break
            if time.monotonic() > deadline or goal_handle.is_cancel_requested:
                raise CallFailed('the experiment runner stayed busy')
            time.sleep(0.2)
        handle = sent.result()
        done = handle.get_result_async()
        start, missing_since = time.monotonic(), None
        while not self.spin_until(done, SLICE_S):
            if goal_handle.is_cancel_requested:
                self.spin_until(handle.cancel_goal_async(), 5.0)
                self.spin_until(done, 15.0)
                if done.done() and done.result().result.bag_path:
                    bags.append(done.result().result.bag_path)
                raise Cancelled()
            if self.runner.server_is_ready():
                missing_since = None
            elif time.monotonic() - (missing_since or time.monotonic()) > VANISHED_S:
                raise RunnerVanished(f'the experiment runner vanished during experiment '
                                     f'{request.label}: controller stopped (0 V)')
            else:
                missing_since = missing_since or time.monotonic()
            if time.monotonic() - start > self.timeout_s:
                raise CallFailed(f'experiment {request.label} gave no result in '
                                 f'{self.timeout_s:g} s')
        outcome = done.result().result
        if outcome.bag_path:
            bags.append(outcome.bag_path)
        if not outcome.success:
            raise TuningStopped(f'experiment {request.label} failed: {outcome.message}')
        return record_from_msg(outcome.samples, outcome.bag_path)

    def stop_controller(self):
        """0 V from the controller directly (the runner that would have done it is gone)."""
        try:
            call_service(self.stop_client, Trigger.Request(), 'controller stop', 2.0)
        except CallFailed as err:
            self.get_logger().error(f'{err}: the actuator watchdog holds 0 V')

    def spin_until(self, future, timeout_s: float) -> bool:
        """Serve the runner client (from the tuning thread only) until `future` is done."""
        self.client_executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        return future.done()

    def destroy_node(self):
        self.client_executor.shutdown()
        destroy_with_waitables(self.client_node)      # the runner's ActionClient too
        return super().destroy_node()

    def _feedback(self, goal_handle, event, bags):
        fb = Tune.Feedback(iteration=event.iteration, phase=event.phase,
                           experiments_done=len(bags), kp=event.gains.kp, ki=event.gains.ki,
                           kd=event.gains.kd, gradient=list(event.gradient),
                           message=event.message)
        fb.cost_j = event.cost_j if math.isfinite(event.cost_j) else 0.0
        goal_handle.publish_feedback(fb)


def main(args=None):
    run_node(IftSupervisorNode, NODE_NAME, args, threads=3)
