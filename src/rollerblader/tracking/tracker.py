"""Video (or camera) in, trajectory (t, x, y, theta) out.

Every frame goes through :class:`~.marker.MarkerDetector`; frames where the marker is not
found, partly hidden, or ambiguous are reported (frame, time, reason) and left out. The
detections are then checked as a whole:

0. *Size*: a square whose fitted side differs from the run's median by more than
   ``side_consistency`` (4%) has an edge hidden or cut, and is reported as ``occluded``.
1. *Jumps*: consecutive detections farther apart than ``max_speed`` allows split the
   track into pieces; the longest piece is trusted first and other pieces are kept only
   if they join it at a plausible speed. Rejected detections (something else orange while
   the marker was hidden) are reported as ``jump``.
2. *Heading*: a square gives its edges' direction only modulo 90 degrees. Within a run of
   consecutive frames, each angle takes the branch nearest to the prediction from the two
   frames before (constant turning rate), so the heading is continuous and unwrapped (no
   jump at +-pi). Across a gap (lost frames), the runs on both sides are extrapolated to
   the middle of the gap; the branch is taken only if no other branch could also be
   reached with angular accelerations up to ``max_angular_acceleration``; otherwise the
   run after the gap is reported as ``heading_ambiguous`` and left out. The first run takes
   the branch nearest to ``initial_heading``.
"""

from __future__ import annotations

import math
import os
import time
from collections import Counter
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError, check_fields, finite
from ._optional import cv2 as _cv2
from .calibration import Calibration
from .experiment import Experiment, write_experiment
from .marker import (
    QUARTER,
    STATUSES,
    ColourRange,
    DetectorOptions,
    FrameDetection,
    MarkerDetector,
    MarkerFit,
    MarkerSpec,
    wrap_quarter,
)
from .video import VideoSource, VideoWriter

#: Reasons beyond the detector's (see :data:`.marker.STATUSES`).
TRACK_STATUSES = dict(STATUSES, jump="detection far from the track",
                      heading_ambiguous="heading branch (90 deg) not determined after a gap")


@dataclass(frozen=True)
class TrackerOptions:
    """How to track.

    Parameters
    ----------
    marker : MarkerSpec
        Size [m] and colour of the marker.
    detector : DetectorOptions
        Tolerances of the per-frame detector.
    initial_heading : float
        Rough heading of the robot in the first tracked frame [rad]; the first run takes
        the 90-degree branch nearest to it. With 0, the robot's x axis should be within 45
        degrees of the floor's x axis at the start.
    max_speed : float
        Fastest plausible speed of the marker [m/s].
    jump_tolerance : float
        Allowance on top of ``max_speed`` times the time between detections [m].
    max_angular_acceleration : float
        Largest angular acceleration assumed when bridging a gap [rad/s^2].
    branch_margin : float
        Safety margin of the 90-degree branch decision [rad].
    side_consistency : float
        A frame whose fitted side differs from the run's median side by more than this
        fraction is left out (``occluded``): an edge hidden or cut shrinks the square.
    heading_gaps : {"strict", "nearest"}
        After a gap whose 90-degree branch cannot be settled: ``"strict"`` leaves the run
        after it out (``heading_ambiguous``); ``"nearest"`` takes the branch nearest to the
        extrapolation anyway (a guess, counted in the metadata as ``heading_guesses``).
    """

    marker: MarkerSpec = field(default_factory=MarkerSpec)
    detector: DetectorOptions = field(default_factory=DetectorOptions)
    initial_heading: float = 0.0
    max_speed: float = 2.0
    jump_tolerance: float = 0.03
    max_angular_acceleration: float = 5.0
    branch_margin: float = math.radians(10.0)
    side_consistency: float = 0.04
    heading_gaps: str = "strict"

    def __post_init__(self) -> None:
        if self.heading_gaps not in ("strict", "nearest"):
            raise ParameterError("tracker.heading_gaps", self.heading_gaps,
                                 "'strict' or 'nearest'")
        if not isinstance(self.marker, MarkerSpec):
            raise ParameterError("tracker.marker", self.marker, "a MarkerSpec")
        if not isinstance(self.detector, DetectorOptions):
            raise ParameterError("tracker.detector", self.detector, "a DetectorOptions")
        object.__setattr__(self, "initial_heading",
                           finite("tracker.initial_heading", self.initial_heading))
        check_fields(self, "tracker", {
            "max_speed": (0.0, 100.0), "jump_tolerance": (0.0, 10.0),
            "max_angular_acceleration": (0.0, 1e4), "branch_margin": (0.0, math.radians(40.0)),
            "side_consistency": (0.0, 1.0)}, open_low={"max_speed"})


