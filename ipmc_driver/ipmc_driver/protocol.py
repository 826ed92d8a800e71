"""The line protocol between the driver and a rig's controller board (ASCII, one line each).

    host -> device          device -> host
    ID                      ID <text>                    identification
    WATCHDOG <s>            OK WATCHDOG <s>              arm the board's own watchdog
    SET <volts>             OK <applied volts>           apply a voltage (held until the next)
    READ                    MEAS <m> <A> <V>             displacement [m] (nan: no reading),
                                                         current [A], applied voltage [V]
    anything else           ERR <text>

Numbers are decimal floats (repr), lines end with "\\n". A board that speaks this protocol
works with the serial backend unchanged.

The board's watchdog is what keeps the strip safe when the host side dies (a killed driver,
a pulled cable): once armed with WATCHDOG <s>, the board itself must go to 0 V when no SET
has arrived for s seconds, and stay there until the next SET. The driver arms it at
configure and refuses a board that does not confirm it with `OK WATCHDOG <s>`.
"""
from dataclasses import dataclass
import math

from .errors import TransportError


@dataclass(frozen=True)
class Measurement:
    displacement_m: float
    current_a: float
    applied_voltage_v: float


def set_line(voltage_v) -> bytes:
    """SET of one voltage, or of one per channel (a sequence)."""
    volts = voltage_v if isinstance(voltage_v, (list, tuple)) else (voltage_v,)
    return ('SET ' + ' '.join(repr(float(v)) for v in volts) + '\n').encode()


def channels_line() -> bytes:
    return b'CHANNELS\n'


def parse_channels(line: str) -> int:
    parts = line.split()
    if len(parts) != 2 or parts[0] != 'CHANNELS' or not parts[1].isdigit():
        raise TransportError(f'expected "CHANNELS <n>", got {line!r}')
    return int(parts[1])


def read_line() -> bytes:
    return b'READ\n'


def watchdog_line(seconds: float) -> bytes:
    return f'WATCHDOG {seconds!r}\n'.encode()


def parse_watchdog_ok(line: str) -> float:
    parts = line.split()
    if len(parts) != 3 or parts[:2] != ['OK', 'WATCHDOG']:
        raise TransportError(f'expected "OK WATCHDOG <s>", got {line!r}')
    return _number(parts[2], line)


def parse_ok(line: str) -> float:
    parts = line.split()
    if len(parts) != 2 or parts[0] != 'OK':
        raise TransportError(f'expected "OK <volts>", got {line!r}')
    return _number(parts[1], line)


def parse_ok_channels(line: str, channels: int):
    """The applied voltages of an OK to a SET of `channels` voltages."""
    parts = line.split()
    if len(parts) != channels + 1 or parts[0] != 'OK':
        raise TransportError(f'expected "OK" and {channels} voltages, got {line!r}')
    return tuple(_number(p, line) for p in parts[1:])


def parse_meas_channels(line: str, channels: int):
    """(a Measurement per channel, the encoder's angle [rad] or NaN) of a READ's answer."""
    parts = line.split()
    angle = math.nan
    if len(parts) >= 2 and parts[-2] == 'ANGLE':
        angle = _number(parts[-1], line)
        parts = parts[:-2]
    if len(parts) != 3 * channels + 1 or parts[0] != 'MEAS':
        raise TransportError(f'expected "MEAS" and 3 numbers for each of {channels} '
                             f'channels, got {line!r}')
    values = [_number(p, line) for p in parts[1:]]
    return tuple(Measurement(*values[3 * j:3 * j + 3]) for j in range(channels)), angle


def parse_meas(line: str) -> Measurement:
    parts = line.split()
    if len(parts) != 4 or parts[0] != 'MEAS':
        raise TransportError(f'expected "MEAS <m> <A> <V>", got {line!r}')
    return Measurement(*(_number(p, line) for p in parts[1:]))


def format_meas(m, angle_rad: float = math.nan) -> str:
    """A READ's answer: one Measurement, or one per channel (a sequence), and the
    mechanism's angle when it has one."""
    channels = m if isinstance(m, (list, tuple)) else (m,)
    numbers = ' '.join(f'{float(c.displacement_m)!r} {float(c.current_a)!r} '
                       f'{float(c.applied_voltage_v)!r}' for c in channels)
    encoder = f' ANGLE {float(angle_rad)!r}' if math.isfinite(angle_rad) else ''
    return f'MEAS {numbers}{encoder}\n'


def _number(text: str, line: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TransportError(f'not a number {text!r} in {line!r}') from None
    if math.isinf(value):
        raise TransportError(f'infinite value in {line!r}')
    return value
