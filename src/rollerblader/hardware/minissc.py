"""The MiniSSC II serial protocol, the link's capacity, and the serial link itself.

A MiniSSC II takes three-byte commands ``(255, servo, position)``: 255 is the sync byte,
``servo`` the servo number (0..254; a board answers to 0..7 or 8..15 as jumpered) and
``position`` 0..254 (so never 255). The line is 8N1 at 9600 or 2400 baud (a jumper),
ten bit times per byte, so a packet takes ``3 * 10 / baud`` s: 3.125 ms at 9600 baud,
12.5 ms at 2400. A frame commands all six servos (18 bytes: 18.75 ms at 9600 baud), so
the frame rate is limited to ``baud / 180`` Hz; :func:`check_link` refuses a rate that
would fill more than :data:`MAX_UTILISATION` of the line (the rest is slack for the
operating system's timing).

:class:`SerialLink` opens any pyserial URL through ``serial.serial_for_url``: a real port
(``/dev/ttyUSB0``, ``COM3``), a pseudo-terminal (``/dev/pts/5``), ``socket://host:port``
(the emulator), ``loop://``. pyserial is imported only here and only when a link is
opened, so the rest of the package works without it (``pip install
'rollerblader[hardware]'``).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import IO

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite

SYNC = 255
MAX_POSITION = 254
MAX_SERVO = 254
BAUDS = (9600, 2400)
BITS_PER_BYTE = 10          # start bit + 8 data bits + stop bit (8N1)
PACKET_BYTES = 3
MAX_UTILISATION = 0.9       # largest fraction of the line a stream may fill
DEFAULT_UTILISATION = 0.75  # what the default frame rate fills


class LinkError(RollerbladerError):
    """The serial link failed: it could not be opened, or it dropped while streaming."""


def packet(servo: int, position: int) -> bytes:
    """The three bytes ``(255, servo, position)`` commanding one servo.

    Parameters
    ----------
    servo : int
        Servo number, 0..254.
    position : int
        Position count, 0..254.

    Raises
    ------
    ParameterError
        For a servo number outside 0..254 or a position outside 0..254.
    """
    for name, v, hi in (("servo", servo, MAX_SERVO), ("position", position, MAX_POSITION)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v <= hi:
            raise ParameterError(name, v, f"an integer in 0..{hi}")
    return bytes((SYNC, int(servo), int(position)))


def frame(channels: Sequence[int], positions: Sequence[int]) -> bytes:
    """The bytes of one frame: a three-byte packet (255, channel, position) per servo.

    Parameters
    ----------
    channels : sequence of int
        MiniSSC II servo numbers, in the order to send.
    positions : sequence of int
        Positions 0..254, one per channel.
    """
    if len(channels) != len(positions):
        raise ParameterError("positions", list(positions),
                             f"{len(channels)} positions, one per channel")
    return b"".join(packet(c, p) for c, p in zip(channels, positions, strict=True))


def check_baud(baud: int) -> int:
    """The baud rate if the MiniSSC II supports it (9600 or 2400), else ParameterError.

    Parameters
    ----------
    baud : int
        Line speed [baud].
    """
    if isinstance(baud, bool) or baud not in BAUDS:
        raise ParameterError("baud", baud, "9600 or 2400 (the MiniSSC II's two rates)")
    return int(baud)


def packet_time(baud: int) -> float:
    """Time one three-byte packet takes on the line [s] (3.125 ms at 9600 baud).

    Parameters
    ----------
    baud : int
        Line speed [baud].
    """
    return PACKET_BYTES * BITS_PER_BYTE / check_baud(baud)


def frame_time(baud: int, servos: int = 6) -> float:
    """Time a frame of ``servos`` packets takes on the line [s].

    Parameters
    ----------
    baud : int
        Line speed [baud].
    servos : int, optional
        Packets per frame (default 6).
    """
    return servos * packet_time(baud)


def max_rate(baud: int, servos: int = 6, utilisation: float = MAX_UTILISATION) -> float:
    """Highest frame rate [Hz] the link carries at ``utilisation`` of its capacity.

    Parameters
    ----------
    baud : int
        Line speed [baud].
    servos : int, optional
        Packets per frame (default 6).
    utilisation : float, optional
        Fraction of the line's capacity allowed, in (0, 1] (default 0.9).
    """
    return utilisation / frame_time(baud, servos)


def default_rate(baud: int, servos: int = 6) -> float:
    """The default frame rate [Hz]: the rate that fills 75 % of the line, to 0.1 Hz: with
    the six leg servos 40 Hz at 9600 baud and 10 Hz at 2400; with two steering servos
    more (eight packets a frame) 30 and 7.5 Hz.

    Parameters
    ----------
    baud : int
        Line speed [baud], 9600 or 2400.
    servos : int, optional
        Packets per frame (default 6).
    """
    rate = max_rate(check_baud(baud), servos, DEFAULT_UTILISATION)
    return math.floor(rate * 10 + 1e-9) / 10


def check_link(baud: int, rate: float, servos: int = 6) -> float:
    """Check that ``rate`` frames per second of ``servos`` packets fit on the line.

    Parameters
    ----------
    baud : int
        Line speed [baud], 9600 or 2400.
    rate : float
        Frames per second [Hz].
    servos : int, optional
        Packets per frame (default 6).

    Returns
    -------
    float
        The fraction of the line's capacity the stream fills.

    Raises
    ------
    ParameterError
        For a baud rate other than 9600 or 2400, or a rate above the link's capacity (the
        message says how long a frame takes and the highest rate allowed).
    """
    baud = check_baud(baud)
    rate = finite("rate", rate, low=0.0, low_open=True)
    ft = frame_time(baud, servos)
    use = ft * rate
    if use > MAX_UTILISATION + 1e-12:
        limit = math.floor(max_rate(baud, servos) * 10 + 1e-9) / 10
        raise ParameterError(
            "rate", rate,
            f"at most {limit:g} Hz at {baud} baud: a frame of {servos} servos is "
            f"{servos * PACKET_BYTES} bytes = {1000 * ft:.3f} ms on the line, so {rate:g} Hz "
            f"would fill {100 * use:.1f}% of it (at most {100 * MAX_UTILISATION:.0f}% "
            f"allowed)")
    return use


class SerialLink:
    """A MiniSSC II on a pyserial URL.

    Parameters
    ----------
    url : str
        ``/dev/ttyUSB0``, ``socket://127.0.0.1:5000``, ``loop://``, ...
    baud : int
        9600 or 2400.
    write_timeout : float
        A write blocked this long [s] is a dropped link.
    """

    def __init__(self, url: str, baud: int = 9600, write_timeout: float = 1.0):
        self.url = url
        self.baud = check_baud(baud)
        try:
            import serial  # noqa: PLC0415 - optional dependency, imported when used
        except ImportError:  # pragma: no cover - depends on the environment
            raise RollerbladerError(
                "talking to the servo controller needs pyserial: pip install "
                "'rollerblader[hardware]'") from None
        self._serial_mod = serial
        try:
            self._port = serial.serial_for_url(url, baudrate=self.baud, bytesize=8,
                                               parity="N", stopbits=1, timeout=0,
                                               write_timeout=write_timeout)
        except (serial.SerialException, ValueError, OSError) as exc:
            raise LinkError(f"cannot open port {url!r}: {_one_line(exc)}") from None
        self.bytes_written = 0

    def write(self, data: bytes) -> None:
        """Send ``data``; raise :class:`LinkError` if the link has dropped.

        Parameters
        ----------
        data : bytes
            The bytes to send.
        """
        try:
            n = self._port.write(data)
        except (self._serial_mod.SerialException, OSError) as exc:
            raise LinkError(f"write to {self.url!r} failed: {_one_line(exc)}") from None
        if n is not None and n != len(data):
            raise LinkError(f"write to {self.url!r} sent {n} of {len(data)} bytes")
        self.bytes_written += len(data)

    def poll(self) -> None:
        """Notice a link the other end has closed (a socket's end of file) before the next
        write; anything the controller sent is read and discarded."""
        try:
            waiting = self._port.in_waiting
            if waiting:
                self._port.read(waiting)
        except (self._serial_mod.SerialException, OSError) as exc:
            raise LinkError(f"link {self.url!r} dropped: {_one_line(exc)}") from None

    def close(self, flush: bool = True) -> None:
        """Let the last bytes go out (unless ``flush`` is False), then close.

        Parameters
        ----------
        flush : bool, optional
            Wait for the last bytes to go out first (default True).
        """
        try:
            if flush:
                self._port.flush()
        except (self._serial_mod.SerialException, OSError):
            pass
        finally:
            try:
                self._port.close()
            except (self._serial_mod.SerialException, OSError):
                pass


class DryRunLink:
    """A link that sends nothing and prints what would be sent, one frame a line.

    Parameters
    ----------
    out : text stream
        Where to print (stdout by default).
    rate : float
        Frame rate [Hz], for the printed times.
    labels : sequence of str, optional
        A label per frame (its phase), printed beside it.
    """

    def __init__(self, out: IO[str] | None = None, rate: float = 40.0,
                 labels: Sequence[str] | None = None):
        self.out = out or sys.stdout
        self.rate = rate
        self.labels = labels
        self.frames: list[bytes] = []
        self.bytes_written = 0

    def write(self, data: bytes) -> None:
        """Print one frame (its number, time, label, positions and bytes) instead of sending it.

        Parameters
        ----------
        data : bytes
            The frame's packets.
        """
        k = len(self.frames)
        self.frames.append(bytes(data))
        self.bytes_written += len(data)
        positions = " ".join(f"{data[i + 2]:3d}" for i in range(0, len(data), 3))
        label = self.labels[k] if self.labels is not None and k < len(self.labels) else ""
        print(f"{k:6d} {k / self.rate:9.3f}  {label:<9} {positions}   {data.hex(' ')}",
              file=self.out)

    def poll(self) -> None:
        pass

    def close(self, flush: bool = True) -> None:
        """Nothing to close; the frames printed are the record.

        Parameters
        ----------
        flush : bool, optional
            Ignored (there is nothing to flush).
        """
        pass


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def describe_link(baud: int, rate: float, servos: int = 6) -> str:
    """One line: bytes per frame, time on the line, fraction of capacity.

    Parameters
    ----------
    baud : int
        Line speed [baud], 9600 or 2400.
    rate : float
        Frames per second [Hz].
    servos : int, optional
        Packets per frame (default 6).
    """
    use = check_link(baud, rate, servos)
    return (f"{rate:g} Hz x {servos * PACKET_BYTES} bytes at {baud} baud "
            f"({1000 * frame_time(baud, servos):.2f} ms of every {1000 / rate:.2f} ms, "
            f"{100 * use:.0f}% of the line)")
