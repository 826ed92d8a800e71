"""Start real node processes of the rig graph for a test, and stop them all afterwards."""
import contextlib
import os
import pathlib
import signal
import subprocess
import threading
import time

import yaml

REPO = pathlib.Path(__file__).resolve().parents[1]
RUN = str(REPO / 'ros2_ws' / 'run.sh')
NODES = {'plant_sim': 'ipmc_sim', 'controller': 'ipmc_control', 'recorder': 'ipmc_control',
         'experiment_runner': 'ipmc_control'}


def experiment_config(tmp_path, name='experiment.yaml', base='pid_stairs_1mm.yaml',
                      **changes) -> pathlib.Path:
    """config/<base> merged with its base files into one file, `changes` = {node: {key:
    value}} applied (relative paths in it stay relative to the repo, the nodes' cwd)."""
    from ipmc_common.parameter_files import load_document
    doc = load_document(REPO / 'config' / base)
    for node, values in changes.items():
        doc.setdefault(node, {'ros__parameters': {}})['ros__parameters'].update(values)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def without_folder(folder: pathlib.Path, command):
    """`command` in a mount namespace of its own where `folder` is an empty tmpfs: the
    process cannot see what others write there (a lab PC far from the rig PC's disk)."""
    return ['unshare', '--mount', '--propagation', 'private', 'sh', '-c',
            'mount -t tmpfs none "$0" && exec "$@"', str(folder), *command]


def can_hide_folders() -> bool:
    probe = subprocess.run(without_folder(pathlib.Path('/tmp'), ['true']), capture_output=True)
    return probe.returncode == 0


class Graph:
    """The four nodes of the simulated rig (and the ift_supervisor with `supervisor=True`),
    each a process, on the test's ROS domain. Nodes named in `blind` run without sight of
    the bag folder (without_folder). With `emulator_args` (a list, possibly empty) the
    driver and the device emulator take plant_sim's place, as `rig.sh --emulate` does."""

    def __init__(self, config: pathlib.Path, workdir: pathlib.Path, supervisor=False,
                 blind=(), emulator_args=None):
        self.config, self.workdir = config, workdir
        self.logs = workdir / 'logs'
        self.logs.mkdir(parents=True, exist_ok=True)
        self.bags = workdir / 'bags'
        self.nodes = dict(NODES, **({'ift_supervisor': 'ipmc_control'} if supervisor else {}))
        self.emulator_args = emulator_args
        if emulator_args is not None:
            del self.nodes['plant_sim']
            self.nodes = {'driver': 'ipmc_driver', **self.nodes}
        self.blind = set(blind)
        self.procs = {}

    def start(self, exe: str):
        from ipmc_common.parameter_files import file_chain
        chain = [str(f) for f in file_chain(self.config)]    # as rig.sh passes them
        extra = {'experiment_runner': ['-p', f'bag_root:={self.bags}',
                                       '-p', f'config_files:=[{",".join(chain)}]'],
                 'ift_supervisor': ['-p', f'state_dir:={self.workdir / "ift_state"}'],
                 'driver': ['-p', f'port:={self.workdir / "rig.pty"}']}
        if self.emulator_args is not None:      # a real rig: no reset, wait for rest
            extra['experiment_runner'] += ['-p', "plant_reset_service:=''"]
        command = [RUN, self.nodes[exe], exe, '--ros-args',
                   *[arg for f in chain for arg in ('--params-file', f)], *extra.get(exe, [])]
        if exe in self.blind:
            self.bags.mkdir(parents=True, exist_ok=True)
            command = without_folder(self.bags, command)
        self.procs[exe] = subprocess.Popen(
            command, stdout=open(self.logs / f'{exe}.log', 'a'), stderr=subprocess.STDOUT,
            cwd=REPO, start_new_session=True)

    def wait_for(self, *nodes):
        done = subprocess.run([RUN, 'ipmc_control', 'wait_for_graph', *nodes, '--timeout', '30'],
                              capture_output=True, text=True, cwd=REPO)
        if done.returncode != 0:
            raise RuntimeError(f'graph did not come up: {done.stderr}\n{self.log_tails()}')

    def start_emulator(self):
        pty = self.workdir / 'rig.pty'
        self.procs['device_emulator'] = subprocess.Popen(
            [RUN, 'ipmc_sim', 'device_emulator', '--config', str(self.config), '--link',
             str(pty), *self.emulator_args], stdout=open(self.logs / 'device_emulator.log', 'a'),
            stderr=subprocess.STDOUT, cwd=REPO, start_new_session=True)
        deadline = time.monotonic() + 30
        while not pty.exists() and time.monotonic() < deadline:
            time.sleep(0.05)

    def lifecycle(self, *transitions):
        return subprocess.run([RUN, 'ipmc_driver', 'driver_lifecycle', *transitions],
                              capture_output=True, text=True, cwd=REPO, timeout=60)

    def __enter__(self):
        if self.emulator_args is not None:
            self.start_emulator()
        for exe in self.nodes:
            self.start(exe)
        try:
            self.wait_for(*self.nodes)
            if self.emulator_args is not None:
                done = self.lifecycle('configure', 'activate')
                if done.returncode != 0:
                    raise RuntimeError(f'driver did not activate: {done.stderr}')
        except RuntimeError:
            self.__exit__()
            raise
        return self

    def client(self, exe: str, *args, timeout=300, blind=False):
        """Run one of the rig's CLIs (run_experiment, tune) with this graph's config;
        `blind`: without sight of the bag folder."""
        command = [RUN, 'ipmc_control', exe, '--config', str(self.config), *args]
        if blind:
            self.bags.mkdir(parents=True, exist_ok=True)
            command = without_folder(self.bags, command)
        return subprocess.run(command, capture_output=True, text=True, cwd=REPO,
                              timeout=timeout, env=dict(os.environ, MPLBACKEND='Agg'))

    def run_experiment(self, out: pathlib.Path, timeout=120):
        return self.client('run_experiment', '--out', str(out), timeout=timeout)

    def log_tails(self) -> str:
        return '\n'.join(f'--- {p.name}\n' + ''.join(p.read_text().splitlines(True)[-5:])
                         for p in sorted(self.logs.glob('*.log')))

    def __exit__(self, *exc):
        for proc in self.procs.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        deadline = time.monotonic() + 10
        for proc in self.procs.values():
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


