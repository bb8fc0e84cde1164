"""A hardware-in-the-loop world: the MiniSSC II emulator drives a simulated robot, and a
simulated overhead camera films it.

The chain, in order:

1. **Servos.** An :class:`~rollerblader.hardware.emulator.Emulator` listens on a loopback
   TCP port and records every packet with its arrival time. A *sample* is complete once
   all six servos have been received since the last one (its time: its last packet's).
2. **Shape.** Each sample's counts become servo angles (the servo calibration, inverse),
   joint angles and the blade's (gamma, d, height) (the leg's forward kinematics,
   :meth:`~rollerblader.hardware.legs.LegGeometry.blade_pose`). A blade is down while its
   height is below ``contact_height``. A weak leg (``leg_gain``) scales that leg's
   (gamma, d) about ``about``, as :class:`~rollerblader.control.SimulatedPlant` does.
3. **Motion.** The servos are taken to reach each sample at its arrival time and to move
   between samples along a C1 cubic (Hermite; the rate at a sample is the central
   difference of its neighbours). Within a stream a sample's time is the last one's
   plus the usual interval, pulled towards its arrival time by ``LOCK`` (a phase lock):
   the sender streams on absolute deadlines, while the arrival times jitter with this
   process's scheduling, which a real robot's servos do not see. And a servo moves no
   faster than its rated no-load speed (the HS-805BB's at 4.8 V): a jump (a sender that
   fell behind and skipped frames) is reached that much later. A sample not followed by another within ``gap`` is
   held (rate 0 there: the controller holds its last position), and the stream that
   starts again after a hold leaves the held shape one sample interval before its first
   sample. The robot is simulated exactly (:func:`~rollerblader.simulation.simulate`)
   along that shape path, a few samples at a time, the state carried across; a touchdown
   takes the model's impulse. Two simplifications: with both blades down on legs
   within ``PARALLEL`` of parallel and the robot at rest (the safe pose: the two-blade
   mode is undefined there, and near it the ideal blades would turn the servos'
   quantisation into large motions) the robot stands still; a piece the simulator refuses stops the robot (counted in
   ``faults``).
4. **Camera.** Frames are rendered (:class:`~rollerblader.tracking.render.Renderer`, the
   marker on the plate) at ``fps`` on the world's clock, once the simulation has passed
   their time, and served as Motion-JPEG over HTTP on a loopback port
   (``multipart/x-mixed-replace``, one JPEG a part, each with an ``X-Timestamp`` header:
   the wall-clock time the frame shows [s], as mjpg-streamer sends it).

Everything runs on threads of one :class:`HilWorld`; it stops by itself after
``duration`` seconds, or ``idle`` seconds after the servo client has gone.
"""

from __future__ import annotations

import csv
import math
import select
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write
from .._validation import ParameterError, RollerbladerError, finite
from ..model.robot import Robot
from .emulator import Emulator
from .playback import Rig

#: The join shape of the shipped gait family (gamma1, d1, gamma2, d2) [rad, m]: where a
#: weak leg's stroke is scaled about by default.
JOIN_SHAPE = (0.35, 0.345, -0.35, 0.345)
LOOPBACK = ("127.0.0.1", "localhost", "::1")
#: Legs closer to parallel than this [rad], both blades down, the robot at rest: it stands
#: still (near the singular two-blade mode the ideal blades would turn the servos'
#: quantisation into large motions that a real blade's friction does not allow).
PARALLEL = 0.15
#: Samples closer than this fraction of the usual interval are spread to it.
BURST = 0.6
#: How fast a stream's sample times follow the arrival times (a phase lock, per sample).
LOCK = 0.05
BOUNDARY = "rollerbladerframe"


def check_loopback(host: str, flag: str) -> str:
    """``host`` if it is a loopback address, else ParameterError naming ``flag``.

    Parameters
    ----------
    host : str
        A host name or address.
    flag : str
        The option it came from, for the message.
    """
    if host not in LOOPBACK and not host.startswith("127."):
        raise ParameterError(flag, host, "a loopback address (127.0.0.1): the world "
                             "serves this machine only")
    return host


