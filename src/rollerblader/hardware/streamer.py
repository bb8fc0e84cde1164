"""Streaming frames at a fixed rate, with a clean stop and a loud failure.

Scheduling is by absolute deadline: frame k is due at ``t0 + k / rate`` on a monotonic
clock, and the streamer sleeps until that instant rather than "one period after the last
send", so the time spent writing and the sleep's own overshoot never add up: the last
frame of an hour-long run is as close to its deadline as the first. If the process falls
more than a whole period behind (a pause of the machine), the frames whose time has
passed are skipped, never sent in a burst, so the robot stays on the gait's clock; the
last frame is never skipped. The clock and the sleep can be injected (tests, dry runs).

Stopping: :class:`Stop` is set by :func:`stop_on_signals` on SIGINT (Ctrl-C) or SIGTERM,
or by the caller. The streamer then asks for an abort ramp from the pose it last sent to
the safe pose, streams that on the same schedule, and closes the port. A second signal
during that ramp stops at once (the controller holds the last position sent).

A link that drops (a write fails, the socket's other end closes) ends the stream with
:attr:`StreamResult.error` set to a one-line reason; nothing more can be sent then.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .._validation import finite
from .minissc import LinkError, frame


class Link(Protocol):
    """What the streamer writes to: a serial link, a dry run, or a test double."""

    def write(self, data: bytes) -> None:
        """Send one frame.

        Parameters
        ----------
        data : bytes
            The frame's packets.
        """

    def poll(self) -> None:
        """Notice a link the other end has closed before the next write."""

    def close(self, flush: bool = True) -> None:
        """Close the link.

        Parameters
        ----------
        flush : bool, optional
            Let the last bytes go out first (default True).
        """


class Stop:
    """A request to stop a stream: first a graceful one (ramp to the safe pose), then,
    if asked again, a hard one (stop sending at once)."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.hard = threading.Event()
        self.reason: str | None = None

    def request(self, reason: str = "stop requested") -> None:
        """Ask the stream to stop: the first request gracefully (ramp to the safe pose), a
        second one at once.

        Parameters
        ----------
        reason : str, optional
            Why, as reported in the stream's result.
        """
        if self.event.is_set():
            self.hard.set()
        else:
            self.reason = reason
            self.event.set()

    def is_set(self) -> bool:
        return self.event.is_set()


