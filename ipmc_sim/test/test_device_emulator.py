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
