"""The prototype as a plant: each cycle's gait streamed to the servos, the pose measured
by the overhead camera's tracker at the cycle boundary.

:class:`PrototypePlant` has the interface of :class:`~rollerblader.control.SimulatedPlant`
(``state`` and ``step(gait)``), so :func:`~rollerblader.control.follow_path` and
:func:`~rollerblader.control.teleop.teleoperate` drive it unchanged.

* **Servos** (:class:`ServoStream`): one link held open for the whole run. :meth:`open`
  holds the safe pose, then ramps to the family's join shape at the safe speed; each
  :meth:`step` streams the cycle's frames (gait times 1/rate .. T, checked for reach,
  limits and servo speed before the first byte, as ``servo play`` does) on absolute
  deadlines, the first one period after the last frame of the cycle before; between
  cycles nothing is sent and the servos hold the join. :meth:`close` ramps back to the
  safe pose. A stop (Ctrl-C, SIGTERM) during a cycle ramps from the last frame sent to
  the safe pose (a second one stops at once); between cycles, the next step streams
  nothing and the close ramps out.
* **Camera** (:class:`CameraFeed`): a thread reads frames (a camera index or a video file
  through OpenCV, or an MJPEG stream at ``http://`` with each part's ``X-Timestamp``,
  as the hardware-in-the-loop world serves it) and runs the tracker on each.
* **The measurement.** After a cycle's last frame (time t_end) the legs are held still
  at the join, so the robot rolls on at a constant velocity. The plant waits for the
  frames up to t_end + ``measure`` and fits a straight line to the poses tracked in
  [t_end, t_end + measure]: its value at t_end is the pose at the boundary, its slope the
  velocity (in the body frame; None with ``velocity=False``, or with fewer than
  ``MIN_VELOCITY_FRAMES`` frames over 60 % of that time: a noisy velocity would make a
  wrong correction). *Latency*: a frame is
  taken at the time its source stamps it (an MJPEG part's ``X-Timestamp``, else the
  time it was read less ``latency``); the controller's thinking time is spent with the
  legs held, the robot rolling on at that velocity (on the model: at rest).
* **A lost marker.** A cycle whose boundary has no tracked frame within ``timeout`` is
  dead-reckoned: its end pose is the model's motion for that gait from the last pose
  (velocity unknown), and the plant says so (``lost_cycles``, the ``on_lost``
  callback). ``max_lost`` such cycles in a row raise :class:`CameraLost`; the caller
  then ramps the servos to the safe pose.
"""

from __future__ import annotations

import math
import os
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from urllib.parse import urlparse

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite
from ..gaits import Gait
from ..model.robot import Robot
from ..trajectory import Trajectory
from .plant import PlantState

#: Fewest tracked frames (spanning 60 % of the measuring time) a velocity is fitted to.
MIN_VELOCITY_FRAMES = 4


class CameraLost(RollerbladerError):
    """The marker (or the camera) was lost for too many cycle boundaries in a row."""


class Stopped(RollerbladerError):
    """A stop request (Ctrl-C, SIGTERM) ended the run; the servos were ramped to the safe
    pose (or, after a second request, hold their last position)."""


