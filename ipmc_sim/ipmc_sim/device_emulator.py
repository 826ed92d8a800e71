"""device_emulator: a rig board on a pseudo-terminal, running the plant model in real time.

    device_emulator --config config/pid_stairs_1mm.yaml [--link /tmp/ipmc_rig]

Speaks the driver's line protocol (ipmc_driver.protocol). The model (the `plant_sim` section
of the config and its base files: geometry, laser, seed) advances on the wall clock at its
sample rate with the last SET voltage held; READ returns the latest sample. Prints the pty
path (and makes --link a symlink to it) so the driver's `port` parameter can point at it.
Stops on SIGINT/SIGTERM.
"""
import argparse
import os
import pathlib
import select
import signal
import sys
import time
import tty

from ipmc_common.errors import ConfigError
from ipmc_common.parameter_files import load_document, section
from ipmc_driver import protocol
from ipmc_driver.protocol import Measurement

from .rig import rig_from_plant_section

IDENT = 'ID ipmc-device-emulator 1'


class Board:
    """The protocol side: one request line in, one answer line out."""

    def __init__(self, rig, clock=time.monotonic):
        self.rig, self.clock = rig, clock
        self.start = clock()
        self.held_v = 0.0

    def catch_up(self):
        due = int((self.clock() - self.start) / self.rig.sample_period_s)
        while self.rig.sequence < due:
            self.rig.advance(self.held_v)

    def answer(self, line: str) -> str:
        self.catch_up()
        words = line.split()
        if words == ['ID']:
            return IDENT + '\n'
        if words == ['READ']:
            s = self.rig.sample
            return protocol.format_meas(Measurement(s.displacement_m, s.current_a,
                                                    s.applied_voltage_v))
        if len(words) == 2 and words[0] == 'SET':
            try:
                v = float(words[1])
            except ValueError:
                return f'ERR not a number: {words[1]}\n'
            if not abs(v) < float('inf') or v != v:
                return 'ERR non-finite voltage\n'
            limit = self.rig.plant.driver.limit_v
            self.held_v = min(max(v, -limit), limit)
            return f'OK {self.held_v!r}\n'
        return f'ERR unknown request: {line.strip()!r}\n'


def main(argv=None):
    parser = argparse.ArgumentParser(prog='device_emulator', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with a plant_sim section')
    parser.add_argument('--link', help='make this path a symlink to the pty')
    parser.add_argument('--rate', type=float, default=100.0,
                        help='model sample rate inside the board [Hz] (default 100)')
    args = parser.parse_args(argv)
    try:
        plant = dict(section(load_document(args.config), 'plant_sim', required=False))
        plant['sample_rate_hz'] = args.rate
        board = Board(rig_from_plant_section(plant))
    except ConfigError as err:
        print(f'device_emulator: {args.config}: {err}', file=sys.stderr)
        return 2
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    if args.link:
        link = pathlib.Path(args.link)
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(path)
    print(path, flush=True)
    running = [True]
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: running.__setitem__(0, False))
    buffer = b''
    while running[0]:
        ready, _, _ = select.select([master], [], [], 0.01)
        board.catch_up()
        if not ready:
            continue
        try:
            buffer += os.read(master, 4096)
        except OSError:
            continue
        while b'\n' in buffer:
            line, buffer = buffer.split(b'\n', 1)
            os.write(master, board.answer(line.decode(errors='replace')).encode())
    if args.link:
        pathlib.Path(args.link).unlink(missing_ok=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