@contextlib.contextmanager
def spinning(node):
    """The node's callbacks run on a thread of their own inside the block (a listener
    while a replay or another process publishes)."""
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(0.05)
                                               for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        yield
    finally:
        stop.set()
        spinner.join()


def record_stairs(tmp: pathlib.Path) -> dict:
    """The chapter's 60 s, 1 mm PID stair step (config/pid_stairs_1mm.yaml) run by the live
    graph in lockstep; returns the runner's result.json."""
    import json
    with Graph(REPO / 'config' / 'pid_stairs_1mm.yaml', tmp) as graph:
        done = graph.run_experiment(tmp / 'out')
        logs = graph.log_tails()
    assert done.returncode == 0, done.stdout + done.stderr + logs
    return json.loads((tmp / 'out' / 'result.json').read_text())


def send_stairs_goal(node, duration_s: float, hold_s: float, label: str, on_feedback):
    """Send the chapter's PID stair step (1 mm, initial gains) to the experiment runner from
    a test's own rclpy node; returns the accepted goal handle."""
    import rclpy
    from rclpy.action import ActionClient

    from ipmc_control.messages import reference_to_msg
    from ipmc_control.reference import Reference
    from ipmc_interfaces.action import RunExperiment

    client = ActionClient(node, RunExperiment, 'run_experiment')
    assert client.wait_for_server(timeout_sec=20)
    goal = RunExperiment.Goal(duration_s=duration_s, sample_rate_hz=10.0, mode='pid',
                              kp=1000.0, ki=500.0, kd=0.0, label=label)
    reference_to_msg(Reference('stairs', 1e-3, hold_s), goal.reference)
    sent = client.send_goal_async(goal, feedback_callback=on_feedback)
    rclpy.spin_until_future_complete(node, sent, timeout_sec=20)
    assert sent.result() is not None and sent.result().accepted
    return sent.result()