# -- the camera ------------------------------------------------------------------------------
class MjpegReader:
    """Frames of a Motion-JPEG stream over HTTP (``multipart/x-mixed-replace``).

    Each part's ``X-Timestamp`` header (wall-clock seconds, as mjpg-streamer and the
    hardware-in-the-loop world send it) dates the frame; without it the frame is dated
    when it is read.

    Parameters
    ----------
    url : str
        ``http://HOST:PORT/PATH``.
    timeout : float
        Longest wait for the connection and for each read [s].
    """

    def __init__(self, url: str, timeout: float = 5.0):
        u = urlparse(url)
        if u.scheme != "http" or not u.hostname:
            raise ParameterError("--camera", url, "a camera index, a video file or an "
                                 "http://HOST:PORT/ MJPEG stream")
        self.url = url
        try:
            self._sock = socket.create_connection((u.hostname, u.port or 80), timeout)
        except OSError as exc:
            raise RollerbladerError(f"camera {url!r}: cannot connect: "
                                    f"{exc.strerror or exc}") from None
        path = (u.path or "/") + (f"?{u.query}" if u.query else "")
        self._sock.sendall(f"GET {path} HTTP/1.0\r\nHost: {u.hostname}\r\n\r\n".encode())
        self._f = self._sock.makefile("rb")
        status = self._f.readline().decode("latin-1").strip()
        headers = self._headers()
        ctype = headers.get("content-type", "")
        if " 200" not in status or "multipart" not in ctype:
            self.close()
            raise RollerbladerError(f"camera {url!r}: not an MJPEG stream ({status!r}, "
                                    f"content type {ctype!r})")
        self._sock.settimeout(None)  # a slow frame is waited for; close() ends the wait

    def _headers(self) -> dict[str, str]:
        out: dict[str, str] = {}
        while True:
            line = self._f.readline()
            if not line:
                raise EOFError
            text = line.decode("latin-1").strip()
            if not text:
                return out
            k, _, v = text.partition(":")
            out[k.strip().lower()] = v.strip()

    def read(self) -> tuple[float, np.ndarray] | None:
        """The next frame: (monotonic time it shows [s], BGR image), or None at the end."""
        from ..tracking._optional import cv2 as _cv2

        cv2 = _cv2()

        try:
            line = b""
            while not line.strip().startswith(b"--"):
                line = self._f.readline()
                if not line:
                    return None
            h = self._headers()
            n = int(h.get("content-length", "0"))
            data = self._f.read(n) if n > 0 else b""
            got = time.monotonic()
        except (OSError, EOFError, ValueError):
            return None
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            return None
        t = got
        if "x-timestamp" in h:
            try:
                t = got - (time.time() - float(h["x-timestamp"]))
            except ValueError:
                pass
        return t, img

    def close(self) -> None:
        """Close the connection."""
        try:
            self._f.close()
        finally:
            self._sock.close()


def camera_source(source) -> str | int:
    """A camera index, a video file or an ``http://`` MJPEG URL, checked (before anything
    moves); ParameterError for anything else.

    Parameters
    ----------
    source : str or int
        What ``--camera`` gave.
    """
    from ..tracking.video import parse_source

    src = source if isinstance(source, int) else parse_source(str(source))
    if isinstance(src, str) and "://" in src and not (
            src.startswith("http://") and urlparse(src).hostname):
        raise ParameterError("--camera", src, "a camera index, a video file or an "
                             "http://HOST:PORT/ MJPEG stream")
    if isinstance(src, str) and "://" not in src and not os.path.isfile(src):
        raise ParameterError("--camera", src, "a camera index, a video file that exists, "
                             "or an http://HOST:PORT/ MJPEG stream")
    return src


@dataclass(frozen=True)
class Sighting:
    """One camera frame's tracking outcome.

    Attributes
    ----------
    t : float
        The time the frame shows [s, monotonic clock].
    pose : numpy.ndarray or None
        (x [m], y [m], theta [rad]) of the marker, None where it was not found.
    status : str
        The tracker's status (``ok`` or why not).
    """

    t: float
    pose: np.ndarray | None
    status: str


