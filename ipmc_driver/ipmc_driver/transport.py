"""How the driver reaches the rig board: the line protocol over a serial port.

A board on another link (USB HID, TCP) is another class with the same methods: open(),
arm_watchdog(s), set_voltage(v) -> applied V, read() -> Measurement, close(), and for a
board of several channels channels(), set_voltages(vs), read_channels(n); the node calls
nothing else.
"""
from . import protocol
from .errors import TransportError
from .protocol import Measurement


class SerialTransport:
    """The line protocol over a serial port (pyserial), e.g. /dev/ttyUSB0 or a pty."""

    def __init__(self, port: str, baud_rate: int = 115200, timeout_s: float = 0.05):
        self.port, self.baud_rate, self.timeout_s = port, baud_rate, timeout_s
        self._serial = None

    def open(self):
        """Connect and check the board's ID; TransportError when it is not there."""
        import serial  # pyserial; imported here so the pure modules do not need it
        try:
            self._serial = serial.Serial(self.port, self.baud_rate, timeout=self.timeout_s)
        except (serial.SerialException, OSError) as err:
            raise TransportError(f'cannot open {self.port}: {err}') from err
        self._serial.reset_input_buffer()
        ident = self._ask(b'ID\n')
        if not ident.startswith('ID '):
            raise TransportError(f'{self.port} is not an IPMC rig board (answered {ident!r})')

    def _ask(self, line: bytes) -> str:
        if self._serial is None:
            raise TransportError('transport not open')
        try:
            self._serial.write(line)
            answer = self._serial.readline().decode(errors='replace')
        except OSError as err:
            raise TransportError(f'{self.port}: {err}') from err
        if not answer.endswith('\n'):
            raise TransportError(f'{self.port}: no answer to {line.strip()!r} within '
                                 f'{self.timeout_s:g} s')
        if answer.startswith('ERR'):
            raise TransportError(f'{self.port}: device error: {answer.strip()}')
        return answer.strip()

    def arm_watchdog(self, seconds: float):
        """Have the board go to 0 V by itself when no SET arrives for `seconds`;
        TransportError when it does not confirm (a board without a watchdog)."""
        try:
            confirmed = protocol.parse_watchdog_ok(self._ask(protocol.watchdog_line(seconds)))
        except TransportError as err:
            raise TransportError(f'{self.port} does not confirm a watchdog of {seconds:g} s: '
                                 f'{err}') from err
        if abs(confirmed - seconds) > 1e-9 * max(1.0, seconds):
            raise TransportError(f'{self.port} armed a watchdog of {confirmed:g} s, asked '
                                 f'{seconds:g} s')

    def set_voltage(self, voltage_v: float) -> float:
        """Apply a voltage; returns the voltage the board reports applying [V]."""
        return protocol.parse_ok(self._ask(protocol.set_line(voltage_v)))

    def read(self) -> Measurement:
        """One reading of displacement, current and applied voltage."""
        return protocol.parse_meas(self._ask(protocol.read_line()))

    # A board of several channels (a stepper motor's strips): the same requests, one value
    # per channel.
    def channels(self) -> int:
        """How many channels the board has (a board that does not know CHANNELS: one)."""
        try:
            return protocol.parse_channels(self._ask(protocol.channels_line()))
        except TransportError as err:
            if 'device error' in str(err):
                return 1
            raise

    def set_voltages(self, voltages_v) -> tuple:
        """Apply one voltage per channel; the voltages the board reports applying [V]."""
        return protocol.parse_ok_channels(self._ask(protocol.set_line(list(voltages_v))),
                                          len(voltages_v))

    def read_channels(self, channels: int):
        """(a Measurement per channel, the encoder's angle [rad], NaN without one)."""
        return protocol.parse_meas_channels(self._ask(protocol.read_line()), channels)

    def close(self):
        """Disconnect (after 0 V has been set)."""
        if self._serial is not None:
            self._serial.close()
            self._serial = None
