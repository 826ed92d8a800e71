"""Experiment bags without ROS: write, read back, and recover a bag cut off mid-run."""
import pathlib
import shutil

from ipmc_recordings.bags import (
    BagError,
    ExperimentBagWriter,
    read_experiment,
    recover,
    typestore_with,
)
import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHARE = REPO / 'ros2_ws' / 'install' / 'ipmc_interfaces' / 'share' / 'ipmc_interfaces'
TYPE = 'ipmc_interfaces/msg/ActuatorState'


@pytest.fixture(scope='module')
def store():
    if not SHARE.exists():
        pytest.skip('workspace not built (ros2_ws/setup.sh)')
    return typestore_with([SHARE])


def states(store, first, n):
    cls = store.types[TYPE]
    header = store.types['std_msgs/msg/Header']
    stamp = store.types['builtin_interfaces/msg/Time']
    for k in range(first, first + n):
        msg = cls(header=header(stamp=stamp(sec=k // 10, nanosec=(k % 10) * 100_000_000),
                                frame_id='ipmc'),
                  sequence=k, applied_voltage=0.1 * k, current=1e-3, displacement=1e-6 * k,
                  tip_angle=0.0, force=0.0, joint_angle=float("nan"))
        yield k * 100_000_000, store.serialize_cdr(msg, TYPE)


def test_written_bag_reads_back(store, tmp_path):
    writer = ExperimentBagWriter(tmp_path / 'bag', {'/actuator_state': TYPE}, store)
    writer.write_metadata(0, 'seed: 4\n')
    for t, cdr in states(store, 0, 50):
        writer.write('/actuator_state', t, cdr)
    writer.close()
    data = read_experiment(tmp_path / 'bag')
    assert data.metadata == 'seed: 4\n'
    assert data.count('/actuator_state') == 50
    np.testing.assert_allclose(data.topics['/actuator_state']['displacement'], 1e-6 * np.arange(50))
    np.testing.assert_allclose(data.topics['/actuator_state']['stamp_s'], 0.1 * np.arange(50))
    only = read_experiment(tmp_path / 'bag', ['/controller_state'])   # not in this bag
    assert only.topics == {} and only.metadata == 'seed: 4\n'
    with pytest.raises(BagError, match='exists already'):
        ExperimentBagWriter(tmp_path / 'bag', {'/actuator_state': TYPE}, store)


def test_recover_keeps_every_flushed_chunk(store, tmp_path):
    writer = ExperimentBagWriter(tmp_path / 'live', {'/actuator_state': TYPE}, store)
    for t, cdr in states(store, 0, 30):
        writer.write('/actuator_state', t, cdr)
    writer.flush()
    for t, cdr in states(store, 30, 20):
        writer.write('/actuator_state', t, cdr)
    writer.flush()
    for t, cdr in states(store, 50, 7):     # still in memory when the "kill" happens
        writer.write('/actuator_state', t, cdr)
    # What a SIGKILL leaves: the file as flushed, no summary, no metadata.yaml.
    (tmp_path / 'killed').mkdir()
    shutil.copy(next((tmp_path / 'live').glob('*.mcap')), tmp_path / 'killed' / 'killed.mcap')
    with open(tmp_path / 'killed' / 'killed.mcap', 'ab') as f:
        f.write(b'\x05\x10\x00')            # and a torn record at the end
    writer.close()
    with pytest.raises(BagError, match='bag_recover'):
        read_experiment(tmp_path / 'killed')
    counts = recover(tmp_path / 'killed', tmp_path / 'recovered')
    assert counts['/actuator_state'] == 50
    data = read_experiment(tmp_path / 'recovered')
    assert data.topics['/actuator_state']['sequence'].tolist() == list(range(50))


def test_recovery_refuses_what_is_not_a_bag(tmp_path):
    junk = tmp_path / 'junk'
    junk.mkdir()
    (junk / 'junk.mcap').write_bytes(bytes(range(256)) * 64)
    with pytest.raises(BagError, match='is not an MCAP file'):
        recover(junk, tmp_path / 'out')
    torn = tmp_path / 'torn'
    torn.mkdir()
    (torn / 'torn.mcap').write_bytes(b'\x89MCAP0\r\n' + b'\x00' * 10)   # broke at once
    with pytest.raises(BagError, match='holds no complete message'):
        recover(torn, tmp_path / 'out')
    with pytest.raises(BagError, match='does not exist'):
        recover(tmp_path / 'nothing', tmp_path / 'out')
    (tmp_path / 'out').mkdir()
    with pytest.raises(BagError, match='exists already'):
        recover(torn, tmp_path / 'out')