@dataclass(frozen=True)
class WorldOptions:
    """The simulated robot and camera of a hardware-in-the-loop world.

    Parameters
    ----------
    robot : Robot
        The simulated robot (may differ from any controller's model).
    leg_gain : (float, float)
        Left and right stroke gains in (0, 2] (a weak motor: below 1), about ``about``.
    about : tuple of 4 floats
        The shape (gamma1, d1, gamma2, d2) [rad, m] the gains scale about.
    start : (float, float, float)
        The robot's pose on the floor before the first sample (x, y [m], theta [rad]).
    fps : float
        Camera frames per second [1/s].
    image_size : (int, int)
        Camera image (width, height) [px].
    view_width : float
        Floor width seen, straight down [m].
    centre : (float, float)
        Floor point at the image centre [m].
    marker_side : float
        Side of the marker on the plate [m].
    noise, blur : float
        Sensor noise [grey levels] and optical blur [px] of the camera.
    contact_height : float
        A blade lower than this is down [m].
    gap : float
        A sample not followed by another within this time is held [s].
    jpeg_quality : int
        JPEG quality of the served frames, 50..100.
    seed : int
        Seed of the camera's noise and floor texture.
    """

    robot: Robot = field(default_factory=Robot)
    leg_gain: tuple[float, float] = (1.0, 1.0)
    about: tuple[float, float, float, float] = JOIN_SHAPE
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fps: float = 15.0
    image_size: tuple[int, int] = (320, 240)
    view_width: float = 1.6
    centre: tuple[float, float] = (0.3, 0.0)
    marker_side: float = 0.08
    noise: float = 2.0
    blur: float = 0.5
    contact_height: float = 0.008
    gap: float = 0.1
    jpeg_quality: int = 90
    seed: int = 0

    def __post_init__(self) -> None:
        if len(self.leg_gain) != 2:
            raise ParameterError("--leg-gain", self.leg_gain, "two gains LEFT,RIGHT")
        object.__setattr__(self, "leg_gain", tuple(
            finite(f"--leg-gain ({side})", g, low=0.0, high=2.0, low_open=True)
            for side, g in zip(("left", "right"), self.leg_gain, strict=True)))
        if len(self.start) != 3:
            raise ParameterError("--start", self.start, "three numbers X,Y,THETA")
        object.__setattr__(self, "start", tuple(finite("--start", v) for v in self.start))
        object.__setattr__(self, "fps", finite("--fps", self.fps, low=1.0, high=60.0))
        w, h = (int(v) for v in self.image_size)
        if not (64 <= w <= 1920 and 48 <= h <= 1080):
            raise ParameterError("--size", f"{w}x{h}", "64x48 to 1920x1080 pixels")
        object.__setattr__(self, "image_size", (w, h))
        finite("--view-width", self.view_width, low=0.2, high=50.0)
        finite("--marker-side", self.marker_side, low=0.01, high=0.5)
        finite("contact_height", self.contact_height, low=0.0, low_open=True, high=0.1)
        finite("gap", self.gap, low=0.01, high=2.0)
        if not 50 <= int(self.jpeg_quality) <= 100:
            raise ParameterError("jpeg_quality", self.jpeg_quality, "50..100")

    def camera(self):
        """The camera's calibration: a pinhole looking straight down."""
        from ..tracking.calibration import Calibration

        return Calibration.pinhole(self.image_size, view_width=self.view_width,
                                   centre=tuple(self.centre))


@dataclass
class _Knot:
    t: float
    r: np.ndarray        # (4,) shape
    down: tuple[bool, bool]
    rate: np.ndarray | None = None