@contextmanager
def stop_on_signals(stop: Stop, signals: Sequence[int] = (signal.SIGINT, signal.SIGTERM)
                    ) -> Iterator[Stop]:
    """While active, the ``signals`` (default SIGINT and SIGTERM) request ``stop`` instead
    of killing the process mid-frame. Installs nothing outside the main thread (where
    Python cannot).

    Parameters
    ----------
    stop : Stop
        The stop to request.
    signals : sequence of int, optional
        Signal numbers to catch (default SIGINT and SIGTERM).
    """
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum: int, _frame: object) -> None:
        stop.request(signal.Signals(signum).name)

    old = {s: signal.signal(s, handler) for s in signals}
    try:
        yield stop
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@dataclass
class StreamResult:
    """What a stream did.

    Attributes
    ----------
    rate : float
        Frame rate [Hz].
    planned : int
        Frames in the plan.
    sent : int
        Frames written (plan and abort ramp).
    plan_sent : int
        Plan frames written.
    skipped : int
        Frames skipped because their deadline had passed by more than a period.
    t0 : float
        Clock time of frame 0's deadline [s].
    send_times : ndarray
        Clock time at which each sent frame's write began [s].
    deadlines : ndarray
        Each sent frame's deadline [s].
    sources : ndarray of int
        Plan index of each sent frame, or -1 for abort ramp frames.
    stopped : str or None
        Why the stream stopped early (``SIGINT``, ``SIGTERM``, ...), if it did.
    abort_frames : int
        Frames of the abort ramp sent.
    hard_stopped : bool
        Whether a second stop cut the abort ramp short.
    error : str or None
        One line saying how the link dropped, if it did.
    """

    rate: float
    planned: int
    t0: float = 0.0
    sent: int = 0
    plan_sent: int = 0
    skipped: int = 0
    send_times: np.ndarray = field(default_factory=lambda: np.empty(0))
    deadlines: np.ndarray = field(default_factory=lambda: np.empty(0))
    sources: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=int))
    stopped: str | None = None
    abort_frames: int = 0
    hard_stopped: bool = False
    error: str | None = None

    @property
    def lateness(self) -> np.ndarray:
        """How late each write began [s]."""
        return self.send_times - self.deadlines

    @property
    def completed(self) -> bool:
        return self.error is None and self.stopped is None and self.plan_sent + self.skipped \
            == self.planned

    def summary(self) -> dict[str, Any]:
        """What was sent, JSON-ready.

        Returns
        -------
        dict
            ``rate_hz`` [Hz]; ``planned``, ``sent``, ``plan_sent``, ``skipped`` and
            ``abort_frames`` (frame counts, see the attributes); ``duration_s``, from frame
            0's deadline to the last write [s] (0 when nothing was sent);
            ``lateness_median_s`` and ``lateness_max_s``, how late the writes began [s]
            (None when nothing was sent); ``completed``; ``stopped``, ``hard_stopped``
            and ``error`` (why it ended early, if it did).
        """
        late = self.lateness
        return {
            "rate_hz": self.rate,
            "planned": self.planned,
            "sent": self.sent,
            "plan_sent": self.plan_sent,
            "skipped": self.skipped,
            "abort_frames": self.abort_frames,
            "duration_s": float(self.send_times[-1] - self.t0) if self.sent else 0.0,
            "lateness_median_s": float(np.median(late)) if self.sent else None,
            "lateness_max_s": float(late.max()) if self.sent else None,
            "completed": self.completed,
            "stopped": self.stopped,
            "hard_stopped": self.hard_stopped,
            "error": self.error,
        }

    def report(self) -> str:
        """One line for the terminal (also ``str(result)``): frames sent, time, lateness."""
        s = self.summary()
        if not s["sent"]:
            return "no frame sent"
        return (f"{s['sent']} frames sent in {s['duration_s']:.2f} s, lateness median "
                f"{1000 * s['lateness_median_s']:.2f} ms, max "
                f"{1000 * s['lateness_max_s']:.2f} ms, {s['skipped']} skipped")

    def __str__(self) -> str:
        return self.report()


