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


def set_line(voltage_v: float) -> bytes:
    return f'SET {voltage_v!r}\n'.encode()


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


def parse_meas(line: str) -> Measurement:
    parts = line.split()
    if len(parts) != 4 or parts[0] != 'MEAS':
        raise TransportError(f'expected "MEAS <m> <A> <V>", got {line!r}')
    return Measurement(*(_number(p, line) for p in parts[1:]))


def format_meas(m: Measurement) -> str:
    return (f'MEAS {float(m.displacement_m)!r} {float(m.current_a)!r} '
            f'{float(m.applied_voltage_v)!r}\n')


def _number(text: str, line: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TransportError(f'not a number {text!r} in {line!r}') from None
    if math.isinf(value):
        raise TransportError(f'infinite value in {line!r}')
    return value