class ShapeDecoder:
    """Servo samples (position counts) to shape and contacts, through the rig.

    Parameters
    ----------
    rig : Rig
        Leg geometry and servo calibration.
    options : WorldOptions
        Contact height, leg gains and where they scale about.
    """

    def __init__(self, rig: Rig, options: WorldOptions):
        self.rig = rig
        self.options = options
        self.index = {s.channel: k for k, s in enumerate(rig.calibration.servos)}

    def angles(self, counts: np.ndarray) -> np.ndarray:
        """Servo angles (n, 6) [rad] of counts (n, 6).

        Parameters
        ----------
        counts : numpy.ndarray, shape (n, 6)
            Position counts.
        """
        return self.rig.calibration.to_angles(counts)

    def decode(self, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shapes (n, 4) [rad, m], blade heights (n, 2) [m] and contacts (n, 2) of
        counts (n, 6) (servo order ``left1 .. right3``).

        Parameters
        ----------
        counts : numpy.ndarray, shape (n, 6)
            Position counts.
        """
        ang = self.rig.calibration.to_angles(counts)
        pose = np.stack([self.rig.leg.blade_pose(ang[:, 3 * i:3 * i + 3]) for i in (0, 1)],
                        axis=1)
        r = np.column_stack([pose[:, 0, 0], pose[:, 0, 1], pose[:, 1, 0], pose[:, 1, 1]])
        about = np.asarray(self.options.about, dtype=float)
        gains = np.repeat(np.asarray(self.options.leg_gain), 2)
        r = about + gains * (r - about)
        h = pose[:, :, 2]
        return r, h, h < self.options.contact_height


class _Camera:
    """The latest JPEG frame, for every HTTP client to take."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.index = -1
        self.jpeg = b""
        self.stamp = 0.0
        self.closed = False
        self.served = 0

    def publish(self, jpeg: bytes, stamp: float) -> None:
        with self.cond:
            self.index += 1
            self.jpeg, self.stamp = jpeg, stamp
            self.cond.notify_all()

    def next_after(self, index: int, timeout: float) -> tuple[int, bytes, float] | None:
        with self.cond:
            end = time.monotonic() + timeout
            while self.index <= index and not self.closed:
                left = end - time.monotonic()
                if left <= 0:
                    return None
                self.cond.wait(left)
            if self.closed:
                return None
            return self.index, self.jpeg, self.stamp

    def close(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()


def _serve_client(conn: socket.socket, camera: _Camera) -> None:
    """One camera client: read its request, then send every new frame as a part of a
    ``multipart/x-mixed-replace`` response until it goes or the camera closes."""
    try:
        conn.settimeout(5.0)
        req = b""
        while b"\r\n\r\n" not in req and len(req) < 65536:
            chunk = conn.recv(4096)
            if not chunk:
                return
            req += chunk
        if not req.startswith(b"GET "):
            conn.sendall(b"HTTP/1.0 405 Method Not Allowed\r\nConnection: close\r\n\r\n")
            return
        conn.sendall((f"HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace; "
                      f"boundary={BOUNDARY}\r\nCache-Control: no-cache\r\n"
                      "Connection: close\r\n\r\n").encode())
        last = camera.index - 1 if camera.index >= 0 else -1  # start with the latest
        while True:
            got = camera.next_after(last, 1.0)
            if got is None:
                if camera.closed:
                    return
                continue
            last, jpeg, stamp = got
            head = (f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\n"
                    f"Content-Length: {len(jpeg)}\r\nX-Timestamp: {stamp:.6f}\r\n"
                    "\r\n").encode()
            conn.sendall(head + jpeg + b"\r\n")
            with camera.cond:
                camera.served += 1
    except OSError:
        return
    finally:
        conn.close()


def _serve_camera(srv: socket.socket, camera: _Camera, stop: threading.Event) -> None:
    """Accept camera clients until ``stop``; each is served on its own thread."""
    while not stop.is_set():
        r, _, _ = select.select([srv], [], [], 0.05)
        if not r:
            continue
        try:
            conn, _ = srv.accept()
        except OSError:
            return
        threading.Thread(target=_serve_client, args=(conn, camera), daemon=True,
                         name="hil-camera-client").start()


class HilWorld:
    """The emulator as the robot's servos, the simulated robot, and its camera.

    Parameters
    ----------
    options : WorldOptions
        Robot, camera and decoding options.
    rig : Rig, optional
        Leg geometry and servo calibration that turn counts back into the shape (the
        shipped defaults when None).
    baud : int
        The emulated line's speed (9600 or 2400).
    clock : callable
        Monotonic time [s] (the emulator's arrival times).

    Notes
    -----
    :meth:`start` listens (servos and camera) and starts the threads; :meth:`close` stops
    them. Use as a context manager.
    """

    def __init__(self, options: WorldOptions = WorldOptions(), rig: Rig | None = None,
                 baud: int = 9600, clock: Callable[[], float] = time.monotonic):
        from ..tracking.marker import MarkerSpec
        from ..tracking.render import CameraEffects, Renderer, RenderOptions

        self.options = options
        self.rig = rig or Rig()
        self.clock = clock
        self.emulator = Emulator(self.rig.calibration.channels, baud=baud, clock=clock)
        self.decoder = ShapeDecoder(self.rig, options)
        self.calibration = options.camera()
        eff = CameraEffects(noise=options.noise, blur=options.blur, lighting=0.2,
                            seed=options.seed)
        self.renderer = Renderer(self.calibration, RenderOptions(
            fps=options.fps, marker=MarkerSpec(side=options.marker_side),
            robot=options.robot, effects=eff, grid=0.5))
        self.camera = _Camera()
        self._http: socket.socket | None = None
        self.camera_address: tuple[str, int] | None = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()
        # the simulation's state
        self._knots: list[_Knot] = []
        self._arrivals: list[float] = []   # arrival times of the last samples [s]
        self._angles: np.ndarray | None = None  # the last sample's servo angles [rad]
        self._used = 0                     # records consumed from the emulator
        self._partial: dict[int, int] = {}
        self._j = -1                       # the knot the simulation has reached
        self.t0: float | None = None       # world time origin (monotonic) [s]
        self.t_sim = 0.0                   # simulated up to (monotonic) [s]
        self.pose = np.array(options.start, dtype=float)
        self.xi = np.zeros(3)
        self.shape = np.array(self.rig.pose("safe").task[:, :2].reshape(4), dtype=float)
        self.down = (True, True)
        self.hist_t: list[float] = []
        self.hist_q: list[np.ndarray] = []
        self.hist_c: list[tuple[bool, bool]] = []
        self.frames_rendered = 0
        self.faults: list[str] = []
        self.samples = 0
        self.error: str | None = None

    # -- life cycle ------------------------------------------------------------------------
    def start(self, servo_port: int = 0, camera_port: int = 0, host: str = "127.0.0.1",
              pty: bool = False) -> tuple[tuple[str, int], tuple[str, int]]:
        """Listen for the servo stream and the camera's clients; start the world.

        Parameters
        ----------
        servo_port, camera_port : int
            TCP ports (0: any free one).
        host : str
            A loopback address.
        pty : bool
            Take the servo stream on a pseudo-terminal instead of TCP.

        Returns
        -------
        ((host, servo port) or (terminal path, 0), (host, camera port))
        """
        check_loopback(host, "--listen")
        servo = ((self.emulator.open_pty(), 0) if pty
                 else self.emulator.listen_tcp(host, servo_port))
        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            srv.bind((host, camera_port))
        except OSError as exc:
            srv.close()
            self.emulator.close()
            raise RollerbladerError(f"cannot serve the camera on {host}:{camera_port}: "
                                    f"{exc.strerror or exc}") from None
        srv.listen(4)
        self._http = srv
        self.camera_address = srv.getsockname()[:2]
        self.t0 = self.t_sim = self.clock()
        self._record(self.t_sim)
        for target, args, name in ((_serve_camera, (srv, self.camera, self._stop),
                                    "hil-camera"), (self._run, (), "hil-world")):
            th = threading.Thread(target=target, args=args, daemon=True, name=name)
            th.start()
            self._threads.append(th)
        return servo, self.camera_address

    def close(self) -> None:
        """Stop the threads, the camera server and the emulator."""
        self._stop.set()
        self.camera.close()
        for th in self._threads:
            th.join(timeout=5.0)
        if self._http is not None:
            self._http.close()
            self._http = None
        self.emulator.close()

    def __enter__(self) -> HilWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def wait(self, duration: float, idle: float | None = None,
             stop: threading.Event | None = None) -> str:
        """Block until ``duration`` [s] has passed, or ``idle`` [s] after the servo
        client disconnected, or ``stop`` is set; returns why.

        Parameters
        ----------
        duration : float
            Longest run [s].
        idle : float, optional
            Stop this long after a servo client has gone [s].
        stop : threading.Event, optional
            Stop when set (Ctrl-C).
        """
        end = time.monotonic() + duration
        gone = None
        while time.monotonic() < end:
            if stop is not None and stop.is_set():
                return "stopped"
            if self.error is not None:
                return "error"
            if idle is not None and self.emulator.disconnected.is_set():
                gone = gone or time.monotonic()
                if time.monotonic() - gone >= idle:
                    return "client gone"
            time.sleep(0.05)
        return "duration"

    # -- the simulation --------------------------------------------------------------------
    def _run(self) -> None:
        period = 1.0 / self.options.fps
        try:
            while not self._stop.is_set():
                now = self.clock()
                self._ingest()
                self._advance(now)
                self._render()
                nxt = self.t0 + (self.frames_rendered) * period
                self._stop.wait(min(0.02, max(0.002, nxt - self.clock())))
        except Exception as exc:  # noqa: BLE001 - reported by wait() and the CLI
            self.error = f"{type(exc).__name__}: {exc}"

    def _ingest(self) -> None:
        recs = self.emulator.snapshot()[self._used:]
        self._used += len(recs)
        dec = self.decoder
        rows, times = [], []
        for r in recs:
            if r.servo not in dec.index:
                continue
            self._partial[r.servo] = r.position
            if len(self._partial) == len(dec.index):
                row = [0] * len(dec.index)
                for ch, pos in self._partial.items():
                    row[dec.index[ch]] = pos
                rows.append(row)
                times.append(r.t)
                self._partial = {}
        if not rows:
            return
        shapes, _, down = dec.decode(np.array(rows))
        angles = dec.angles(np.array(rows))
        speed = self.rig.model.rated_speed(4.8)
        with self._lock:
            for t, r, d, a in zip(times, shapes, down, angles, strict=True):
                self._arrivals = self._arrivals[-40:] + [t]
                if self._knots and t - self._knots[-1].t <= self.options.gap:
                    # within a stream, the samples' times follow the usual interval and
                    # only slowly the arrival times: the sender keeps its clock (absolute
                    # deadlines) while the arrivals jitter with this process's own
                    # scheduling, which the servos of a real robot do not see
                    pred = self._knots[-1].t + self._spacing()
                    t = max(pred + LOCK * (t - pred),
                            self._knots[-1].t + BURST * self._spacing())
                if self._angles is not None and self._knots:  # no faster than rated
                    t = max(t, self._knots[-1].t
                            + float(np.abs(a - self._angles).max()) / speed)
                self._angles = a
                if self._knots and t - self._knots[-1].t > self.options.gap:
                    spacing = self._spacing()
                    prev = self._knots[-1]
                    if t - spacing > prev.t + 1e-6:  # the stream leaves the hold here
                        self._knots.append(_Knot(t - spacing, prev.r.copy(), prev.down))
                self._knots.append(_Knot(t, np.array(r), (bool(d[0]), bool(d[1]))))
                self.samples += 1

    def _spacing(self) -> float:
        """The usual interval between samples as they arrive [s] (1/40 s before any)."""
        ts = self._arrivals[-21:]
        dts = [b - a for a, b in zip(ts[:-1], ts[1:], strict=True)
               if 1e-4 < b - a <= self.options.gap]
        return float(np.median(dts)) if dts else 1.0 / 40.0

    def _rate(self, j: int, now: float) -> np.ndarray | None:
        """The shape rate at knot j, or None if it is not known yet."""
        K = self._knots
        k = K[j]
        if k.rate is not None:
            return k.rate
        gap = self.options.gap
        nxt = K[j + 1] if j + 1 < len(K) else None
        prv = K[j - 1] if j > 0 else None
        if nxt is None:
            if now - k.t > gap:
                k.rate = np.zeros(4)  # held
            return k.rate
        if nxt.t - k.t > gap or prv is None or k.t - prv.t > gap:
            k.rate = np.zeros(4)
        else:
            k.rate = (nxt.r - prv.r) / (nxt.t - prv.t)
        return k.rate

    def _advance(self, now: float) -> None:
        """Simulate as far as the samples received allow (holds up to now - gap)."""
        with self._lock:
            K = self._knots
            pieces: list[tuple[float, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                               tuple[bool, bool]]] = []
            t = self.t_sim
            j = self._j
            while True:
                if j + 1 < len(K) and (j < 0 or self._rate(j, now) is not None):
                    nk = K[j + 1]
                    r1 = self._rate(j + 1, now)
                    if r1 is None:
                        break
                    if j < 0:  # before the first sample: the servos stood there
                        self.shape, self.down = nk.r.copy(), nk.down
                        nk.rate = r1 = np.zeros(4)
                        pieces.append((t, nk.t, nk.r, r1, nk.r, r1, nk.down))
                    else:
                        pieces.append((t, nk.t, K[j].r, K[j].rate, nk.r, r1, K[j].down))
                    t = nk.t
                    j += 1
                    continue
                break
            self._j = j
            # a hold: the last knot's shape (or the start shape), up to now - gap
            hold_to = now - self.options.gap
            if hold_to > t and (j < 0 or (j == len(K) - 1 and self._rate(j, now) is not None
                                          and not np.any(K[j].rate))):
                r = self.shape if j < 0 else K[j].r
                d = self.down if j < 0 else K[j].down
                pieces.append((t, hold_to, r, np.zeros(4), r, np.zeros(4), d))
        pieces = [p for p in pieces if p[1] > p[0] + 1e-9]
        if pieces:
            self._simulate(pieces)

    def _simulate(self, pieces) -> None:
        from ..gaits import Gait
        from ..gaits.path import Segment
        from ..simulation import Start, simulate
        from .servo_model import FollowedLeg

        t_a = pieces[0][0]
        W = pieces[-1][1] - t_a
        r_start = pieces[0][2]
        moving = any(np.any(p[3]) or np.any(p[5]) or np.any(p[4] != p[2]) for p in pieces)
        down0 = pieces[0][6]
        at_rest = not np.any(np.abs(self.xi) > 1e-12)
        pinned = all(p[6] == (True, True) for p in pieces) and at_rest and \
            abs(r_start[0] - r_start[2]) < PARALLEL
        if (not moving and at_rest) or pinned:  # nothing moves the robot
            self._set(pieces[-1][1], pieces[-1][4], pieces[-1][6], np.zeros(3))
            return
        segs: list[list[Segment]] = [[], [], [], []]
        for (ta, tb, ra, va, rb, vb, _) in pieces:
            h = tb - ta
            lo = ta - t_a
            for k in range(4):
                p0, p1, m0, m1 = ra[k], rb[k], va[k], vb[k]
                c2 = (3 * (p1 - p0) / h - 2 * m0 - m1) / h
                c3 = (2 * (p0 - p1) / h + m0 + m1) / h ** 2
                segs[k].append(Segment(lo, lo + h, lo, (float(p0), float(m0), float(c2),
                                                        float(c3))))
        end_r, end_v = pieces[-1][4], pieces[-1][5]
        for k in range(4):  # past the end: on at the end's rate (the period is 2 W)
            segs[k].append(Segment(W, 2 * W, W, (float(end_r[k]), float(end_v[k]), 0.0,
                                                 0.0)))
        legs = []
        for i in (0, 1):
            sw = tuple(p[0] - t_a for q, p in zip(pieces[:-1], pieces[1:], strict=True)
                       if p[6][i] != q[6][i])
            legs.append(FollowedLeg(tuple(segs[2 * i]), tuple(segs[2 * i + 1]),
                                    (2 * W, 2 * W), bool(down0[i]), sw))
        robot = self.options.robot
        try:
            gait = Gait("hil-piece", legs[0], legs[1], 2 * W)
            # the blades down at the piece's start take the model's touchdown impulse
            xi = self.xi if np.any(self.xi) else None
            run = simulate(robot, gait, cycles=0.5, rate=50.0,
                           start=Start(t_a, tuple(self.pose), xi, law="touchdown"))
        except (RollerbladerError, np.linalg.LinAlgError, ValueError) as exc:
            self.faults.append(f"t={t_a - self.t0:.3f} s: {exc}")
            self._set(pieces[-1][1], end_r, pieces[-1][6], np.zeros(3))
            return
        tr = run.trajectory
        qd, th = tr.qdot[-1], tr.q[-1, 2]
        c, s = math.cos(th), math.sin(th)
        xi = np.array([c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], qd[2]])
        with self._lock:
            for k in range(1, len(tr.t)):
                self.hist_t.append(float(tr.t[k]))
                self.hist_q.append(tr.q[k].copy())
                self.hist_c.append((bool(tr.contacts[k, 0]), bool(tr.contacts[k, 1])))
        self.pose = tr.q[-1, :3].copy()
        self.xi = xi
        self.shape = np.array(end_r, dtype=float)
        self.down = pieces[-1][6]
        self.t_sim = pieces[-1][1]

    def _set(self, t: float, r: np.ndarray, down: tuple[bool, bool], xi: np.ndarray) -> None:
        self.shape = np.array(r, dtype=float)
        self.down = down
        self.xi = xi
        self.t_sim = t
        self._record(t)

    def _record(self, t: float) -> None:
        with self._lock:
            self.hist_t.append(float(t))
            self.hist_q.append(np.concatenate([self.pose, self.shape]))
            self.hist_c.append(self.down)

    def _render(self) -> None:
        from ..tracking._optional import cv2 as _cv2

        cv2 = _cv2()
        period = 1.0 / self.options.fps
        while True:
            tc = self.t0 + self.frames_rendered * period
            if tc > self.t_sim:
                return
            q, contacts = self._at(tc)
            img, _ = self.renderer.draw(q, contacts)
            ok, buf = cv2.imencode(".jpg", img,
                                   [int(cv2.IMWRITE_JPEG_QUALITY), int(self.options.jpeg_quality)])
            if ok:
                self.camera.publish(buf.tobytes(), tc + (time.time() - time.monotonic()))
            self.frames_rendered += 1

    def _at(self, t: float) -> tuple[np.ndarray, tuple[bool, bool]]:
        with self._lock:
            ts = self.hist_t
            i = int(np.searchsorted(ts, t, side="right")) - 1
            i = min(max(i, 0), len(ts) - 1)
            if i + 1 < len(ts) and ts[i + 1] > ts[i]:
                u = (t - ts[i]) / (ts[i + 1] - ts[i])
                q = self.hist_q[i] + min(max(u, 0.0), 1.0) * (self.hist_q[i + 1]
                                                              - self.hist_q[i])
            else:
                q = self.hist_q[i]
            return np.array(q), self.hist_c[i]

    # -- results ---------------------------------------------------------------------------
    def truth(self) -> tuple[np.ndarray, np.ndarray]:
        """What the simulated robot did: times [s, from the world's start] and
        configurations (n, 7) [m, rad]."""
        with self._lock:
            t = np.array(self.hist_t) - (self.t0 or 0.0)
            q = np.array(self.hist_q).reshape(-1, 7)
        return t, q

    def summary(self) -> dict[str, Any]:
        """What the world did, JSON-ready: ``samples`` (servo samples received),
        ``frames`` (camera frames rendered), ``served`` (frames sent to clients),
        ``final_pose`` (x [m], y [m], theta [rad]), ``faults`` (pieces the simulator
        refused), ``simulated_s`` [s]."""
        return {"samples": self.samples, "frames": self.frames_rendered,
                "served": self.camera.served,
                "final_pose": dict(zip(("x", "y", "theta"), map(float, self.pose),
                                       strict=True)),
                "faults": list(self.faults),
                "simulated_s": float(self.t_sim - (self.t0 or self.t_sim))}

    def report(self) -> str:
        """One line for the terminal: :meth:`summary` in words."""
        s = self.summary()
        p = s["final_pose"]
        return (f"world: {s['samples']} servo samples, {s['frames']} camera frames "
                f"({s['served']} served), {s['simulated_s']:.2f} s simulated; robot at "
                f"({p['x']:+.3f} m, {p['y']:+.3f} m, {p['theta']:+.3f} rad)"
                + (f"; {len(s['faults'])} piece(s) the simulator refused (robot stopped)"
                   if s["faults"] else ""))

    def truth_to_csv(self, path: str | Path) -> Path:
        """Write the simulated robot's motion: ``t,x,y,theta,gamma1,d1,gamma2,d2`` [s from
        the world's start, m, rad].

        Parameters
        ----------
        path : str or Path
            The CSV file (written atomically).
        """
        t, q = self.truth()

        def write(fh) -> None:
            w = csv.writer(fh)
            w.writerow(["t", "x", "y", "theta", "gamma1", "d1", "gamma2", "d2"])
            for ti, qi in zip(t, q, strict=True):
                w.writerow([f"{ti:.6f}"] + [f"{v:.6f}" for v in qi])

        return atomic_write(path, write, "world truth CSV", newline="")
