"""The device emulator's board: the driver's line protocol in front of the simulated rig."""
import pathlib

from ipmc_driver import protocol
from ipmc_sim.device_emulator import IDENT, Board
from ipmc_sim.rig import rig_from_settings

REPO = pathlib.Path(__file__).resolve().parents[2]


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_board_holds_the_set_voltage_and_advances_the_model():
    clock = FakeClock()
    board = Board(rig_from_settings({'parameters_file': str(
        REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml'), 'sample_rate_hz': 100.0}),
        clock)
    assert board.answer('ID') == IDENT + '\n'
    assert board.answer('SET 5.0') == 'OK 3.0\n'   # the emulated driver's 3 V rail
    clock.t = 1.0
    m = protocol.parse_meas(board.answer('READ'))
    assert board.rig.sequence == 100 and m.applied_voltage_v == 3.0 and m.displacement_m > 0
    assert board.answer('SET nan').startswith('ERR')
    assert board.answer('HELLO').startswith('ERR unknown request')


def test_the_boards_watchdog_sets_zero_volts_without_the_driver():
    """Armed with WATCHDOG 0.2, the board goes to 0 V by itself 0.2 s after the last SET
    (to its 10 ms sample grid), and only a new SET lifts it."""
    clock, changes = FakeClock(), []
    board = Board(rig_from_settings({'parameters_file': str(
        REPO / 'config' / 'materials' / 'nafion_pt_table_2_2.yaml'), 'sample_rate_hz': 100.0}),
        clock, trace=lambda t, v: changes.append((t, v)))
    assert board.answer('WATCHDOG 0.2') == 'OK WATCHDOG 0.2\n'
    assert board.answer('SET 2.0') == 'OK 2.0\n'
    clock.t = 0.15
    assert protocol.parse_meas(board.answer('READ')).applied_voltage_v == 2.0
    clock.t = 1.0                                 # no SET since t = 0: the driver is gone
    assert protocol.parse_meas(board.answer('READ')).applied_voltage_v == 0.0
    (t_on, v_on), (t_off, v_off) = changes
    assert (t_on, v_on) == (0.0, 2.0) and v_off == 0.0
    assert 0.2 < t_off <= 0.2 + 0.01 + 1e-12      # the first sample after 0.2 s
    board.answer('SET 1.0')
    clock.t = 1.05
    assert protocol.parse_meas(board.answer('READ')).applied_voltage_v == 1.0
    assert Board(board.rig, clock, has_watchdog=False).answer('WATCHDOG 0.2').startswith('ERR')


def test_a_stepper_motor_is_a_board_of_as_many_channels():
    from ipmc_sim.devices.registry import device_from_plant_section

    clock = FakeClock()
    board = Board(device_from_plant_section({'device': 'stepper_motor', 'actuator_count': 4,
                                             'time_mode': 'lockstep'}), clock)
    assert board.answer('CHANNELS') == 'CHANNELS 4\n'
    assert board.answer('SET 5.0 0 0 0') == 'OK 3.0 0.0 0.0 0.0\n'   # each within the rail
    assert board.answer('SET 3.0').startswith('ERR SET needs 4 voltage(s)')
    clock.t = 8.0                                   # 8 s of the first strip's push
    readings, angle = protocol.parse_meas_channels(board.answer('READ'), 4)
    assert board.rig.sequence == 80
    assert [m.applied_voltage_v for m in readings] == [3.0, 0.0, 0.0, 0.0]
    assert readings[0].current_a > 0 and readings[1].current_a == 0.0
    assert 0.7 < angle < 0.9                        # the first step: 45 degrees and a bit