class Streamer:
    """Sends frames of position counts at a fixed rate on absolute deadlines.

    Parameters
    ----------
    link : Link
        Where frames go (:class:`~rollerblader.hardware.minissc.SerialLink`, a dry run).
    channels : sequence of int
        Servo number of each column of a frame.
    rate : float
        Frames per second [Hz].
    stop : Stop, optional
        Stop requests (from signals or the caller).
    clock : callable, optional
        Monotonic time [s]; ``time.monotonic`` by default.
    sleep : callable, optional
        Sleeps for a duration [s]; by default waits on the stop request, so a stop wakes
        it at once.
    on_frame : callable, optional
        Called after each frame is sent with (number of frames sent, plan index or -1).
    record : callable, optional
        Called after each frame is written, before the next one, as ``record(send_time,
        deadline, source, counts)``: clock times [s], plan index or -1 for an abort-ramp
        frame, and the counts sent (see :class:`~rollerblader.hardware.record.SentLog`).
    """

    def __init__(self, link: Link, channels: Sequence[int], rate: float,
                 stop: Stop | None = None, clock: Callable[[], float] | None = None,
                 sleep: Callable[[float], object] | None = None,
                 on_frame: Callable[[int, int], None] | None = None,
                 record: Callable[[float, float, int, np.ndarray], None] | None = None):
        self.link = link
        self.channels = tuple(int(c) for c in channels)
        self.rate = finite("rate", rate, low=0.0, low_open=True)
        self.stop = stop or Stop()
        self.clock = clock or time.monotonic
        self.sleep = sleep or self.stop.event.wait
        self.on_frame = on_frame
        self.record = record

    def run(self, counts: np.ndarray,
            abort: Callable[[int], np.ndarray] | None = None) -> StreamResult:
        """Stream ``counts`` (n, 6), frame k due at ``t0 + k / rate``.

        Parameters
        ----------
        counts : ndarray of int (n, len(channels))
            The frames.
        abort : callable, optional
            Given the plan index of the last frame sent, returns the frames (m, 6) of the
            ramp to the safe pose, streamed on a stop request.

        Returns
        -------
        StreamResult
            The link is closed in every case.
        """
        counts = np.asarray(counts)
        n = len(counts)
        period = 1.0 / self.rate
        res = StreamResult(self.rate, n)
        send_times: list[float] = []
        deadlines: list[float] = []
        sources: list[int] = []
        queue, qi, slot = counts, 0, 0
        aborting = False
        last_plan = -1
        frames_bytes = [frame(self.channels, row) for row in counts]
        t0 = self.clock()
        res.t0 = t0
        try:
            while True:
                if self.stop.hard.is_set() and aborting:
                    res.hard_stopped = True
                    break
                if self.stop.is_set() and not aborting:
                    aborting = True
                    res.stopped = self.stop.reason or "stop requested"
                    if abort is None or last_plan < 0:
                        break
                    queue = np.asarray(abort(last_plan))
                    frames_bytes = [frame(self.channels, row) for row in queue]
                    qi = 0
                if qi >= len(queue):
                    break
                deadline = t0 + slot * period
                now = self.clock()
                if now < deadline:
                    self.sleep(deadline - now)
                    continue
                if now - deadline >= period and qi < len(queue) - 1:
                    skip = min(int((now - deadline) // period), len(queue) - 1 - qi)
                    qi += skip
                    slot += skip
                    res.skipped += skip
                    deadline = t0 + slot * period
                send_times.append(now)
                deadlines.append(deadline)
                self.link.write(frames_bytes[qi])
                src = -1 if aborting else qi
                sources.append(src)
                if self.record is not None:
                    self.record(now, deadline, src, queue[qi])
                res.sent += 1
                if aborting:
                    res.abort_frames += 1
                else:
                    res.plan_sent += 1
                    last_plan = qi
                qi += 1
                slot += 1
                self.link.poll()
                if self.on_frame is not None:
                    self.on_frame(res.sent, src)
        except LinkError as exc:
            res.error = str(exc)
            if len(sources) < len(send_times):  # the failed write was not a sent frame
                send_times.pop()
                deadlines.pop()
        finally:
            res.send_times = np.array(send_times)
            res.deadlines = np.array(deadlines)
            res.sources = np.array(sources, dtype=int)
            self.link.close(flush=res.error is None and not res.hard_stopped)
        return res


class VirtualClock:
    """A clock that only moves when slept on: dry runs and tests stream instantly.

    Call it for the time [s]; :meth:`tick` advances it (e.g. called from a link's write,
    to model a slow write).

    Parameters
    ----------
    start : float, optional
        The time it starts at [s] (default 0).
    overshoot : float, optional
        Added to every sleep [s], to model a late wake-up (default 0).
    """

    def __init__(self, start: float = 0.0, overshoot: float = 0.0):
        self.now = start
        self.overshoot = overshoot

    def __call__(self) -> float:
        return self.now

    def sleep(self, dt: float) -> None:
        """Advance the time by ``dt`` (never backwards) plus the overshoot.

        Parameters
        ----------
        dt : float
            Time to sleep [s].
        """
        self.now += max(dt, 0.0) + self.overshoot

    def tick(self, dt: float) -> None:
        """Advance the time by ``dt``, as a slow write would take it.

        Parameters
        ----------
        dt : float
            Time taken [s].
        """
        self.now += dt
