"""A MiniSSC II emulator: takes the byte stream on TCP or a pseudo-terminal, checks its
framing, records every servo position with its arrival time, writes CSV.

Framing follows the controller: a packet is ``255, servo, position``; any 255 starts a
new packet (resync), so a packet cut short by a stray sync byte is counted as broken and
dropped; bytes outside a packet that are not 255 are counted as bad and skipped. Servo
numbers outside the board's range (0..7 by default) are counted and ignored, as the real
board ignores packets for another board on the same line.

The emulator also keeps a virtual UART: bytes that arrive faster than the baud rate
could carry them pile up in a backlog (``max_backlog``), which tells whether a stream
sent over a fast socket would have fitted on the real 9600-baud line.

CSV columns: ``t_s`` (arrival time, seconds after the first packet), ``servo`` (the
servo number), ``position`` (0..254) and, when a calibration is given, ``name`` and
``angle_deg`` (the servo angle that position means).
"""

from __future__ import annotations

import csv
import math
import os
import select
import socket
import threading
import time
import tty
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write
from .._validation import ParameterError, RollerbladerError
from .calibration import Calibration
from .minissc import BITS_PER_BYTE, SYNC, check_baud

POLL = 0.05  # s, how often the server threads look at their stop flag


@dataclass(frozen=True)
class Record:
    """One packet as received: arrival time [s, the emulator's clock], servo, position.

    Parameters
    ----------
    t : float
        Arrival time [s, the emulator's clock].
    servo : int
        MiniSSC II servo number.
    position : int
        Position count (0..254).
    """

    t: float
    servo: int
    position: int


class MiniSSCParser:
    """Incremental parser of a MiniSSC II byte stream.

    Parameters
    ----------
    channels : iterable of int
        Servo numbers this board answers to.
    """

    def __init__(self, channels: Iterable[int] = range(8)):
        self.channels = frozenset(int(c) for c in channels)
        self._state = 0          # 0: want sync, 1: want servo, 2: want position
        self._servo = 0
        self.bytes = 0
        self.packets = 0
        self.bad_bytes = 0       # bytes outside any packet that were not a sync
        self.broken = 0          # packets cut short by a sync byte
        self.other_board = 0     # packets for servo numbers this board does not have

    def feed(self, data: bytes, t: float) -> list[Record]:
        """Parse ``data`` received at time ``t`` [s]; returns the complete packets.

        Parameters
        ----------
        data : bytes
            The bytes received.
        t : float
            Their arrival time [s].
        """
        out: list[Record] = []
        for b in data:
            self.bytes += 1
            if b == SYNC:
                if self._state != 0:
                    self.broken += 1
                    self.bad_bytes += self._state  # the partial packet's bytes
                self._state = 1
            elif self._state == 0:
                self.bad_bytes += 1
            elif self._state == 1:
                self._servo = b
                self._state = 2
            else:
                self._state = 0
                if self._servo in self.channels:
                    self.packets += 1
                    out.append(Record(t, self._servo, b))
                else:
                    self.other_board += 1
        return out

    @property
    def pending(self) -> int:
        """Bytes of an unfinished packet at the end of what was fed."""
        return self._state


