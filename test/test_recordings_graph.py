"""A live experiment through the recording tools as a user chains them after a day on the
rig: index -> analyze -> export_csv -> import_csv -> index and analyze again, and the
replay node republishing the bag to a live subscriber."""
import json
import os
import subprocess
import time

from graph import REPO, RUN, record_stairs, spinning
from ipmc_recordings.bag_recording import read_bag_recording
from ipmc_recordings.bags import read_experiment
from ipmc_recordings.recording import SIGNALS
import numpy as np
import pytest
import yaml

from ipmc_common.ros.node import destroy_with_waitables


def run(package, exe, *args, timeout=120):
    return subprocess.run([RUN, package, exe, *args], capture_output=True, text=True,
                          cwd=REPO, timeout=timeout, env=dict(os.environ, MPLBACKEND='Agg'))


@pytest.fixture(scope='module')
def live_run(tmp_path_factory):
    """The chapter's 60 s, 1 mm PID stair step, recorded by the live graph."""
    tmp = tmp_path_factory.mktemp('live')
    return tmp, record_stairs(tmp)


def index_of(folder, out):
    done = run('ipmc_control', 'index', str(folder), '--out', str(out))
    assert done.returncode == 0, done.stderr
    return json.loads((out / 'index.json').read_text())['experiments'], done.stdout


def analysis_of(path, out):
    done = run('ipmc_control', 'analyze', str(path), '--out', str(out))
    assert done.returncode == 0, done.stderr
    return json.loads((out / 'analysis.json').read_text())['experiments']


def test_live_bag_index_analyze_export_import_give_the_same_numbers(live_run, tmp_path):
    tmp, result = live_run
    bag = result['bag_path']

    rows, table = index_of(tmp / 'bags', tmp_path / 'index_live')
    assert len(rows) == 1 and rows[0]['id'] in table
    live = rows[0]
    # The runner's J (eq. 2.15 over the samples it scored) is the index's and analyze's J.
    assert live['cost_j'] == pytest.approx(result['cost_j'], rel=1e-12)
    assert (live['source'], live['mode'], live['samples']) == ('plant_sim', 'pid', 600)
    assert (live['kp'], live['ki'], live['reference']) == (1000.0, 500.0, 'stairs')
    assert live['duration_s'] == pytest.approx(60.0, abs=1e-6) and live['gaps'] == 0
    [analysis] = analysis_of(bag, tmp_path / 'analysis_live')
    assert analysis['cost_j'] == pytest.approx(result['cost_j'], rel=1e-12)
    # From rest to 1 mm at 0 s, then 0, -1 and 0 mm every 15 s: four set-point changes.
    assert [s['time_s'] for s in analysis['steps']] == pytest.approx([0.0, 15.0, 30.0, 45.0])
    assert (tmp_path / 'analysis_live' / 'analysis.md').is_file()

    csv_stem = tmp_path / 'exported' / 'stairs'
    done = run('ipmc_recordings', 'export_csv', bag, '--out', str(csv_stem))
    assert done.returncode == 0, done.stderr
    done = run('ipmc_recordings', 'import_csv', str(csv_stem), '--out', str(tmp_path / 'bags'))
    assert done.returncode == 0, done.stderr

    [imported], _ = index_of(tmp_path / 'bags', tmp_path / 'index_imported')
    assert imported['source'] == 'import'
    assert imported['condition'] == live['condition']
    for column in ('cost_j', 'samples', 'duration_s', 'peak_voltage_v', 'gaps'):
        assert imported[column] == pytest.approx(live[column], rel=1e-12), column
    [again] = analysis_of(imported['path'], tmp_path / 'analysis_imported')
    for key in ('cost_j', 'energy_j', 'voltage_rms_v', 'duration_s'):
        assert again[key] == pytest.approx(analysis[key], rel=1e-12), key
    # Times agree to 1 us: the live controller stamps its states itself (10.29999995 s
    # for the 103rd sample), the CSV carries the sensor's sample times.
    for kind in ('steps', 'segments'):
        assert len(again[kind]) == len(analysis[kind])
        for a, b in zip(again[kind], analysis[kind]):
            assert a.keys() == b.keys(), kind
            for key in a:           # None: a figure the run never reached (never settled)
                if b[key] is None:
                    assert a[key] is None, (kind, key)
                else:
                    assert a[key] == pytest.approx(b[key], rel=1e-12, abs=1e-6), (kind, key)

    # The samples themselves, not only their figures, came through: the same Recording
    # (imported bags hold it in its own convention, the voltage held from t_k on).
    before, after = read_bag_recording(bag), read_bag_recording(imported['path'])
    for signal in SIGNALS:
        assert np.array_equal(getattr(before, signal), getattr(after, signal),
                              equal_nan=True), signal
    assert np.allclose(before.time_s, after.time_s, rtol=0, atol=1e-9)
    # plant_sim reads the current before it applies the next command; the CSV says so.
    assert before.info.current_sampled == after.info.current_sampled == 'before_switch'