class CameraFeed:
    """A thread that reads a camera and tracks the marker in every frame.

    Parameters
    ----------
    source : str or int
        A camera index, a video file (played at its frame rate, as if live), or an
        ``http://`` MJPEG stream.
    calibration : tracking.Calibration
        Pixels to floor.
    options : tracking.TrackerOptions
        Marker and tolerances.
    latency : float
        Subtracted from the read time of frames that carry no timestamp [s].
    """

    def __init__(self, source, calibration, options, latency: float = 0.0):
        from ..tracking.tracker import Tracker
        from ..tracking.video import VideoSource

        self.latency = finite("--latency", latency, low=0.0, high=5.0)
        self.tracker = Tracker(calibration, options)
        self.sightings: list[Sighting] = []
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self.error: str | None = None
        src = camera_source(source)
        self.name = str(source)
        self._mjpeg = self._video = None
        if isinstance(src, str) and src.startswith("http://"):
            self._mjpeg = MjpegReader(src)
        else:
            self._video = VideoSource(src)
        self._thread = threading.Thread(target=self._run, daemon=True, name="camera-feed")
        self._thread.start()

    def _frames(self):
        if self._mjpeg is not None:
            while not self._stop.is_set():
                got = self._mjpeg.read()
                if got is None:
                    return
                yield got
            return
        v = self._video
        start = time.monotonic()
        for fr in v:
            if self._stop.is_set():
                return
            if v.is_camera:
                yield time.monotonic() - self.latency, fr.image
            else:  # a file: at its frame rate, as if it were live
                due = start + fr.t
                wait = due - time.monotonic()
                if wait > 0:
                    self._stop.wait(wait)
                yield due, fr.image

    def _run(self) -> None:
        try:
            for t, img in self._frames():
                rec = self.tracker.update(img, t)
                pose = (np.array([rec.fit.x, rec.fit.y, rec.theta]) if rec.ok else None)
                with self._cond:
                    self.sightings.append(Sighting(t, pose, rec.status))
                    self._cond.notify_all()
        except Exception as exc:  # noqa: BLE001 - reported to the plant
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            with self._cond:
                self._stop.set()
                self._cond.notify_all()

    def wait_until(self, t: float, timeout: float, stop: threading.Event | None = None
                   ) -> bool:
        """Wait until a frame showing time ``t`` or later [s, monotonic] has been
        tracked, at most ``timeout`` [s]; False if none came.

        Parameters
        ----------
        t : float
            The time [s, monotonic clock].
        timeout : float
            Longest wait [s].
        stop : threading.Event, optional
            Give up when set.
        """
        end = time.monotonic() + timeout
        with self._cond:
            while not (self.sightings and self.sightings[-1].t >= t):
                left = end - time.monotonic()
                if left <= 0 or self._stop.is_set() or (stop is not None and stop.is_set()):
                    return False
                self._cond.wait(min(left, 0.05))
        return True

    def between(self, t0: float, t1: float) -> list[Sighting]:
        """The frames showing times in [t0, t1] [s, monotonic].

        Parameters
        ----------
        t0, t1 : float
            The interval [s].
        """
        with self._cond:
            return [s for s in self.sightings if t0 <= s.t <= t1]

    def close(self) -> None:
        """Stop reading and release the source."""
        self._stop.set()
        if self._mjpeg is not None:
            try:
                self._mjpeg._sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        self._thread.join(timeout=5.0)
        if self._mjpeg is not None:
            self._mjpeg.close()
        if self._video is not None:
            self._video.close()


# -- the servos ------------------------------------------------------------------------------
class _KeepOpen:
    """A link the streamer may 'close' after each cycle: only the last close closes it."""

    def __init__(self, link):
        self.link = link

    def write(self, data: bytes) -> None:
        self.link.write(data)

    def poll(self) -> None:
        self.link.poll()

    def close(self, flush: bool = True) -> None:
        if flush:
            try:
                self.link._port.flush()
            except Exception:  # noqa: BLE001 - a test link or a dry run has no port
                pass


@dataclass(frozen=True)
class Played:
    """A stream of frames that was sent.

    Attributes
    ----------
    t_start, t_end : float
        Send times of its first and last frame [s, monotonic].
    counts : numpy.ndarray
        The frames sent (m, 6), abort ramp included.
    what : str
        ``settle``/``ramp-in``, ``cycle``, ``ramp-out``.
    """

    t_start: float
    t_end: float
    counts: np.ndarray
    what: str


def _between_holds(gait: Gait) -> tuple[Gait, float]:
    """``gait`` between two cycles that hold its end shapes with both blades down, and
    where it starts in that sequence [s]: the blades' lift is then planned as in a run of
    joined cycles, which all start and end with both blades down at the join (a ``coast``
    lifts its blades at its start and lands them by its end, instead of holding them up
    across the boundaries). The gait alone if it cannot be so placed."""
    from ..gaits import gait_sequence
    from ..gaits.braking import move

    T = gait.period
    a, b = gait.shape(0.0).r, gait.shape(T).r
    try:
        return gait_sequence([(move("hold", a, a, T, True), 1), (gait, 1),
                              (move("hold", b, b, T, True), 1)],
                             name=gait.name), T
    except ParameterError:
        return gait, 0.0


