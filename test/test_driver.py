"""The lifecycle driver against the device emulator on a pseudo-terminal, over DDS: every
unsafe case (non-finite, stale, over-limit command, deactivate) ends at 0 V on the device."""
import math
import os
import signal
import subprocess
import time

from graph import REPO, RUN
import pytest
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ipmc_common.ros.node import destroy_with_waitables

RATE_HZ = 10.0
WATCHDOG_PERIODS = 5   # 0.5 s: generous for a loaded test machine, still well inside a test
SLEW_V_PER_S = 20.0   # V/s: a 5 V swing takes 0.25 s, several samples at 10 Hz


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('driver')
    pty = tmp / 'rig.pty'
    emulator = subprocess.Popen([RUN, 'ipmc_sim', 'device_emulator', '--config',
                                 str(REPO / 'config' / 'pid_stairs_1mm.yaml'), '--link', str(pty)],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                cwd=REPO, start_new_session=True)
    assert emulator.stdout.readline().startswith('/dev/'), 'emulator did not start'
    log = open(tmp / 'driver.log', 'w')
    driver = subprocess.Popen([RUN, 'ipmc_driver', 'driver', '--ros-args', '-p', f'port:={pty}',
                               '-p', f'rate_hz:={RATE_HZ}',
                               '-p', f'watchdog_periods:={WATCHDOG_PERIODS}',
                               '-p', 'hard_limit_v:=2.5', '-p', 'clamp_v:=2.5',
                               '-p', f'slew_rate_v_per_s:={SLEW_V_PER_S}'],
                              stdout=log, stderr=subprocess.STDOUT, cwd=REPO,
                              start_new_session=True)
    lifecycle = subprocess.run([RUN, 'ipmc_driver', 'driver_lifecycle', 'configure', 'activate'],
                               capture_output=True, text=True, cwd=REPO, timeout=60)
    if lifecycle.returncode != 0:
        for proc in (driver, emulator):
            os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail(lifecycle.stderr + (tmp / 'driver.log').read_text())
    rclpy.init()
    node = rclpy.create_node('driver_test')
    from ipmc_interfaces.msg import ActuatorState, VoltageCommand
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    states = []
    node.create_subscription(ActuatorState, 'actuator_state', states.append, qos)
    pub = node.create_publisher(VoltageCommand, 'voltage_command', qos)
    deadline = time.monotonic() + 20
    while len(states) < 5 and time.monotonic() < deadline:   # discovery, then samples flow
        rclpy.spin_once(node, timeout_sec=0.05)
    assert len(states) >= 5, (tmp / 'driver.log').read_text()

    class Rig:
        log_path = tmp / 'driver.log'

        def drive(self, voltage, seconds, every=0.02):
            """Command `voltage` every `every` s (None: send nothing) for `seconds`; returns
            the applied voltages the device reported meanwhile."""
            states.clear()
            end, next_send = time.monotonic() + seconds, 0.0
            while time.monotonic() < end:
                if voltage is not None and time.monotonic() >= next_send:
                    pub.publish(VoltageCommand(voltage=voltage))
                    next_send = time.monotonic() + every
                rclpy.spin_once(node, timeout_sec=0.005)
            return [s.applied_voltage for s in states]

        def lifecycle(self, *transitions):
            return subprocess.run([RUN, 'ipmc_driver', 'driver_lifecycle', *transitions],
                                  capture_output=True, text=True, cwd=REPO, timeout=60)

        pty_path = pty
    try:
        yield Rig()
    finally:
        destroy_with_waitables(node)
        rclpy.try_shutdown()
        for proc in (driver, emulator):       # never leave a process behind
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        for proc in (driver, emulator):
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def test_driver_applies_commands_within_the_clamp(rig):
    applied = rig.drive(1.0, 1.5)
    assert len(applied) > 10 and applied[-1] == pytest.approx(1.0)
    # 5 V is over the 2.5 V hard limit: the device never sees more than 2.5 V.
    applied = rig.drive(5.0, 1.5)
    assert max(applied) == pytest.approx(2.5) and applied[-1] == pytest.approx(2.5)
    # Slew: 2.5 V to -2.5 V at 20 V/s takes 0.25 s, so the device passes through
    # intermediate voltages (the exact per-tick limit is tested on a hand-driven clock in
    # ipmc_driver/test; this VM's scheduler stalls make per-tick timing unfit for a test).
    applied = rig.drive(-2.5, 1.5)
    assert applied[-1] == pytest.approx(-2.5)
    assert any(-2.5 < v < 2.5 for v in applied)
    assert max(abs(b - a) for a, b in zip(applied, applied[1:])) < 5.0


def test_non_finite_command_gives_zero(rig):
    rig.drive(1.0, 0.5)
    applied = rig.drive(math.nan, 1.0)
    assert applied[-1] == 0.0
    assert 'non-finite voltage command' in rig.log_path.read_text()