def test_replay_publishes_exactly_the_bag_to_a_live_subscriber(live_run):
    import rclpy

    from ipmc_common.ros.qos import SAMPLE_QOS
    from ipmc_interfaces.msg import ActuatorState, VoltageCommand

    _, result = live_run
    data = read_experiment(result['bag_path'])
    rclpy.init()
    try:
        node = rclpy.create_node('replay_listener')
        received = {'/actuator_state': [], '/voltage_command': []}
        arrivals = []

        def on_state(msg):
            received['/actuator_state'].append(msg)
            arrivals.append(time.monotonic())
        node.create_subscription(ActuatorState, '/actuator_state', on_state, SAMPLE_QOS)
        node.create_subscription(VoltageCommand, '/voltage_command',
                                 lambda m: received['/voltage_command'].append(m), SAMPLE_QOS)
        with spinning(node):
            # 60 s of recording at 20x: 3 s, each message at its own recorded instant.
            done = run('ipmc_recordings', 'replay', '--ros-args', '-p',
                       f"bag:={result['bag_path']}", '-p', 'speed:=20.0',
                       '-p', "topics:=['/actuator_state','/voltage_command']",
                       '-p', 'wait_for_subscribers:=1', timeout=60)
        destroy_with_waitables(node)
    finally:
        rclpy.shutdown()
    assert done.returncode == 0, done.stdout + done.stderr
    states = data.topics['/actuator_state']
    got = received['/actuator_state']
    assert len(got) == data.count('/actuator_state') == 600
    assert np.array_equal([m.sequence for m in got], states['sequence'])
    assert np.array_equal([m.displacement for m in got], states['displacement'])
    assert np.array_equal([m.current for m in got], states['current'])
    # At the recorded pace scaled by 20: 59.9 s of states arrive over 3.0 s, never sooner
    # (one 5 ms tick of rate_hz and the spinner's 50 ms wait are the slack). Later is the
    # machine's: on a fresh clone's test run, the other worker busy, the replay's ticks ran
    # late and the same states took 3.4 s; up to half as long again is allowed.
    span = arrivals[-1] - arrivals[0]
    assert 59.9 / 20.0 - 0.15 <= span <= 1.5 * 59.9 / 20.0
    commands = data.topics['/voltage_command']
    assert np.array_equal([m.voltage for m in received['/voltage_command']],
                          commands['voltage'])


def test_replay_refuses_a_missing_bag_and_says_which_parameter(tmp_path):
    done = run('ipmc_recordings', 'replay', '--ros-args', '-p', f'bag:={tmp_path / "none"}',
               timeout=60)
    assert done.returncode == 2
    assert "parameter 'bag'" in done.stderr + done.stdout


def test_a_live_closed_loop_bag_calibrates_with_what_it_cannot_tell_named(live_run, tmp_path):
    # plant_sim's strip (35 mm, its model file nafion_pt_chapter_rig.yaml) under PID: the
    # model's input is the recorded voltage, the current read before each command as
    # plant_sim reads it. Free displacement alone cannot separate K from E: E is named, not
    # invented.
    _, result = live_run
    material = REPO / 'config' / 'materials' / 'nafion_pt_chapter_rig.yaml'
    done = run('ipmc_identification', 'calibrate', '--recording', result['bag_path'], '--out',
               str(tmp_path / 'cal'), '--initial', str(material))
    assert done.returncode == 0, done.stderr
    document = json.loads((tmp_path / 'cal' / 'calibration.json').read_text())
    [fit] = document['recordings']['fit'].values()
    # The rig's noise (the laser's 48 um in 3 um steps, the current's 0.2 mA) sets the
    # floor: NRMSE = noise / spread of the channel. The material file's dead band is held
    # by calibrate, so nothing else is left.
    recording = read_bag_recording(result['bag_path'])
    rig = yaml.safe_load((REPO / 'config' / 'simulated_rig.yaml').read_text())
    settings = rig['plant_sim']['ros__parameters']
    for channel, noise in (('displacement_m', 'laser_noise_m'), ('current_a', 'current_noise_a')):
        floor = settings[noise] / np.nanstd(getattr(recording, channel))
        assert fit['channels'][channel]['nrmse'] < 1.1 * floor, channel
    # E for K / E; besides it only C_EM's pole coefficients may be left out (a 1 mm stair
    # under the rig's 48 um of noise does not pin the slow pole), the steady current's a
    # and C_EM's zero Z: the stair holds the strip near 0.5 V, where a V^3 is lost in the
    # current's 0.2 mA noise and Z trades against the gain K (each with a standard error
    # far above 0.5 in its coordinate).
    named = document['unidentifiable']
    assert 'K / E' in named['E_Pa']
    assert {k.split('@')[0].split('.')[0] for k in named} <= {
        'E_Pa', 'P1_per_s', 'P2_per_s2', 'a_A_per_V3', 'Z_per_s'}
    for key, why in named.items():
        if key.split('@')[0].split('.')[0] in ('a_A_per_V3', 'Z_per_s'):
            assert 'standard error' in why, (key, why)
    # The material file keeps Table 2.2's identification sample; the strip is recorded.
    assert document['identification_geometry']['length_total_m'] == 0.024
    assert [g['length_total_m'] for g in document['recorded_geometries'].values()] == [0.035]
    # Started from the parameters that made the data, the fit cannot end worse.
    for channel, figures in fit['channels'].items():
        assert figures['nrmse'] <= figures['nrmse_initial'] + 1e-6, channel