class ServoStream:
    """The servos over one link held open for a run: ramp in, a cycle at a time, ramp out.

    Parameters
    ----------
    link : Link
        A :class:`~rollerblader.hardware.minissc.SerialLink` (or any streamer link).
    rig : Rig
        Leg geometry, calibration, lift and poses.
    rate : float
        Frames per second [Hz].
    stop : Stop, optional
        Stop requests (Ctrl-C).
    voltage, speed_fraction : float
        The servos' supply [V] and the fraction of their rated speed a gait may use.
    safe_speed : float
        Fastest servo speed of the ramps [rad/s].
    settle : float
        How long the safe pose is held before the ramp in [s].
    """

    def __init__(self, link, rig, rate: float, stop=None, voltage: float = 4.8,
                 speed_fraction: float = 1.0, safe_speed: float = math.radians(60.0),
                 settle: float = 1.0):
        from ..hardware.streamer import Stop

        self.link = link
        self.rig = rig
        self.rate = finite("rate", rate, low=1.0, high=200.0)
        self.stop = stop or Stop()
        self.voltage = voltage
        self.speed_fraction = speed_fraction
        self.safe_speed = safe_speed
        self.settle = finite("settle", settle, low=0.0, high=60.0)
        self.played: list[Played] = []
        self.skipped = 0  # frames skipped because this process fell behind
        self._last_task: np.ndarray | None = None
        self._last_deadline: float | None = None
        self._frames: dict[int, tuple[Gait, np.ndarray, np.ndarray]] = {}
        self.at_safe = True
        self.closed = False

    @property
    def channels(self) -> tuple[int, ...]:
        return self.rig.calibration.channels

    def gait_frames(self, gait: Gait) -> tuple[np.ndarray, np.ndarray]:
        """Counts (N, 6) and task (N, 2, 3) of one cycle of ``gait`` at gait times
        1/rate .. T, checked (reach, limits, servo speed) before anything is sent. The
        blades' lift is planned as between two cycles with both blades down at the join.

        Parameters
        ----------
        gait : Gait
            The cycle's gait.
        """
        from ..hardware.playback import check_gait, gait_task
        from ..hardware.servos import SpeedError

        hit = self._frames.get(id(gait))
        if hit is not None and hit[0] is gait:
            return hit[1], hit[2]
        n = max(1, math.ceil(gait.period * self.rate - 1e-9))
        played, t0 = _between_holds(gait)
        g_times = t0 + np.minimum(np.arange(0, n + 1) / self.rate, gait.period)
        check = check_gait(played, self.rig, 1, self.voltage, self.speed_fraction, g_times)
        if not check.speeds.ok:
            raise SpeedError(check.speeds)
        task, _, _ = gait_task(played, g_times, self.rig.lift)
        joints = np.stack([self.rig.leg.inverse(*(task[:, i, c] for c in range(3)))
                           for i in range(2)], axis=1)
        servo = self.rig.leg.servo_from_joints(joints).reshape(len(g_times), 6)
        counts = self.rig.calibration.to_counts(servo[1:], g_times[1:],
                                                f"in gait {gait.name!r}")
        if len(self._frames) > 512:
            self._frames.clear()
        self._frames[id(gait)] = (gait, counts, task[1:])
        return counts, task[1:]

    def _ramp(self, start: np.ndarray, end: np.ndarray, when: str) -> tuple[np.ndarray,
                                                                          np.ndarray]:
        from ..hardware.playback import ramp

        r = ramp(self.rig.leg, start, end, self.safe_speed, self.rig.lift.clearance, when)
        if r.series is None:
            return np.empty((0, 6), dtype=np.int64), np.empty((0, 2, 3))
        task, servo = r.frames(self.rig.leg, self.rate)
        return self.rig.calibration.to_counts(servo, when=when), task

    def _to_safe(self, task: np.ndarray, counts: np.ndarray) -> np.ndarray:
        from ..hardware.playback import servo_line

        safe = self.rig.pose("safe").task
        try:
            return self._ramp(task, safe, "abort ramp")[0]
        except RollerbladerError:
            _, _, safe_counts = self._safe()
            return servo_line(counts, safe_counts, self.rig.calibration, self.safe_speed,
                              self.rate)

    def _safe(self):
        from ..hardware.playback import pose_servo

        return pose_servo(self.rig, self.rig.pose("safe"))

    def _send(self, counts: np.ndarray, task: np.ndarray, what: str) -> None:
        from ..hardware.minissc import LinkError
        from ..hardware.streamer import Streamer

        if self.stop.is_set():
            raise Stopped(f"stopped by {self.stop.reason or 'request'} before the "
                          f"{what}")
        if not len(counts):
            return
        period = 1.0 / self.rate
        if self._last_deadline is not None:  # one period after the last frame
            wait = self._last_deadline + period - time.monotonic()
            if wait > 0:
                self.stop.event.wait(wait)
        streamer = Streamer(_KeepOpen(self.link), self.channels, self.rate, self.stop)
        res = streamer.run(counts, lambda k: self._to_safe(task[k], counts[k]))
        self.skipped += res.skipped
        if res.sent:
            self._last_deadline = float(res.deadlines[-1])
            sent = counts[res.sources[res.sources >= 0]]
            self.played.append(Played(float(res.send_times[0]), float(res.send_times[-1]),
                                      sent, what))
        if res.error is not None:
            raise LinkError(f"connection lost after {res.sent} frames of the {what}: "
                            f"{res.error}")
        if res.stopped is not None:
            self.at_safe = not res.hard_stopped
            how = ("stopped at once by a second signal, servos hold their last position"
                   if res.hard_stopped else
                   f"ramped to the safe pose in {res.abort_frames} frames")
            raise Stopped(f"{res.stopped} during the {what}; {how}")
        self._last_task = task[-1]
        self.at_safe = what == "ramp-out"

    def playable(self, gait: Gait) -> bool:
        """Whether one cycle of ``gait`` is within reach, the limits and the servos'
        speed (:meth:`gait_frames` does not refuse it).

        Parameters
        ----------
        gait : Gait
            The gait.
        """
        try:
            self.gait_frames(gait)
        except RollerbladerError:
            return False
        return True

    def ramp_in(self, shape) -> None:
        """Hold the safe pose for ``settle`` seconds, then ramp to ``shape`` (gamma1, d1,
        gamma2, d2), blades down, at the safe speed.

        Parameters
        ----------
        shape : sequence of 4 floats
            The join shape [rad, m, rad, m].
        """
        _, _, safe_counts = self._safe()
        safe = self.rig.pose("safe").task
        end = np.array([[shape[0], shape[1], 0.0], [shape[2], shape[3], 0.0]])
        counts, task = self._ramp(safe, end, "ramp from the safe pose to the join shape")
        n = max(1, round(self.settle * self.rate))
        self._send(np.concatenate([np.repeat(safe_counts[None], n, 0), counts]),
                   np.concatenate([np.repeat(safe[None], n, 0), task]), "ramp-in")

    def play(self, gait: Gait) -> Played:
        """Stream one cycle of ``gait`` (returns what was sent).

        Parameters
        ----------
        gait : Gait
            The cycle's gait (it must start at the shape the last one ended at).
        """
        counts, task = self.gait_frames(gait)
        self._send(counts, task, "cycle")
        return self.played[-1]

    def ramp_out(self) -> None:
        """Ramp from the last pose sent to the safe pose and hold it a moment."""
        if self.at_safe or self._last_task is None:
            return
        safe = self.rig.pose("safe").task
        counts, task = self._ramp(self._last_task, safe, "ramp to the safe pose")
        _, _, safe_counts = self._safe()
        n = max(1, round(0.5 * self.rate))
        self._send(np.concatenate([counts, np.repeat(safe_counts[None], n, 0)]),
                   np.concatenate([task, np.repeat(safe[None], n, 0)]), "ramp-out")

    def close(self) -> None:
        """Ramp to the safe pose (unless there already, or stopped hard), close the
        link."""
        if self.closed:
            return
        try:
            if not self.at_safe and not self.stop.hard.is_set():
                saved = self.stop
                if saved.is_set():  # a stop between cycles: ramp out anyway
                    from ..hardware.streamer import Stop

                    self.stop = Stop()
                    self.stop.hard = saved.hard
                try:
                    self.ramp_out()
                finally:
                    self.stop = saved
        finally:
            self.closed = True
            self.link.close(flush=not self.stop.hard.is_set())

    def frames_sent(self) -> int:
        """Frames sent so far."""
        return int(sum(len(p.counts) for p in self.played))