class Emulator:
    """A MiniSSC II that listens on TCP or a pseudo-terminal and records what it gets.

    Parameters
    ----------
    channels : iterable of int
        Servo numbers the board answers to (0..7 by default).
    baud : int
        Line speed of the emulated board (9600 or 2400), for the backlog check.
    clock : callable
        Arrival time stamps [s]; ``time.monotonic`` by default (the streamer's clock).
    close_after_bytes : int, optional
        Drop the connection after this many bytes (to test a dropped link).

    Notes
    -----
    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, channels: Iterable[int] = range(8), baud: int = 9600,
                 clock: Callable[[], float] = time.monotonic,
                 close_after_bytes: int | None = None):
        self.parser = MiniSSCParser(channels)
        self.baud = check_baud(baud)
        self.clock = clock
        self.close_after_bytes = close_after_bytes
        self.records: list[Record] = []
        self.connections = 0
        self.max_backlog = 0.0
        self._uart_free = -math.inf
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._client: socket.socket | None = None
        self._server: socket.socket | None = None
        self._fds: list[int] = []
        self.address: tuple[str, int] | None = None
        self.pty_path: str | None = None
        self.disconnected = threading.Event()

    # -- receiving ----------------------------------------------------------------------
    def feed(self, data: bytes, t: float | None = None) -> list[Record]:
        """Take bytes as if they had arrived at time ``t`` (default: now).

        Parameters
        ----------
        data : bytes
            The bytes received.
        t : float, optional
            Their arrival time [s, the emulator's clock]; now when None.
        """
        t = self.clock() if t is None else t
        with self._lock:
            start = max(self._uart_free, t)
            self._uart_free = start + len(data) * BITS_PER_BYTE / self.baud
            self.max_backlog = max(self.max_backlog, self._uart_free - t)
            recs = self.parser.feed(data, t)
            self.records.extend(recs)
            self._changed.notify_all()
        return recs

    def wait_for(self, packets: int, timeout: float) -> bool:
        """Wait until ``packets`` packets have been recorded, at most ``timeout`` [s].

        Parameters
        ----------
        packets : int
            Number of packets to wait for.
        timeout : float
            Longest wait [s].
        """
        deadline = time.monotonic() + timeout
        with self._lock:
            while len(self.records) < packets:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._changed.wait(left)
        return True

    def wait_disconnect(self, timeout: float) -> bool:
        """Wait until a connection has closed, at most ``timeout`` [s].

        Parameters
        ----------
        timeout : float
            Longest wait [s].
        """
        return self.disconnected.wait(timeout)

    # -- serving ------------------------------------------------------------------------
    def listen_tcp(self, host: str = "127.0.0.1", port: int = 0, once: bool = False
                   ) -> tuple[str, int]:
        """Listen on ``host:port`` (port 0: any free port) in a background thread;
        returns the address actually bound. Clients are served one after the other
        (only one while ``once``).

        Parameters
        ----------
        host : str, optional
            Address to listen on (default the loopback, ``127.0.0.1``).
        port : int, optional
            TCP port; 0 (default) for any free port.
        once : bool, optional
            Serve one client only, then stop listening.
        """
        if not 0 <= port <= 65535:
            raise ParameterError("port", port, "an integer in 0..65535")
        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            srv.bind((host, port))
        except OSError as exc:
            srv.close()
            raise RollerbladerError(f"cannot listen on {host}:{port}: {exc.strerror or exc}"
                                    ) from None
        srv.listen(1)
        self._server = srv
        self.address = srv.getsockname()[:2]
        th = threading.Thread(target=self._serve_tcp, args=(srv, once), daemon=True,
                              name="minissc-emulator-tcp")
        th.start()
        self._threads.append(th)
        return self.address

    def _serve_tcp(self, srv: socket.socket, once: bool) -> None:
        while not self._stop.is_set():
            r, _, _ = select.select([srv], [], [], POLL)
            if not r:
                continue
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            with self._lock:
                self._client = conn
                self.connections += 1
            received = 0
            try:
                while not self._stop.is_set():
                    r, _, _ = select.select([conn], [], [], POLL)
                    if not r:
                        continue
                    data = conn.recv(4096)
                    if not data:
                        break
                    if self.close_after_bytes is not None:
                        data = data[: max(0, self.close_after_bytes - received)]
                    received += len(data)
                    self.feed(data)
                    if self.close_after_bytes is not None and received >= self.close_after_bytes:
                        break
            except OSError:
                pass
            finally:
                with self._lock:
                    self._client = None
                try:
                    conn.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
                conn.close()
                self.disconnected.set()
            if once:
                return

    def disconnect(self) -> None:
        """Drop the current TCP connection (a cable pulled out)."""
        with self._lock:
            conn = self._client
        if conn is not None:
            try:
                conn.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def open_pty(self) -> str:
        """Open a pseudo-terminal and serve its master side; returns the path of the
        terminal (``/dev/pts/N``) a driver opens like a serial port."""
        master, slave = os.openpty()
        tty.setraw(slave)
        tty.setraw(master)
        self._fds += [master, slave]
        self.pty_path = os.ttyname(slave)
        th = threading.Thread(target=self._serve_pty, args=(master,), daemon=True,
                              name="minissc-emulator-pty")
        th.start()
        self._threads.append(th)
        return self.pty_path

    def _serve_pty(self, master: int) -> None:
        while not self._stop.is_set():
            r, _, _ = select.select([master], [], [], POLL)
            if not r:
                continue
            try:
                data = os.read(master, 4096)
            except OSError:  # EIO: no process has the terminal open any more
                time.sleep(POLL)
                continue
            if data:
                self.feed(data)

    def close(self) -> None:
        """Stop serving and close every socket and terminal."""
        self._stop.set()
        for th in self._threads:
            th.join(timeout=2.0)
        if self._server is not None:
            self._server.close()
            self._server = None
        for fd in self._fds:
            try:
                os.close(fd)
            except OSError:
                pass
        self._fds = []

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- results ------------------------------------------------------------------------
    def snapshot(self) -> list[Record]:
        with self._lock:
            return list(self.records)

    def positions(self) -> dict[int, int]:
        """The last position received for each servo."""
        out: dict[int, int] = {}
        for r in self.snapshot():
            out[r.servo] = r.position
        return out

    def series(self, servo: int) -> tuple[np.ndarray, np.ndarray]:
        """Arrival times [s] and positions received for one servo.

        Parameters
        ----------
        servo : int
            MiniSSC II servo number.
        """
        recs = [r for r in self.snapshot() if r.servo == servo]
        return (np.array([r.t for r in recs], dtype=float),
                np.array([r.position for r in recs], dtype=np.int64))

    def summary(self) -> dict[str, Any]:
        """What was received so far, JSON-ready.

        Returns
        -------
        dict
            ``packets`` and ``bytes`` received; ``span_s``, the time from the first packet
            to the last [s]; ``connections`` accepted; ``bad_bytes``, ``broken_packets``
            and ``other_board`` (framing faults, see the module's docstring); ``baud``
            [bit/s] and ``max_backlog_s``, the largest backlog of the virtual UART at that
            rate [s]; ``last_positions``, the last position count (0..254) of each servo,
            keyed by servo number (as text, like JSON).
        """
        p = self.parser
        recs = self.snapshot()
        return {
            "packets": p.packets,
            "bytes": p.bytes,
            "span_s": recs[-1].t - recs[0].t if recs else 0.0,
            "connections": self.connections,
            "bad_bytes": p.bad_bytes,
            "broken_packets": p.broken,
            "other_board": p.other_board,
            "baud": self.baud,
            "max_backlog_s": self.max_backlog,
            "last_positions": {str(k): v for k, v in sorted(self.positions().items())},
        }

    def report(self) -> str:
        """One line for the terminal (also ``str(emulator)``): :meth:`summary` in words."""
        s = self.summary()
        last = " ".join(f"{k}:{v}" for k, v in s["last_positions"].items())
        return (f"{s['packets']} packets ({s['bytes']} bytes) in {s['span_s']:.2f} s over "
                f"{s['connections']} connection(s); framing: {s['bad_bytes']} bad bytes, "
                f"{s['broken_packets']} broken packets, {s['other_board']} for another "
                f"board; largest backlog at {s['baud']} baud "
                f"{1000 * s['max_backlog_s']:.1f} ms; last positions {last or '-'}")

    def __str__(self) -> str:
        return self.report()

    def to_csv(self, path: str | Path, calibration: Calibration | None = None) -> Path:
        """Write what was received (see the module's docstring for the columns).

        Parameters
        ----------
        path : str or pathlib.Path
            The CSV file to write.
        calibration : Calibration, optional
            With it, each row also names the servo and gives its angle [deg].
        """
        return write_records(path, self.snapshot(), calibration)


def write_records(path: str | Path, records: list[Record],
                  calibration: Calibration | None = None) -> Path:
    """Write records as CSV: ``t_s,servo,position[,name,angle_deg]``.

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file to write.
    records : list of Record
        Packets in the order received.
    calibration : Calibration, optional
        With it, each row also names the servo and gives its angle [deg].
    """
    t0 = records[0].t if records else 0.0

    def write(fh) -> None:
        w = csv.writer(fh)
        head = ["t_s", "servo", "position"]
        if calibration is not None:
            head += ["name", "angle_deg"]
        w.writerow(head)
        for r in records:
            row: list[object] = [f"{r.t - t0:.6f}", r.servo, r.position]
            if calibration is not None:
                s = calibration.by_channel(r.servo)
                row += (["", ""] if s is None else
                        [s.name, f"{math.degrees(float(s.angle(r.position))):.4f}"])
            w.writerow(row)
    return atomic_write(path, write, "emulator CSV", newline="")


def read_records(path: str | Path) -> list[Record]:
    """Read an emulator CSV back (times relative to its first packet).

    Parameters
    ----------
    path : str or pathlib.Path
        The emulator's CSV file.
    """
    p = Path(path)
    if not p.is_file():
        raise RollerbladerError(f"emulator CSV {str(p)!r}: no such file")
    out = []
    with p.open(newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames is None or not {"t_s", "servo", "position"} <= set(
                reader.fieldnames):
            raise RollerbladerError(f"emulator CSV {str(p)!r}: expected columns t_s, servo, "
                                    "position")
        for i, row in enumerate(reader, start=2):
            try:
                out.append(Record(float(row["t_s"]), int(row["servo"]), int(row["position"])))
            except (TypeError, ValueError):
                raise RollerbladerError(f"emulator CSV {str(p)!r}, line {i}: not a number"
                                        ) from None
    return out


def received_counts(records: list[Record], channels: tuple[int, ...]) -> np.ndarray:
    """Frames (m, len(channels)) rebuilt from records: a frame is complete once every
    channel has been received since the previous frame, in any order.

    Parameters
    ----------
    records : list of Record
        Packets in the order received.
    channels : tuple of int
        Servo numbers of one frame, in the frame's column order.
    """
    index = {c: k for k, c in enumerate(channels)}
    rows: list[list[int]] = []
    cur: dict[int, int] = {}
    for r in records:
        if r.servo not in index:
            continue
        cur[r.servo] = r.position
        if len(cur) == len(channels):
            rows.append([cur[c] for c in channels])
            cur = {}
    return np.array(rows, dtype=np.int64).reshape(-1, len(channels))
