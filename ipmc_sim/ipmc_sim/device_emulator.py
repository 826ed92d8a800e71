"""device_emulator: a rig board on a pseudo-terminal, running the plant model in real time.

    device_emulator --config config/pid_stairs_1mm.yaml [--link /tmp/ipmc_rig]

Speaks the driver's line protocol (ipmc_driver.protocol). The model (the `plant_sim` section
of the config and its base files: its `device`, geometry, laser, seed) advances on the wall
clock at its sample rate with the last SET voltage held; READ returns the latest sample. A
device of several strips (the stepper motor) is a board of as many channels: SET takes one
voltage per channel, READ answers every channel and the shaft's ANGLE. Prints the pty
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

from .devices.registry import device_from_plant_section

IDENT = 'ID ipmc-device-emulator 1'


class Board:
    """The protocol side: one request line in, one answer line out.

    The model advances sample by sample on `clock` with the last SET voltage held. With its
    watchdog armed (WATCHDOG <s>), a sample interval that starts more than s after the last
    SET applies 0 V, and 0 V stays until the next SET, as a real board must do. `has_watchdog=False`
    plays an old board that does not know WATCHDOG. `trace(t, volts)` is called whenever
    the voltage at the strip changes, with the time [s, clock] of the sample it changed at.
    """

    def __init__(self, rig, clock=time.monotonic, has_watchdog=True, trace=None):
        self.rig, self.clock = rig, clock
        self.channels = rig.actuator_count
        self.start = clock()
        self.rest_v = (0.0,) * self.channels
        self.held_v = self.rest_v
        self.has_watchdog, self.trace = has_watchdog, trace
        self.watchdog_s = None
        self.last_set = None
        self.applied_v = self.rest_v

    def catch_up(self):
        period = self.rig.sample_period_s
        due = int((self.clock() - self.start) / period)
        while self.rig.sequence < due:
            t = self.start + self.rig.sequence * period     # this sample's voltage starts now
            if (self.watchdog_s is not None and self.last_set is not None
                    and t - self.last_set > self.watchdog_s):
                self.held_v = self.rest_v    # no SET for too long: the board's own 0 V
            self.rig.advance(self.held_v)
            if self.held_v != self.applied_v and self.trace:
                self.trace(t, self.held_v[0] if self.channels == 1 else self.held_v)
            self.applied_v = self.held_v

    def answer(self, line: str) -> str:
        self.catch_up()
        words = line.split()
        if words == ['ID']:
            return IDENT + '\n'
        if words == ['CHANNELS']:
            return f'CHANNELS {self.channels}\n'
        if words == ['READ']:
            s = self.rig.sample
            if self.channels == 1:
                return protocol.format_meas(Measurement(s.displacement_m, s.current_a,
                                                        s.applied_voltage_v))
            return protocol.format_meas([Measurement(a.displacement_m, a.current_a,
                                                     a.applied_voltage_v)
                                         for a in s.actuators], s.angle_rad)
        if len(words) == 2 and words[0] == 'WATCHDOG' and self.has_watchdog:
            try:
                seconds = float(words[1])
            except ValueError:
                return f'ERR not a number: {words[1]}\n'
            if not 0.0 < seconds < float('inf'):
                return f'ERR watchdog must be > 0 s, got {words[1]}\n'
            self.watchdog_s, self.last_set = seconds, self.clock()
            return f'OK WATCHDOG {seconds!r}\n'
        if words and words[0] == 'SET':
            if len(words) != self.channels + 1:
                return (f'ERR SET needs {self.channels} voltage(s), one per channel, got '
                        f'{len(words) - 1}\n')
            try:
                volts = [float(w) for w in words[1:]]
            except ValueError:
                return f'ERR not a number: {" ".join(words[1:])}\n'
            if not all(abs(v) < float('inf') for v in volts):
                return 'ERR non-finite voltage\n'
            limit = self.rig.driver_limit_v
            self.held_v = tuple(min(max(v, -limit), limit) for v in volts)
            self.last_set = self.clock()
            return 'OK ' + ' '.join(repr(v) for v in self.held_v) + '\n'
        return f'ERR unknown request: {line.strip()!r}\n'


def main(argv=None):
    parser = argparse.ArgumentParser(prog='device_emulator', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with a plant_sim section')
    parser.add_argument('--link', help='make this path a symlink to the pty')
    parser.add_argument('--rate', type=float, default=100.0,
                        help='model sample rate inside the board [Hz] (default 100)')
    parser.add_argument('--no-watchdog', action='store_true',
                        help='play an old board that does not know WATCHDOG')
    parser.add_argument('--trace', help='append "<monotonic s> <volts>" here whenever the '
                        'voltage at the strip changes')
    args = parser.parse_args(argv)
    try:
        plant = dict(section(load_document(args.config), 'plant_sim', required=False))
        plant['sample_rate_hz'] = args.rate
        trace_file = open(args.trace, 'a', buffering=1) if args.trace else None
        board = Board(device_from_plant_section(plant), has_watchdog=not args.no_watchdog,
                      trace=(lambda t, v: trace_file.write(f'{t!r} {v!r}\n'))
                      if trace_file else None)
    except ConfigError as err:
        print(f'device_emulator: {args.config}: {err}', file=sys.stderr)
        return 2
    except OSError as err:
        print(f'device_emulator: cannot write the trace {args.trace}: {err.strerror}',
              file=sys.stderr)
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