# Drift per cycle [m] below which the velocity measured at a boundary counts as rest at the
# end of a path. The camera's fit over --measure resolves a few mm/s, and the quantised
# servos of a weak leg leave up to about 0.04 rad/s of spin at a boundary (tests/hil:
# 0.012-0.039 rad/s measured, i.e. up to 1.2 cm per 1 s cycle at 0.3 m per rad); braking
# such a remainder on the prototype does more harm than good (docs/control.md).
REST_DRIFT = 0.02


# -- the plant -------------------------------------------------------------------------------
class PrototypePlant:
    """The prototype: servos over a link, the pose from the camera's tracker.

    Parameters
    ----------
    servos : ServoStream
        The servos.
    camera : CameraFeed
        The camera and its tracker.
    join : sequence of 4 floats
        The family's join shape (every cycle starts and ends there) [rad, m].
    model : Robot
        The controller's model, for dead reckoning a lost cycle.
    measure : float
        How long after a cycle's end the poses are fitted [s].
    timeout : float
        Longest wait for the camera after a cycle's end [s].
    max_lost : int
        Cycles in a row without a pose before :class:`CameraLost`.
    velocity : bool
        Measure the body velocity at the boundaries (else None: no momentum correction).
    on_lost : callable, optional
        Called with a one-line message when a cycle is dead-reckoned.

    Attributes
    ----------
    rest_drift : float
        The drift per cycle [m] (:func:`~rollerblader.control.follow.drift`) below which
        a measured velocity counts as rest: what the camera's velocity fit resolves, so
        that a robot standing at its goal is not braked for measurement noise.
    """

    rest_drift = REST_DRIFT

    def __init__(self, servos: ServoStream, camera: CameraFeed, join, *,
                 model: Robot | None = None, measure: float = 0.4, timeout: float = 3.0,
                 max_lost: int = 2, velocity: bool = True,
                 on_lost: Callable[[str], None] | None = None):
        self.servos = servos
        self.camera = camera
        self.join = tuple(float(v) for v in join)
        self.model = model or Robot()
        self.measure = finite("--measure", measure, low=0.0, high=5.0)
        self.timeout = finite("--camera-timeout", timeout, low=0.1, high=60.0)
        if isinstance(max_lost, bool) or not isinstance(max_lost, int) or max_lost < 1:
            raise ParameterError("--max-lost", max_lost, "a whole number >= 1")
        self.max_lost = max_lost
        self.use_velocity = velocity
        self.on_lost = on_lost
        self.lost_cycles = 0
        self._lost_run = 0
        self.t_origin: float | None = None
        self.state: PlantState | None = None
        self.cycles = 0

    def open(self) -> PlantState:
        """Ramp the servos to the join shape and measure the starting pose."""
        self.servos.ramp_in(self.join)
        t_end = self.servos.played[-1].t_end
        self.t_origin = t_end
        pose, v = self._measure(t_end)
        if pose is None:
            raise CameraLost(f"camera {self.camera.name!r}: no marker seen within "
                             f"{self.timeout:g} s after the ramp in"
                             + (f" ({self.camera.error})" if self.camera.error else ""))
        self.state = PlantState(0.0, pose, v)
        return self.state

    def _measure(self, t_end: float) -> tuple[np.ndarray | None, np.ndarray | None]:
        stop = self.servos.stop.event
        self.camera.wait_until(t_end + self.measure, self.timeout, stop)
        if self.servos.stop.is_set():
            raise Stopped(f"stopped by {self.servos.stop.reason or 'request'} while "
                          "measuring")
        half = 0.05
        got = [s for s in self.camera.between(t_end - half, t_end + self.measure + half)
               if s.pose is not None]
        if not got:
            return None, None
        t = np.array([s.t for s in got]) - t_end
        P = np.array([s.pose for s in got])
        if len(got) < 2 or np.ptp(t) < 1e-3:
            return P[-1].copy(), None
        A = np.column_stack([np.ones_like(t), t])
        coef, *_ = np.linalg.lstsq(A, P, rcond=None)
        pose, vw = coef[0], coef[1]
        if not self.use_velocity or len(got) < MIN_VELOCITY_FRAMES or \
                np.ptp(t) < 0.6 * self.measure:
            return pose, None  # too few frames for a velocity worth correcting for
        c, s = math.cos(pose[2]), math.sin(pose[2])
        return pose, np.array([c * vw[0] + s * vw[1], -s * vw[0] + c * vw[1], vw[2]])

    def playable(self, gait: Gait) -> bool:
        """Whether the servos can play ``gait`` (see :meth:`ServoStream.playable`).

        Parameters
        ----------
        gait : Gait
            The gait.
        """
        return self.servos.playable(gait)

    def step(self, gait: Gait) -> Trajectory:
        """Stream one cycle of ``gait`` and measure where it ended.

        Parameters
        ----------
        gait : Gait
            The cycle's gait (from the family's join back to it).
        """
        if self.state is None:
            self.open()
        before = self.state
        played = self.servos.play(gait)
        t0 = played.t_start - 1.0 / self.servos.rate  # gait time 0
        pose, v = self._measure(played.t_end)
        self.cycles += 1
        if pose is None:
            self.lost_cycles += 1
            self._lost_run += 1
            from ..simulation import simulate
            run = simulate(self.model, gait, cycles=1, rate=20.0)
            d = run.q[-1, :3]
            c, s = math.cos(before.pose[2]), math.sin(before.pose[2])
            pose = np.array([before.pose[0] + c * d[0] - s * d[1],
                             before.pose[1] + s * d[0] + c * d[1], before.pose[2] + d[2]])
            msg = (f"cycle {self.cycles}: no marker within {self.timeout:g} s of the cycle's "
                   f"end; its end pose is dead-reckoned on the model")
            if self.on_lost is not None:
                self.on_lost(msg)
            if self._lost_run >= self.max_lost:
                raise CameraLost(f"camera {self.camera.name!r}: the marker was not seen at "
                                 f"{self._lost_run} cycle boundaries in a row"
                                 + (f" ({self.camera.error})" if self.camera.error else ""))
        else:
            self._lost_run = 0
        t_rel = played.t_end - self.t_origin
        self.state = PlantState(t_rel, pose, v)
        return self._trajectory(gait, t0, played.t_end, before, self.state)

    def _trajectory(self, gait: Gait, t0: float, t1: float, before: PlantState,
                    after: PlantState) -> Trajectory:
        seen = [s for s in self.camera.between(t0, t1) if s.pose is not None]
        ts = [t0] + [s.t for s in seen if t0 < s.t < t1] + [t1]
        P = [before.pose] + [s.pose for s in seen if t0 < s.t < t1] + [after.pose]
        ts = np.array(ts)
        P = np.array(P)
        gt = np.clip(ts - t0, 0.0, gait.period)
        sh = gait.shape(gt)
        q = np.column_stack([P, np.asarray(sh.r).reshape(len(ts), 4)])
        qd = np.gradient(q, ts, axis=0) if len(ts) > 1 else np.zeros_like(q)
        contacts = np.array([gait.contacts(float(g)) for g in gt], dtype=bool)
        return Trajectory(ts - self.t_origin, q, qd, contacts)

    def close(self) -> None:
        """Ramp the servos to the safe pose, close the link, stop the camera."""
        try:
            self.servos.close()
        finally:
            self.camera.close()

    def summary(self) -> dict:
        """Cycles played, frames sent (and skipped: the process fell behind), the
        boundaries dead-reckoned, camera frames read and tracked, JSON-ready."""
        return {"cycles": self.cycles, "frames_sent": self.servos.frames_sent(),
                "frames_skipped": self.servos.skipped,
                "lost_cycles": self.lost_cycles,
                "camera_frames": len(self.camera.sightings),
                "camera_tracked": sum(s.pose is not None for s in self.camera.sightings)}