@dataclass(frozen=True)
class FrameRecord:
    """One frame's outcome: ``status`` ``"ok"`` (with ``theta``) or why it is left out.

    Attributes
    ----------
    frame : int
        The frame's index.
    t : float
        Its time [s].
    status : str
        ``"ok"``, or why the frame is left out.
    detail : str
        More, for a person.
    fit : MarkerFit or None
        The marker's fit, when found.
    theta : float
        Heading [rad] (NaN when not ok).
    apparent_side : float or None
        Side of a marker-coloured square of another size [m].
    """

    frame: int
    t: float
    status: str
    detail: str = ""
    fit: MarkerFit | None = None
    theta: float = math.nan
    apparent_side: float | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def reason(self) -> str:
        return TRACK_STATUSES.get(self.status, self.status) + (f" ({self.detail})"
                                                               if self.detail else "")


@dataclass(frozen=True, eq=False)
class TrackResult:
    """The tracked path and the account of every frame.

    Attributes
    ----------
    records : tuple of FrameRecord
        Every frame read, in order.
    calibration : Calibration
        The pixel-to-floor mapping used.
    options : TrackerOptions
        The options used.
    fps : float
        Frame rate of the source [1/s] (NaN for a camera without one).
    source : str
        The video file or camera.
    seconds : float
        Processing time [s].
    meta : dict
        Extra metadata to write (e.g. the calibration file's name).
    """

    records: tuple[FrameRecord, ...]
    calibration: Calibration
    options: TrackerOptions
    fps: float
    source: str = ""
    seconds: float = 0.0
    meta: dict[str, str] = field(default_factory=dict)

    @property
    def tracked(self) -> tuple[FrameRecord, ...]:
        return tuple(r for r in self.records if r.ok)

    @property
    def lost(self) -> tuple[FrameRecord, ...]:
        return tuple(r for r in self.records if not r.ok)

    def _col(self, name: str) -> np.ndarray:
        rs = self.tracked
        if name in ("x", "y", "side", "residual", "visible"):
            return np.array([getattr(r.fit, name) for r in rs], dtype=float)
        return np.array([getattr(r, name) for r in rs], dtype=float)

    @property
    def t(self) -> np.ndarray:
        return self._col("t")

    @property
    def x(self) -> np.ndarray:
        return self._col("x")

    @property
    def y(self) -> np.ndarray:
        return self._col("y")

    @property
    def theta(self) -> np.ndarray:
        return self._col("theta")

    @property
    def frames(self) -> np.ndarray:
        return np.array([r.frame for r in self.tracked], dtype=int)

    def status_counts(self) -> dict[str, int]:
        """How many frames ended with each status."""
        return dict(Counter(r.status for r in self.records))

    @property
    def frames_per_second(self) -> float:
        """Processing rate [frames/s]."""
        return len(self.records) / self.seconds if self.seconds > 0 else math.nan

    def summary(self) -> dict[str, Any]:
        """How the frames went, JSON-ready.

        Returns
        -------
        dict
            ``source``; ``frames`` read, ``tracked`` and ``lost`` (left out);
            ``statuses``, frames per status (``ok`` included); ``frames_per_second``,
            the processing rate [frames/s] (None when not timed); ``marker_side_m``, the
            marker's side used [m]; ``apparent_side_m`` and ``apparent_side_frames``, the
            median side [m] of the clean marker-coloured squares of another size and in
            how many frames one was seen (None and 0 when none was).
        """
        n, ok = len(self.records), len(self.tracked)
        other = self.apparent_side()
        return {
            "source": self.source,
            "frames": n,
            "tracked": ok,
            "lost": n - ok,
            "statuses": dict(sorted(self.status_counts().items(), key=lambda kv: -kv[1])),
            "frames_per_second": self.frames_per_second if self.seconds else None,
            "marker_side_m": self.options.marker.side,
            "apparent_side_m": None if other is None else other[0],
            "apparent_side_frames": 0 if other is None else other[1],
        }

    def report(self) -> str:
        """A few lines for the terminal (also ``str(result)``)."""
        s = self.summary()
        fps = s["frames_per_second"]
        lines = [f"{s['frames']} frames read, {s['tracked']} tracked, {s['lost']} left out"
                 + (f" ({fps:.0f} frames/s)" if fps is not None else "")]
        for status, count in s["statuses"].items():
            if status != "ok":
                lines.append(f"  {count:6d}  {TRACK_STATUSES.get(status, status)}")
        size = self.size_hint()
        if size:
            lines.append(f"  {size}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def apparent_side(self) -> tuple[float, int] | None:
        """Median side [m] of the clean marker-coloured squares of another size than the
        marker's, and in how many frames one was seen (None if in none)."""
        sides = [r.apparent_side for r in self.records if r.apparent_side is not None]
        return (float(np.median(sides)), len(sides)) if sides else None

    def size_hint(self) -> str:
        """What to do when the marker seen is not the size given (else "")."""
        other = self.apparent_side()
        if other is None:
            return ""
        side, n = other
        return (f"An orange square {100 * side:.1f} cm across was found in {n} frame(s), "
                f"but the marker's side is {100 * self.options.marker.side:.1f} cm: give "
                f"--marker-side {side:.3f} (or leave --marker-side out to measure it from "
                "the first frames).")

    def to_experiment(self) -> Experiment:
        """The tracked frames as an :class:`~.experiment.Experiment`, with metadata."""
        if len(self.tracked) < 2:
            raise RollerbladerError(
                f"tracking {self.source!r}: the marker was found in {len(self.tracked)} of "
                f"{len(self.records)} frames; nothing to write. " + _hint(self))
        from .. import __version__
        counts = self.status_counts()
        lost = {k: v for k, v in counts.items() if k != "ok"}
        m = self.options.marker
        meta = {
            "source": self.source,
            "frame_rate": f"{self.fps:.6g}" if math.isfinite(self.fps) else
                          f"{_measured_rate(self.records):.6g} (measured from the clock)",
            "frames_total": str(len(self.records)),
            "frames_tracked": str(len(self.tracked)),
            "frames_lost": str(sum(lost.values())) + (
                " (" + ", ".join(f"{k}: {v}" for k, v in sorted(lost.items())) + ")"
                if lost else ""),
            "calibration": self.calibration.describe(),
            "calibration_homography": str(np.round(self.calibration.homography, 9).tolist()),
            "marker_side": f"{m.side:g}",
            "marker_colour": f"hue {m.colour.hue[0]:g}-{m.colour.hue[1]:g} deg, saturation >= "
                             f"{m.colour.saturation_min:g}, value >= {m.colour.value_min:g}",
            "initial_heading": f"{self.options.initial_heading:g}",
            "heading_gaps": self.options.heading_gaps,
            "heading_guesses": str(len({r.detail for r in self.tracked if r.detail})),
            "theta": "unwrapped; the 90 deg branch of the first run is the one nearest "
                     "initial_heading",
            "created": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "software": f"rollerblader {__version__}",
        }
        meta.update(self.meta)
        rs = self.tracked
        return Experiment(self.t, self.x, self.y, self.theta, meta,
                          {"frame": self.frames.astype(float),
                           "visible": np.array([r.fit.visible for r in rs]),
                           "residual_px": np.array([r.fit.residual for r in rs])})

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write the experiment CSV (the tracked frames, see :meth:`to_experiment`) to
        ``path`` (atomic).

        Parameters
        ----------
        path : str or os.PathLike
            The CSV file.
        """
        write_experiment(path, self.to_experiment())

    def lost_to_csv(self, path: str | os.PathLike) -> None:
        """Write the left-out frames to ``path`` as CSV: frame, t, status, reason
        (atomic).

        Parameters
        ----------
        path : str or os.PathLike
            The CSV file.
        """
        import csv
        import io

        from .calibration import write_text_atomic
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["frame", "t", "status", "reason"])
        for r in self.lost:
            w.writerow([r.frame, f"{r.t:.6f}", r.status, r.reason])
        write_text_atomic(path, buf.getvalue())


def _measured_rate(records: tuple[FrameRecord, ...]) -> float:
    if len(records) < 2 or records[-1].t <= records[0].t:
        return math.nan
    return (len(records) - 1) / (records[-1].t - records[0].t)


def _hint(res: TrackResult) -> str:
    counts = res.status_counts()
    if not counts:
        return "The video has no frames."
    if res.size_hint():
        return res.size_hint()
    top = max((k for k in counts if k != "ok"), key=lambda k: counts[k], default="")
    hints = {
        "not_found": "Check the marker's colour range (--hue, --saturation-min, "
                     "--value-min) and size (--marker-side) and the calibration's scale.",
        "wrong_size": "Check --marker-side and the calibration's scale (px per metre).",
        "occluded": "The marker is mostly hidden or cut; check the colour range.",
        "ambiguous": "Several orange squares are in view; remove or cover the others.",
        "at_border": "The marker is at the image edge; check the calibration.",
        "poor_fit": "The orange blob is not a clean square; check colour range and focus.",
    }
    return hints.get(top, "")


class Tracker:
    """Streaming use: feed frames one at a time, then take :meth:`result`.

    Parameters
    ----------
    calibration : Calibration
        Pixel-to-floor mapping.
    options : TrackerOptions
        Marker, tolerances, heading options.
    """

    def __init__(self, calibration: Calibration, options: TrackerOptions = TrackerOptions()):
        self.calibration = calibration
        self.options = options
        self.detector = MarkerDetector(calibration, options.marker, options.detector)
        self._records: list[FrameRecord] = []
        self._last_theta: float | None = None

    def update(self, image: np.ndarray, t: float, frame: int | None = None) -> FrameRecord:
        """Detect the marker in one BGR ``image`` taken at time ``t`` [s] (``frame``: its
        index, by default the count so far).

        The returned record's ``theta`` is a provisional (online) heading, the nearest
        branch to the previous frame's; :meth:`result` settles it using the whole run.

        Parameters
        ----------
        image : numpy.ndarray, shape (h, w, 3)
            The BGR frame (uint8).
        t : float
            Its time [s].
        frame : int, optional
            Its index.
        """
        det: FrameDetection = self.detector.detect(image)
        k = len(self._records) if frame is None else int(frame)
        theta = math.nan
        if det.ok:
            a = det.fit.angle
            ref = self.options.initial_heading if self._last_theta is None else self._last_theta
            theta = ref + float(wrap_quarter(a - ref))
            self._last_theta = theta
        rec = FrameRecord(k, float(t), det.status, det.detail, det.fit, theta,
                          det.apparent_side)
        self._records.append(rec)
        return rec

    def result(self, *, source: str = "", fps: float = math.nan, seconds: float = 0.0,
               meta: dict[str, str] | None = None) -> TrackResult:
        """Settle jumps and headings over all frames fed so far.

        ``source``, ``fps`` [1/s], ``seconds`` (processing time) and ``meta`` are recorded
        in the result for its metadata.

        Parameters
        ----------
        source : str, optional
            The video's name.
        fps : float, optional
            Its frame rate [1/s].
        seconds : float, optional
            Processing time [s].
        meta : dict of str to str, optional
            Further metadata.
        """
        recs = resolve(self._records, self.options)
        return TrackResult(tuple(recs), self.calibration, self.options, fps, source, seconds,
                           dict(meta or {}))


def resolve(records: list[FrameRecord], options: TrackerOptions) -> list[FrameRecord]:
    """Reject jumps and settle the 90-degree heading branches (see the module docstring).

    Parameters
    ----------
    records : list of FrameRecord
        Every frame's record, in order.
    options : TrackerOptions
        The tracker's options (jump limits).
    """
    recs = list(records)
    ok = [i for i, r in enumerate(recs) if r.status == "ok" and r.fit is not None]
    if not ok:
        return recs
    # 0. a square smaller (or larger) than the run's usual one is partly hidden or cut
    sides = np.array([recs[i].fit.side for i in ok])
    med = float(np.median(sides))
    for i, side in zip(ok, sides, strict=True):
        if abs(side / med - 1.0) > options.side_consistency:
            recs[i] = FrameRecord(recs[i].frame, recs[i].t, "occluded",
                                  f"side {100 * side:.2f} cm, the run's median "
                                  f"{100 * med:.2f} cm", recs[i].fit)
    ok = [i for i in ok if recs[i].status == "ok"]
    if not ok:
        return recs
    # 1. jumps: split into pieces of plausible motion, trust the longest first.
    t = np.array([recs[i].t for i in ok])
    p = np.array([[recs[i].fit.x, recs[i].fit.y] for i in ok])

    def plausible(a: int, b: int) -> bool:
        dist = float(np.hypot(*(p[b] - p[a])))
        return dist <= options.max_speed * abs(t[b] - t[a]) + options.jump_tolerance

    pieces: list[list[int]] = [[0]]
    for j in range(1, len(ok)):
        if plausible(j - 1, j):
            pieces[-1].append(j)
        else:
            pieces.append([j])
    accepted = np.zeros(len(pieces), dtype=bool)
    for k in sorted(range(len(pieces)), key=lambda k: -len(pieces[k])):
        before = [q for q in range(k) if accepted[q]]
        after = [q for q in range(k + 1, len(pieces)) if accepted[q]]
        fine = True
        if before and not plausible(pieces[before[-1]][-1], pieces[k][0]):
            fine = False
        if after and not plausible(pieces[k][-1], pieces[after[0]][0]):
            fine = False
        accepted[k] = fine
    keep: list[int] = []
    for k, piece in enumerate(pieces):
        if accepted[k]:
            keep.extend(piece)
            continue
        for j in piece:
            i = ok[j]
            recs[i] = FrameRecord(recs[i].frame, recs[i].t, "jump",
                                  f"at ({p[j][0]:.3f}, {p[j][1]:.3f}) m, off the track",
                                  recs[i].fit)
    idx = [ok[j] for j in keep]
    if not idx:
        return recs
    # 2. runs of consecutive frames with a continuous heading
    tt = np.array([recs[i].t for i in idx])
    fr = np.array([recs[i].frame for i in idx])
    alpha = np.array([recs[i].fit.angle for i in idx])
    dts = np.diff(tt)
    step = float(np.median(dts[np.diff(fr) == 1])) if np.any(np.diff(fr) == 1) else math.inf
    margin = options.branch_margin
    runs: list[list[int]] = []
    theta = np.empty(len(idx))
    for j in range(len(idx)):
        new = (j == 0 or fr[j] - fr[j - 1] != 1 or dts[j - 1] > 1.5 * step)
        if not new:
            run = runs[-1]
            pred = theta[run[-1]]
            if len(run) >= 2:
                a, b = run[-2], run[-1]
                pred += (theta[b] - theta[a]) / (tt[b] - tt[a]) * (tt[j] - tt[b])
            e = float(wrap_quarter(alpha[j] - pred))
            if abs(e) > 0.25 * math.pi - margin:
                new = True
            else:
                theta[j] = pred + e
                run.append(j)
        if new:
            theta[j] = alpha[j]
            runs.append([j])
    # 3. link runs across gaps
    status = ["ok"] * len(idx)
    detail = [""] * len(idx)

    def rate(run: list[int], at_end: bool) -> float | None:
        sel = run[-5:] if at_end else run[:5]
        if len(sel) < 2:
            return None
        ts, th = tt[sel], theta[sel]
        return float(np.polyfit(ts - ts.mean(), th, 1)[0])

    first = runs[0]
    shift = QUARTER * round((options.initial_heading - theta[first[0]]) / QUARTER)
    theta[first] += shift
    last = first
    for run in runs[1:]:
        wa, wb = rate(last, True), rate(run, False)
        wa = wb if wa is None else wa
        wb = wa if wb is None else wb
        wa = 0.0 if wa is None else wa
        wb = 0.0 if wb is None else wb
        ta, tb = tt[last[-1]], tt[run[0]]
        tm = 0.5 * (ta + tb)
        ea = theta[last[-1]] + wa * (tm - ta)
        eb = theta[run[0]] - wb * (tb - tm)
        k = round((ea - eb) / QUARTER)
        e = abs((ea - eb) - k * QUARTER)
        bound = options.max_angular_acceleration * (tb - ta) ** 2 / 4.0
        unsure = e > 0.25 * math.pi - margin or 0.5 * math.pi - e <= bound + margin
        if unsure and options.heading_gaps == "strict":
            for j in run:
                status[j] = "heading_ambiguous"
                detail[j] = (f"{tb - ta:.2f} s since the last settled frame "
                             f"{recs[idx[last[-1]]].frame}")
            continue
        if unsure:
            for j in run:
                detail[j] = (f"heading branch guessed across the {tb - ta:.2f} s gap before "
                             f"frame {recs[idx[run[0]]].frame}")
        theta[run] += k * QUARTER
        last = run
    for j, i in enumerate(idx):
        r = recs[i]
        recs[i] = FrameRecord(r.frame, r.t, status[j], detail[j], r.fit,
                              float(theta[j]) if status[j] == "ok" else math.nan)
    return recs


def track_video(source: str | int | os.PathLike, calibration: Calibration,
                options: TrackerOptions = TrackerOptions(), *, fps: float | None = None,
                timestamps: str = "frames", max_frames: int | None = None,
                duration: float | None = None, progress: bool = False,
                preview: str | os.PathLike | None = None,
                meta: dict[str, str] | None = None) -> TrackResult:
    """Track the marker through a video file or a camera.

    Parameters
    ----------
    source : str, path or int
        Video file (anything OpenCV reads: MP4, AVI/MJPG, ...) or a camera index.
    calibration : Calibration
        Pixel-to-floor mapping.
    options : TrackerOptions
        Marker, tolerances, heading options.
    fps : float, optional
        Frame rate [1/s], overriding the file's.
    timestamps : {"frames", "container"}
        Frame times from the frame rate or from the file (see :class:`~.video.VideoSource`).
    max_frames : int, optional
        Stop after this many frames.
    duration : float, optional
        For a camera: stop after this many seconds (Ctrl-C also stops it cleanly).
    progress : bool
        Show a progress bar on stderr.
    preview : str or path, optional
        Write a video with the detected marker and heading drawn on each frame. For a file
        it is drawn in a second pass with the settled headings; for a camera, live.
    meta : dict, optional
        Extra metadata for the experiment file.

    Returns
    -------
    TrackResult
    """
    tracker = Tracker(calibration, options)
    src = VideoSource(source, fps=fps, timestamps=timestamps, max_frames=max_frames,
                      duration=duration)
    live_writer = None
    label = f"camera {src.source}" if src.is_camera else str(src.source)
    t_start = time.perf_counter()
    busy = 0.0
    try:
        if calibration.image_size is not None and tuple(src.size) != calibration.image_size \
                and src.size != (0, 0):
            raise ParameterError("video frame size", f"{src.size[0]}x{src.size[1]}",
                                 f"{calibration.image_size[0]}x{calibration.image_size[1]} "
                                 "(the calibration's image size)")
        if preview is not None and src.is_camera:
            live_writer = VideoWriter(preview, src.fps if math.isfinite(src.fps) else 10.0,
                                      src.size)
        frames: Any = src
        bar = None
        if progress:
            from .._progress import progress_bar
            bar = progress_bar(src.frame_count, "track", "frame", show=None)
        try:
            for fr in frames:
                t0 = time.perf_counter()
                rec = tracker.update(fr.image, fr.t, fr.index)
                busy += time.perf_counter() - t0
                if live_writer is not None:
                    live_writer.write(draw_overlay(fr.image, rec, calibration, options))
                if bar is not None:
                    bar.update(1)
        except KeyboardInterrupt:
            if not src.is_camera:
                raise
        finally:
            if bar is not None:
                bar.close()
    except BaseException:
        if live_writer is not None:
            live_writer.abort()
        src.close()
        raise
    src.close()
    if live_writer is not None:
        live_writer.close()
    seconds = time.perf_counter() - t_start
    result = tracker.result(source=label, fps=src.fps, seconds=seconds,
                            meta=dict(meta or {}, detect_seconds=f"{busy:.3f}"))
    if preview is not None and not src.is_camera:
        write_preview(source, result, preview, fps=fps, progress=progress)
    return result


MEASURE_FRAMES = 30  # frames read at most to measure the marker's side
MEASURE_FITS = 5     # clean squares that settle it


@dataclass(frozen=True)
class SideMeasurement:
    """The marker's side measured from the first frames of a video.

    Attributes
    ----------
    side : float
        Median fitted side [m].
    fits : int
        Frames in which a clean square was fitted.
    frames : int
        Frames read.
    spread : float
        (largest - smallest) / median of the fitted sides.
    """

    side: float
    fits: int
    frames: int
    spread: float


def measure_marker_side(source: str | int | os.PathLike, calibration: Calibration,
                        colour: ColourRange | None = None,
                        detector: DetectorOptions | None = None, *,
                        frames: int = MEASURE_FRAMES, fits: int = MEASURE_FITS
                        ) -> SideMeasurement | None:
    """Measure the side of the square marker from the first frames of a video.

    In each frame the largest marker-coloured blob is fitted as a square of any size
    (:meth:`~.marker.MarkerDetector.measure_side`: the edge fit of the tracker, started
    from the side the blob's area suggests); reading stops after ``fits`` clean squares
    or ``frames`` frames, and the median side is returned. For a camera the frames read
    here are not tracked.

    Parameters
    ----------
    source : str, path or int
        Video file or camera index.
    calibration : Calibration
        Pixel-to-floor mapping (the side is measured on the floor, in metres).
    colour : ColourRange, optional
        What counts as marker-coloured (default: orange).
    detector : DetectorOptions, optional
        Tolerances of the square fit (default: the tracker's).
    frames : int
        Most frames to read.
    fits : int
        Clean squares after which to stop.

    Returns
    -------
    SideMeasurement or None
        None if no frame held a clean marker-coloured square.
    """
    spec = MarkerSpec(colour=colour) if colour is not None else MarkerSpec()
    det = MarkerDetector(calibration, spec, detector or DetectorOptions())
    sides: list[float] = []
    n = 0
    with VideoSource(source, max_frames=frames) as src:
        for fr in src:
            n += 1
            fit = det.measure_side(fr.image)
            if fit is not None:
                sides.append(fit.side)
                if len(sides) >= fits:
                    break
    if not sides:
        return None
    med = float(np.median(sides))
    return SideMeasurement(med, len(sides), n, (max(sides) - min(sides)) / med)


def draw_overlay(image: np.ndarray, rec: FrameRecord, calibration: Calibration,
                 options: TrackerOptions, trail: np.ndarray | None = None) -> np.ndarray:
    """A copy of the frame with the detection (or the reason for none) drawn on it.

    Parameters
    ----------
    image : numpy.ndarray, shape (h, w, 3)
        The BGR frame.
    rec : FrameRecord
        The frame's outcome.
    calibration : Calibration
        The camera.
    options : TrackerOptions
        The tracker's options (the marker's size).
    trail : numpy.ndarray, shape (n, 2), optional
        Recent floor positions [m], drawn as a trail.
    """
    cv2 = _cv2()
    out = image.copy()
    h, w = out.shape[:2]
    font = cv2.FONT_HERSHEY_SIMPLEX
    scale = max(0.42, w / 1500)
    if trail is not None and len(trail) > 1:
        pts = np.round(calibration.floor_to_image(trail) * 16).astype(np.int32)
        cv2.polylines(out, [pts.reshape(-1, 1, 2)], False, (255, 200, 0), 1, cv2.LINE_AA, 4)
    if rec.fit is not None:
        colour = (0, 220, 0) if rec.ok else (0, 0, 255)
        quad = np.round(rec.fit.corners * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [quad], True, colour, 1, cv2.LINE_AA, 4)
        c = np.array([rec.fit.x, rec.fit.y])
        cu = calibration.floor_to_image(c)
        cv2.circle(out, tuple(int(v) for v in np.round(cu * 16)), 2 * 16, colour, -1,
                   cv2.LINE_AA, 4)
        if rec.ok and math.isfinite(rec.theta):
            tip = c + 1.6 * options.marker.side * np.array([math.cos(rec.theta),
                                                            math.sin(rec.theta)])
            tu = calibration.floor_to_image(tip)
            cv2.arrowedLine(out, tuple(int(v) for v in np.round(cu)),
                            tuple(int(v) for v in np.round(tu)), (0, 255, 255), 1,
                            cv2.LINE_AA, 0, 0.3)
    if rec.ok:
        text = (f"t={rec.t:7.2f} s  x={rec.fit.x:+.3f} y={rec.fit.y:+.3f} m  "
                f"theta={math.degrees(rec.theta):+7.1f} deg")
        colour = (255, 255, 255)
    else:
        text = f"t={rec.t:7.2f} s  LOST: {rec.reason}"
        colour = (90, 90, 255)
    (tw, th), base = cv2.getTextSize(text, font, scale, 1)
    band = out[0:th + base + 8, 0:min(w, tw + 12)]
    band[:] = (band * 0.35).astype(np.uint8)
    cv2.putText(out, text, (6, th + 4), font, scale, colour, 1, cv2.LINE_AA)
    return out


def write_preview(source: str | int | os.PathLike, result: TrackResult,
                  out: str | os.PathLike, *, fps: float | None = None,
                  progress: bool = False, trail_seconds: float = 3.0) -> None:
    """Re-read the video and write it with the settled detections drawn on each frame.

    Parameters
    ----------
    source : str, int or os.PathLike
        The video (a file, or a camera index).
    result : TrackResult
        The settled tracking result.
    out : str or os.PathLike
        The video file to write.
    fps : float, optional
        Frame rate [1/s]; the source's when None.
    progress : bool, optional
        Show a progress bar.
    trail_seconds : float, optional
        Length of the drawn trail [s] (default 3).
    """
    src = VideoSource(source, fps=fps, max_frames=len(result.records))
    by_frame = {r.frame: r for r in result.records}
    writer = None
    bar = None
    try:
        writer = VideoWriter(out, src.fps, src.size)
        if progress:
            from .._progress import progress_bar
            bar = progress_bar(len(result.records), "preview", "frame", show=None)
        tracked = result.tracked
        tt = np.array([r.t for r in tracked])
        pts = np.array([[r.fit.x, r.fit.y] for r in tracked]) if tracked else np.zeros((0, 2))
        for fr in src:
            rec = by_frame.get(fr.index)
            if rec is None:
                break
            lo = np.searchsorted(tt, fr.t - trail_seconds)
            hi = np.searchsorted(tt, fr.t, side="right")
            writer.write(draw_overlay(fr.image, rec, result.calibration, result.options,
                                      pts[lo:hi]))
            if bar is not None:
                bar.update(1)
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    finally:
        if bar is not None:
            bar.close()
        src.close()
    writer.close()

