"""Synthetic overhead video of the robot, with the marker on it: a ground truth for tracking.

Each frame is drawn in the plane the calibration maps (floor and marker in one plane):
a textured grey floor with tape lines, the legs and blades, the dark hexagonal plate and
the orange marker, a square centred on O with its edges along the body axes. The marker
is drawn from an exact area coverage (rendered 4-16 times finer and averaged), so its
centre and edges in the image are known to a few hundredths of a pixel. Then the camera
effects, in the order a camera applies them:

- perspective and lens distortion: the :class:`~.calibration.Calibration` (see
  :meth:`~.calibration.Calibration.pinhole`);
- occasional occlusion: an object passing over the marker now and then
  (``occlusion_rate`` events per second, ``occlusion_duration`` long on average);
- motion blur over an ``exposure`` time;
- uneven lighting: brightness falling from 1 to ``1 - lighting`` across the image;
- optical blur (a Gaussian of ``blur`` px) and sensor noise (``noise`` grey levels);
- the video codec's compression when written to a file.

Frame k is at video time k / fps and shows the trajectory at time
``t[0] - pre_roll + k / fps`` (held at its first and last poses outside it).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError, check_fields, finite
from ..analysis.outline import robot_outline
from ..model.robot import Robot
from ..trajectory import Trajectory
from ._optional import cv2 as _cv2
from .calibration import Calibration
from .experiment import Experiment
from .marker import MarkerSpec
from .video import VideoWriter

#: The marker's colour: RGB (255, 120, 0), as BGR.
ORANGE_BGR = (0.0, 120.0, 255.0)


@dataclass(frozen=True)
class CameraEffects:
    """What the camera does to the picture.

    Parameters
    ----------
    noise : float
        Standard deviation of the sensor noise [grey levels of 255].
    blur : float
        Standard deviation of the optical blur [px]; 0 for none.
    lighting : float
        Depth of the uneven lighting [0-1]: brightness goes from 1 down to 1 - lighting.
    occlusion_rate : float
        Occlusion events per second [1/s]; 0 for none.
    occlusion_duration : float
        Mean length of an occlusion event [s].
    occluder_size : float
        Size of the occluding object [m].
    exposure : float
        Exposure time for motion blur [s]; 0 for a sharp (instantaneous) frame.
    seed : int
        Seed of the random effects (texture, lighting, noise, occlusions).
    """

    noise: float = 4.0
    blur: float = 0.7
    lighting: float = 0.4
    occlusion_rate: float = 0.0
    occlusion_duration: float = 0.3
    occluder_size: float = 0.12
    exposure: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_fields(self, "effects", {
            "noise": (0.0, 100.0), "blur": (0.0, 20.0), "lighting": (0.0, 0.9),
            "occlusion_rate": (0.0, 100.0), "occlusion_duration": (0.0, 100.0),
            "occluder_size": (0.0, 10.0), "exposure": (0.0, 1.0)})
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ParameterError("effects.seed", self.seed, "a whole number")


@dataclass(frozen=True)
class RenderOptions:
    """What to render and how.

    Parameters
    ----------
    fps : float
        Frame rate [1/s] (the paper's camera ran at about 10).
    marker : MarkerSpec
        The marker drawn on the plate (its side; it is drawn RGB 255, 120, 0).
    robot : Robot
        For the robot's drawing (pivot offset b).
    effects : CameraEffects
        Noise, blur, lighting, occlusion, motion blur.
    place : (float, float, float)
        Where the trajectory's origin lies on the floor (x [m], y [m], heading [rad]):
        floor pose = place * trajectory pose.
    pre_roll, post_roll : float
        Time [s] shown before the trajectory starts and after it ends (robot at rest).
    grid : float
        Spacing of the floor's tape lines [m]; 0 for none.
    floor : float
        Grey level of the floor [0-255] (112 a grey floor, 40 a dark one).
    distractors : tuple of (float, float, float)
        Orange discs (x [m], y [m], radius [m]) lying on the floor, to test that only the
        square is taken for the marker.
    """

    fps: float = 10.0
    marker: MarkerSpec = field(default_factory=MarkerSpec)
    robot: Robot = field(default_factory=Robot)
    effects: CameraEffects = field(default_factory=CameraEffects)
    place: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pre_roll: float = 0.0
    post_roll: float = 0.0
    grid: float = 0.5
    floor: float = 112.0
    distractors: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "fps", finite("render.fps", self.fps, low=0.1, high=1000.0))
        for name in ("pre_roll", "post_roll"):
            object.__setattr__(self, name, finite(f"render.{name}", getattr(self, name),
                                                  low=0.0, high=3600.0))
        object.__setattr__(self, "grid", finite("render.grid", self.grid, low=0.0))
        object.__setattr__(self, "floor", finite("render.floor", self.floor, low=0.0,
                                                 high=255.0))
        try:
            place = tuple(float(v) for v in self.place)
        except (TypeError, ValueError):
            raise ParameterError("render.place", self.place, "(x, y, theta)") from None
        if len(place) != 3:
            raise ParameterError("render.place", self.place, "(x, y, theta)")
        for i, v in enumerate(place):
            finite(f"render.place[{i}]", v)
        object.__setattr__(self, "place", place)
        ds = []
        for i, d in enumerate(self.distractors):
            try:
                x, y, r = (float(v) for v in d)
            except (TypeError, ValueError):
                raise ParameterError(f"render.distractors[{i}]", d,
                                     "(x, y, radius) in metres") from None
            finite(f"render.distractors[{i}].radius", r, low=0.0, low_open=True)
            ds.append((x, y, r))
        object.__setattr__(self, "distractors", tuple(ds))


@dataclass(frozen=True, eq=False)
class RenderTruth:
    """The ground truth of a rendered video, frame by frame.

    Attributes
    ----------
    t : ndarray
        Video time of each frame [s] (frame k at k / fps).
    t_source : ndarray
        The trajectory time it shows [s].
    x, y, theta : ndarray
        The marker's centre on the floor [m] and the robot's heading [rad].
    visible : ndarray
        Fraction of the marker not covered by an occluder [0-1].
    """

    t: np.ndarray
    t_source: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    visible: np.ndarray

    def to_experiment(self, meta: dict[str, Any] | None = None) -> Experiment:
        """The truth as an :class:`~.experiment.Experiment` (with ``frame``, ``t_source``
        and ``visible`` columns), with metadata ``meta``.

        Parameters
        ----------
        meta : dict, optional
            Metadata of the experiment.
        """
        return Experiment(self.t, self.x, self.y, self.theta, dict(meta or {}),
                          {"frame": np.arange(self.t.size), "t_source": self.t_source,
                           "visible": self.visible})


@dataclass(frozen=True, eq=False)
class RenderResult:
    """A rendered video: where it is, the camera, and the ground truth.

    Attributes
    ----------
    path : pathlib.Path or None
        The video file (None when only frames were rendered).
    calibration : Calibration
        The camera.
    truth : RenderTruth
        The ground truth of every frame.
    fps : float
        Frame rate [1/s].
    codec : str
        The codec written (``"h264"``, ``"mp4v"``, ``"mjpg"``; empty when no file).
    """

    path: Path | None
    calibration: Calibration
    truth: RenderTruth
    fps: float
    codec: str = ""


def auto_camera(traj: Trajectory, options: RenderOptions = RenderOptions(), *,
                image_size: tuple[int, int] = (640, 480), tilt: float = 0.0,
                yaw: float = 0.0, distortion: Any = None, margin: float = 0.15,
                min_view: float = 1.0) -> Calibration:
    """A pinhole camera that frames the whole robot over the whole trajectory.

    Parameters
    ----------
    traj : Trajectory
        What will be rendered (placed by ``options.place``).
    image_size : (int, int)
        (width, height) [px].
    tilt, yaw : float
        See :meth:`Calibration.pinhole` [rad].
    distortion : sequence of float, optional
        Lens (k1, k2, p1, p2, k3).
    margin : float
        Free floor around the robot [m].
    min_view : float
        Smallest floor width to show [m].
    options : RenderOptions, optional
        The rendering options (the robot, the marker and how the path is placed).
    """
    q = _placed(traj.q, options.place)
    step = max(1, len(q) // 200)
    pts = [robot_outline(qi, options.robot)["plate"] for qi in q[::step]]
    for qi in q[::step]:
        o = robot_outline(qi, options.robot)
        pts.append(o["blades"].reshape(-1, 2))
    allp = np.vstack(pts + [q[-1:, :2]])
    lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
    w, h = image_size
    width = max(hi[0] - lo[0], (hi[1] - lo[1]) * w / h, min_view)
    # a tilted camera sees the far side smaller: widen so the far edge still fits
    width /= max(math.cos(tilt), 0.3)
    return Calibration.pinhole(image_size, view_width=float(width),
                               centre=tuple(0.5 * (lo + hi)), tilt=tilt, yaw=yaw,
                               distortion=distortion)


def _placed(q: np.ndarray, place: tuple[float, float, float]) -> np.ndarray:
    x0, y0, p = place
    c, s = math.cos(p), math.sin(p)
    out = np.array(q, dtype=float, copy=True)
    out[:, 0] = x0 + c * q[:, 0] - s * q[:, 1]
    out[:, 1] = y0 + s * q[:, 0] + c * q[:, 1]
    out[:, 2] = np.unwrap(q[:, 2]) + p
    return out


class Renderer:
    """Draws frames of the robot seen by one camera.

    Parameters
    ----------
    calibration : Calibration
        The camera (needs ``image_size``).
    options : RenderOptions
        Scene and effects.
    """

    def __init__(self, calibration: Calibration, options: RenderOptions = RenderOptions()):
        if calibration.image_size is None:
            raise ParameterError("calibration.image_size", None,
                                 "an image size (width, height) to render into")
        self.cal = calibration
        self.opt = options
        self.rng = np.random.default_rng(options.effects.seed)
        w, h = calibration.image_size
        self.size = (w, h)
        self._background = self._make_background()
        self._light = self._make_lighting()
        self._cv = _cv2()
        self._cv.setRNGSeed(int(options.effects.seed) & 0x7FFFFFFF)
        self._noise_bank = None
        if options.effects.noise > 0:
            # A few noise fields, each larger than the frame, cut at a random offset each
            # frame: independent-looking noise at a fraction of the cost of drawing it anew.
            bank = np.empty((4, h + 61, w + 67, 3), np.float32)
            for b in bank:
                self._cv.randn(b, 0.0, float(options.effects.noise))
            self._noise_bank = bank

    # -- scene ---------------------------------------------------------------------------
    def _poly(self, pts: np.ndarray, closed: bool, subdiv: int | None = None) -> np.ndarray:
        """Floor polyline -> image polyline, subdivided so distortion bends it correctly."""
        pts = np.asarray(pts, dtype=float)
        if subdiv is None:
            subdiv = 8 if self.cal.has_distortion else 1
        if subdiv > 1 and len(pts) > 1:
            seq = np.vstack([pts, pts[:1]]) if closed else pts
            f = np.linspace(0.0, 1.0, subdiv, endpoint=False)
            segs = [a + f[:, None] * (b - a) for a, b in zip(seq[:-1], seq[1:], strict=True)]
            pts = np.vstack(segs + ([] if closed else [seq[-1:]]))
        return self.cal.floor_to_image(pts)

    def _fix(self, uv: np.ndarray) -> np.ndarray:
        return np.round(uv * 16.0).astype(np.int32).reshape(-1, 1, 2)

    def _make_background(self) -> np.ndarray:
        cv2 = _cv2()
        w, h = self.size
        rng = self.rng
        low = rng.normal(0.0, 1.0, (h // 24 + 3, w // 24 + 3)).astype(np.float32)
        low = cv2.resize(low, (w, h), interpolation=cv2.INTER_CUBIC)
        grain = rng.normal(0.0, 1.0, (h, w)).astype(np.float32)
        base = self.opt.floor
        grey = base + 0.0625 * base * low + 2.5 * grain
        img = np.dstack([grey * 0.98, grey, grey * 1.02])
        img = np.clip(img, 0, 255).astype(np.uint8)
        view = self.cal.floor_view()
        tape = base - 34.0 if base > 60.0 else base + 40.0
        tape_bgr = (tape - 2.0, tape, tape + 2.0)
        if self.opt.grid > 0 and view is not None:
            lo, hi = view.min(axis=0) - 1.0, view.max(axis=0) + 1.0
            g = self.opt.grid
            px = max(1, int(round(0.012 * self.cal.pixels_per_metre(view.mean(axis=0)))))
            for x in np.arange(math.floor(lo[0] / g) * g, hi[0] + g, g):
                line = np.array([[x, lo[1]], [x, hi[1]]])
                cv2.polylines(img, [self._fix(self._poly(line, False, 64))], False,
                              tape_bgr, px, cv2.LINE_AA, 4)
            for y in np.arange(math.floor(lo[1] / g) * g, hi[1] + g, g):
                line = np.array([[lo[0], y], [hi[0], y]])
                cv2.polylines(img, [self._fix(self._poly(line, False, 64))], False,
                              tape_bgr, px, cv2.LINE_AA, 4)
        for (x, y, r) in self.opt.distractors:
            ang = np.linspace(0, 2 * math.pi, 64, endpoint=False)
            disc = np.column_stack([x + r * np.cos(ang), y + r * np.sin(ang)])
            cv2.fillPoly(img, [self._fix(self._poly(disc, True, 1))],
                         tuple(int(c) for c in ORANGE_BGR), cv2.LINE_AA, 4)
        return img

    def _make_lighting(self) -> np.ndarray:
        w, h = self.size
        depth = self.opt.effects.lighting
        if depth == 0:
            return np.ones((h, w), np.float32)
        rng = self.rng
        u = np.linspace(-1.0, 1.0, w, dtype=np.float32)[None, :]
        v = np.linspace(-1.0, 1.0, h, dtype=np.float32)[:, None] * (h / w)
        a = rng.uniform(0, 2 * math.pi)
        lamp = rng.uniform(-0.6, 0.6, 2)
        f = 0.55 * (np.cos(a) * u + np.sin(a) * v) \
            + 0.8 * np.exp(-((u - lamp[0]) ** 2 + (v - lamp[1]) ** 2) / 0.5) \
            - 0.35 * (u * u + v * v)
        f = (f - f.min()) / (f.max() - f.min())
        return (1.0 - depth * (1.0 - f)).astype(np.float32)

    # -- frames --------------------------------------------------------------------------
    def draw(self, q: np.ndarray, contacts: tuple[bool, bool] = (True, True), *,
             occluder: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """One frame (BGR uint8) of the robot at floor configuration ``q`` (7,).

        ``contacts`` says which blades are down (a lifted blade is drawn lighter);
        ``occluder`` is a floor polygon (n, 2) drawn over everything. Returns the frame
        and the fraction of the marker left visible.

        Parameters
        ----------
        q : numpy.ndarray, shape (7,)
            Configuration [m, m, rad, rad, m, rad, m].
        contacts : (bool, bool), optional
            Which blades are down (default both).
        occluder : numpy.ndarray, shape (n, 2), optional
            A floor polygon [m] drawn over everything.
        """
        return self.draw_blurred(np.asarray(q, dtype=float)[None, :], contacts, occluder)

    def draw_blurred(self, qs: np.ndarray, contacts: tuple[bool, bool],
                     occluder: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """Like :meth:`draw` (same ``contacts`` and ``occluder``), averaging the scene over
        several configurations ``qs`` (m, 7) seen during one exposure (motion blur).

        Parameters
        ----------
        qs : numpy.ndarray, shape (m, 7)
            Configurations seen during the exposure.
        contacts : (bool, bool)
            Which blades are down.
        occluder : numpy.ndarray, shape (n, 2), optional
            A floor polygon [m] drawn over everything.
        """
        canvas, visible = self._clean(qs[0], contacts, occluder)
        if len(qs) > 1:
            vis = [visible]
            for q in qs[1:]:
                c, v = self._clean(q, contacts, occluder)
                canvas += c
                vis.append(v)
            canvas /= len(qs)
            visible = float(np.mean(vis))
        eff = self.opt.effects
        img = canvas * self._light[..., None]
        if eff.blur > 0:
            img = self._cv.GaussianBlur(img, (0, 0), eff.blur)
        if self._noise_bank is not None:
            img += self._noise()
        np.clip(img, 0.0, 255.0, out=img)
        return img.astype(np.uint8), visible

    def _noise(self) -> np.ndarray:
        h, w = self.size[1], self.size[0]
        b = int(self.rng.integers(0, len(self._noise_bank)))
        dy = int(self.rng.integers(0, self._noise_bank.shape[1] - h + 1))
        dx = int(self.rng.integers(0, self._noise_bank.shape[2] - w + 1))
        return self._noise_bank[b, dy:dy + h, dx:dx + w]

    def _clean(self, q: np.ndarray, contacts: tuple[bool, bool],
               occluder: np.ndarray | None) -> tuple[np.ndarray, float]:
        cv2 = self._cv
        img = self._background.copy()
        ppm = self.cal.pixels_per_metre(q[:2])
        out = robot_outline(q, self.opt.robot)
        leg_px = max(1, int(round(0.022 * ppm)))
        blade_px = max(1, int(round(0.028 * ppm)))
        for i in (0, 1):
            cv2.polylines(img, [self._fix(self._poly(out["legs"][i], False))], False,
                          (150, 150, 148), leg_px, cv2.LINE_AA, 4)
            colour = (28, 28, 30) if contacts[i] else (95, 95, 100)
            cv2.polylines(img, [self._fix(self._poly(out["blades"][i], False))], False,
                          colour, blade_px, cv2.LINE_AA, 4)
        cv2.fillPoly(img, [self._fix(self._poly(out["plate"][:-1], True))], (52, 50, 48),
                     cv2.LINE_AA, 4)
        for i in (0, 1):
            c = self._poly(out["legs"][i][:1], False)[0]
            cv2.circle(img, tuple(int(v) for v in np.round(c * 16)),
                       int(round(0.018 * ppm * 16)), (120, 120, 118), -1, cv2.LINE_AA, 4)
        canvas = img.astype(np.float32)
        visible = self._marker(canvas, q, occluder)
        if occluder is not None:
            cv2.fillPoly(canvas, [self._fix(self._poly(occluder, True))], (96.0, 78.0, 66.0),
                         cv2.LINE_8, 4)
        return canvas, visible

    def _marker(self, canvas: np.ndarray, q: np.ndarray,
                occluder: np.ndarray | None) -> float:
        """Composite the marker from its exact coverage; return the visible fraction."""
        cv2 = self._cv
        hs = 0.5 * self.opt.marker.side
        c, s = math.cos(q[2]), math.sin(q[2])
        R = np.array([[c, -s], [s, c]])
        sq = q[:2] + (R @ np.array([[hs, -hs, -hs, hs], [hs, hs, -hs, -hs]])).T
        uv = self._poly(sq, True, 16 if self.cal.has_distortion else 1)
        h_img, w_img = canvas.shape[:2]
        u0 = int(math.floor(uv[:, 0].min())) - 2
        v0 = int(math.floor(uv[:, 1].min())) - 2
        u1 = int(math.ceil(uv[:, 0].max())) + 3
        v1 = int(math.ceil(uv[:, 1].max())) + 3
        cu0, cv0, cu1, cv1 = max(u0, 0), max(v0, 0), min(u1, w_img), min(v1, h_img)
        if cu0 >= cu1 or cv0 >= cv1:
            return 0.0
        size = max(u1 - u0, v1 - v0)
        ss = int(min(16, max(4, 512 // size)))
        W, H = (u1 - u0) * ss, (v1 - v0) * ss

        def cover(poly_uv: np.ndarray) -> np.ndarray:
            # pixel-centre coordinates -> supersampled pixel-centre coordinates
            p = (poly_uv - [u0, v0] + 0.5) * ss - 0.5
            m = np.zeros((H, W), np.uint8)
            cv2.fillPoly(m, [np.round(p * 16).astype(np.int32).reshape(-1, 1, 2)], 255,
                         cv2.LINE_8, 4)
            return m

        mk = cover(uv)
        total = float(np.count_nonzero(mk))
        visible = 1.0
        if occluder is not None:
            oc = cover(self._poly(occluder, True))
            shown = cv2.bitwise_and(mk, cv2.bitwise_not(oc))
            visible = float(np.count_nonzero(shown)) / total if total else 0.0
        alpha = cv2.resize(mk.astype(np.float32) / 255.0, (u1 - u0, v1 - v0),
                           interpolation=cv2.INTER_AREA)
        a = alpha[cv0 - v0:cv1 - v0, cu0 - u0:cu1 - u0, None]
        roi = canvas[cv0:cv1, cu0:cu1]
        roi *= 1.0 - a
        roi += a * np.array(ORANGE_BGR, np.float32)
        return visible


def _sample(traj: Trajectory, t: np.ndarray, place: tuple[float, float, float]
            ) -> tuple[np.ndarray, np.ndarray]:
    q = _placed(traj.q, place)
    tq = np.clip(t, traj.t[0], traj.t[-1])
    qs = np.column_stack([np.interp(tq, traj.t, q[:, i]) for i in range(7)])
    idx = np.clip(np.searchsorted(traj.t, tq, side="right") - 1, 0, len(traj.t) - 1)
    return qs, np.asarray(traj.contacts, dtype=bool)[idx]


def _occlusions(n: int, fps: float, eff: CameraEffects, rng: np.random.Generator
                ) -> list[tuple[int, int, np.ndarray, float]]:
    """(first frame, last frame, offset in units of size, angle) of each occlusion event."""
    if eff.occlusion_rate <= 0 or eff.occluder_size <= 0:
        return []
    events = []
    t = rng.exponential(1.0 / eff.occlusion_rate)
    dur_total = n / fps
    while t < dur_total:
        d = max(rng.exponential(max(eff.occlusion_duration, 1e-6)), 1.0 / fps)
        k0 = int(t * fps)
        k1 = min(n - 1, int((t + d) * fps))
        events.append((k0, k1, rng.uniform(-0.55, 0.55, 2), rng.uniform(0, math.pi)))
        t += d + rng.exponential(1.0 / eff.occlusion_rate)
    return events


def _occluder_shape(centre: np.ndarray, size: float, angle: float) -> np.ndarray:
    a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    r = 0.5 * size * (1.0 + 0.15 * np.cos(3 * a))
    pts = np.column_stack([r * np.cos(a), 0.6 * r * np.sin(a)])
    c, s = math.cos(angle), math.sin(angle)
    return centre + pts @ np.array([[c, s], [-s, c]])


def render_frames(traj: Trajectory, calibration: Calibration,
                  options: RenderOptions = RenderOptions()
                  ) -> Iterator[tuple[int, float, np.ndarray, tuple]]:
    """Frames of the trajectory seen by the camera, one at a time.

    Parameters
    ----------
    traj : Trajectory
        What to show.
    calibration : Calibration
        The camera (with an image size).
    options : RenderOptions
        Frame rate, marker, effects, placement.

    Yields
    ------
    (index, video time [s], BGR frame, (t_source, x, y, theta, visible))
    """
    if not isinstance(traj, Trajectory):
        raise ParameterError("trajectory", type(traj).__name__, "a Trajectory")
    if len(traj) < 1:
        raise RollerbladerError("trajectory: no samples to render")
    ren = Renderer(calibration, options)
    fps = options.fps
    span = float(traj.t[-1] - traj.t[0]) + options.pre_roll + options.post_roll
    n = int(math.floor(span * fps + 1e-9)) + 1
    t_video = np.arange(n) / fps
    t_src = traj.t[0] - options.pre_roll + t_video
    eff = options.effects
    qs, contacts = _sample(traj, t_src, options.place)
    events = _occlusions(n, fps, eff, ren.rng)
    ev_i = 0
    for k in range(n):
        occ = None
        while ev_i < len(events) and events[ev_i][1] < k:
            ev_i += 1
        if ev_i < len(events) and events[ev_i][0] <= k <= events[ev_i][1]:
            k0, _, off, ang = events[ev_i]
            centre = qs[k0, :2] + off * eff.occluder_size
            occ = _occluder_shape(centre, eff.occluder_size, ang)
        if eff.exposure > 0:
            sub = t_src[k] + eff.exposure * (np.linspace(0, 1, 5) - 0.5)
            qsub, _ = _sample(traj, sub, options.place)
            frame, vis = ren.draw_blurred(qsub, tuple(contacts[k]), occ)
        else:
            frame, vis = ren.draw(qs[k], tuple(contacts[k]), occluder=occ)
        yield k, float(t_video[k]), frame, (float(t_src[k]), float(qs[k, 0]),
                                            float(qs[k, 1]), float(qs[k, 2]), vis)


def render_video(traj: Trajectory, path: str | os.PathLike | None, calibration: Calibration,
                 options: RenderOptions = RenderOptions(), *, progress: bool = False,
                 quality: int = 17) -> RenderResult:
    """Render the trajectory to a video file (or only compute the truth if ``path`` is None).

    Parameters
    ----------
    traj : Trajectory
        What to show (e.g. ``Trajectory.from_csv(SIM.csv)``).
    path : str or path, optional
        Output video (``.mp4`` H.264, ``.avi`` Motion-JPEG, ...).
    calibration : Calibration
        The camera; :func:`auto_camera` makes one that frames the trajectory.
    options : RenderOptions
        Frame rate, marker, effects, placement.
    progress : bool
        Show a progress bar on stderr.
    quality : int
        H.264 constant rate factor (lower is better; 17 is visually lossless).

    Returns
    -------
    RenderResult
        With the ground truth of every frame.
    """
    writer = None
    rows = []
    frames = render_frames(traj, calibration, options)
    try:
        if path is not None:
            writer = VideoWriter(path, options.fps, calibration.image_size, quality=quality)
        n = int(math.floor((float(traj.t[-1] - traj.t[0]) + options.pre_roll
                            + options.post_roll) * options.fps + 1e-9)) + 1
        it: Any = frames
        if progress:
            from .._progress import progress_bar
            it = progress_bar(n, "render", "frame", show=None, iterable=frames)
        tv = []
        for _, t, frame, truth in it:
            if writer is not None:
                writer.write(frame)
            tv.append(t)
            rows.append(truth)
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    if writer is not None:
        writer.close()
    arr = np.array(rows, dtype=float)
    truth = RenderTruth(np.array(tv), arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4])
    return RenderResult(Path(path) if path is not None else None, calibration, truth,
                        options.fps, writer.codec if writer is not None else "")