class MirroredPlant:
    """A simulated plant whose every cycle is also streamed, live, to the servos (teleop
    at the keyboard with ``--port``): the view shows the simulation, the robot plays the
    same gaits as they are chosen.

    Parameters
    ----------
    plant : SimulatedPlant
        The simulation.
    servos : ServoStream
        The servos (ramped in on the first cycle, out on :meth:`close`).
    join : sequence of 4 floats
        The family's join shape [rad, m].
    """

    def __init__(self, plant, servos: ServoStream, join):
        self.plant = plant
        self.servos = servos
        self.join = tuple(float(v) for v in join)
        self._open = False

    @property
    def state(self) -> PlantState:
        return self.plant.state

    @property
    def robot(self) -> Robot:
        return self.plant.robot

    def playable(self, gait: Gait) -> bool:
        """Whether the servos can play ``gait`` (see :meth:`ServoStream.playable`).

        Parameters
        ----------
        gait : Gait
            The gait.
        """
        return self.servos.playable(gait)

    def step(self, gait: Gait) -> Trajectory:
        """Simulate one cycle of ``gait`` and stream it to the servos.

        Parameters
        ----------
        gait : Gait
            The cycle's gait.
        """
        if not self._open:
            self.servos.ramp_in(self.join)
            self._open = True
        self.servos.gait_frames(gait)  # refuse before anything moves
        traj = self.plant.step(gait)
        self.servos.play(gait)
        return traj

    def close(self) -> None:
        """Ramp the servos to the safe pose and close the link."""
        self.servos.close()