def test_stale_command_gives_zero(rig):
    assert rig.drive(1.5, 0.5)[-1] == pytest.approx(1.5)
    applied = rig.drive(None, 1.5)        # 5 periods at 10 Hz: 0.5 s, then slew to 0
    assert applied[-1] == 0.0
    assert 'watchdog holds 0 V' in rig.log_path.read_text()


def test_deactivate_sets_zero_on_the_device(rig):
    assert rig.drive(2.0, 0.5)[-1] == pytest.approx(2.0)
    done = rig.lifecycle('deactivate', 'cleanup')
    assert done.returncode == 0, done.stderr
    # The driver has let go of the port: ask the device itself what it applies.
    import serial
    with serial.Serial(str(rig.pty_path), 115200, timeout=1.0) as port:
        port.write(b'READ\n')
        answer = port.readline().decode().split()
    assert answer[0] == 'MEAS' and float(answer[3]) == 0.0


# The tests below start a driver of their own while the module's rig fixture may still run
# one: they use a ROS domain of their own.
OWN_DOMAIN = (int(os.environ.get('ROS_DOMAIN_ID', '0')) + 50) % 200 + 1
OWN_ENV = dict(os.environ, ROS_DOMAIN_ID=str(OWN_DOMAIN))


def start_emulator(tmp, *args):
    pty = tmp / 'board.pty'
    emulator = subprocess.Popen([RUN, 'ipmc_sim', 'device_emulator', '--config',
                                 str(REPO / 'config' / 'pid_stairs_1mm.yaml'), '--link', str(pty),
                                 *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, cwd=REPO, start_new_session=True, env=OWN_ENV)
    assert emulator.stdout.readline().startswith('/dev/'), 'emulator did not start'
    return emulator, pty


def stop(*procs):
    for proc in procs:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_a_board_without_a_watchdog_is_refused(tmp_path):
    emulator, pty = start_emulator(tmp_path, '--no-watchdog')
    log = tmp_path / 'driver.log'
    driver = subprocess.Popen([RUN, 'ipmc_driver', 'driver', '--ros-args', '-p', f'port:={pty}'],
                              stdout=open(log, 'w'), stderr=subprocess.STDOUT, cwd=REPO,
                              start_new_session=True, env=OWN_ENV)
    try:
        done = subprocess.run([RUN, 'ipmc_driver', 'driver_lifecycle', 'configure'],
                              capture_output=True, text=True, cwd=REPO, timeout=60, env=OWN_ENV)
    finally:
        stop(driver, emulator)
    assert done.returncode == 1 and 'configure refused' in done.stderr
    assert 'does not confirm a watchdog' in log.read_text()


def test_a_killed_driver_leaves_zero_volts_on_the_board(tmp_path):
    """The board's own watchdog: SIGKILL of the driver while it applies 2 V; the board goes
    to 0 V board_watchdog_s (0.25 s) after the last SET, to its 10 ms sample grid."""
    from ipmc_interfaces.msg import VoltageCommand
    trace = tmp_path / 'board.trace'
    emulator, pty = start_emulator(tmp_path, '--trace', str(trace))
    driver = subprocess.Popen([RUN, 'ipmc_driver', 'driver', '--ros-args', '-p', f'port:={pty}',
                               '-p', 'board_watchdog_s:=0.25'],
                              stdout=open(tmp_path / 'driver.log', 'w'),
                              stderr=subprocess.STDOUT, cwd=REPO, start_new_session=True,
                              env=OWN_ENV)
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=OWN_DOMAIN)
    node = rclpy.create_node('killed_driver_test', context=context)
    try:
        done = subprocess.run([RUN, 'ipmc_driver', 'driver_lifecycle', 'configure', 'activate'],
                              capture_output=True, text=True, cwd=REPO, timeout=60, env=OWN_ENV)
        assert done.returncode == 0, done.stderr
        pub = node.create_publisher(VoltageCommand, 'voltage_command',
                                    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            pub.publish(VoltageCommand(voltage=2.0))
            time.sleep(0.02)
            if trace.exists() and ' 2.0' in trace.read_text():
                break
        time.sleep(0.3)
        killed_at = time.monotonic()
        os.killpg(driver.pid, signal.SIGKILL)
        driver.wait()
        time.sleep(1.0)
    finally:
        destroy_with_waitables(node)
        rclpy.shutdown(context=context)
        stop(driver, emulator)
    changes = [tuple(map(float, line.split())) for line in trace.read_text().splitlines()]
    off = [t for t, v in changes if v == 0.0 and t > killed_at - 0.2]
    assert changes[-1][1] == 0.0 and off
    # The last SET came at most one 10 Hz period before the kill: 0 V within 0.25 s of it.
    assert off[0] - killed_at < 0.25 + 0.01 + 1e-3
