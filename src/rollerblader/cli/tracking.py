"""Subcommands for experiments: ``calibrate``, ``track``, ``render`` and ``compare``.

A thin layer over :mod:`rollerblader.tracking`; every option maps onto a field of the
options dataclasses there. Bad input raises :class:`RollerbladerError`, which
``rollerblader`` prints as one line (exit status 2).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from .._io import Outputs, atomic_output
from .._validation import ParameterError, RollerbladerError, read_text

FIGURE_EXT = (".png", ".pdf", ".svg")
CALIBRATION_EXT = (".json", ".toml")

# -- argument parsing helpers ------------------------------------------------------------


def _floats(text: str, n: int | tuple[int, ...], what: str) -> tuple[float, ...]:
    counts = (n,) if isinstance(n, int) else n
    try:
        vals = tuple(float(v) for v in text.replace(";", ",").split(","))
    except ValueError:
        raise ParameterError(what, text, f"{' or '.join(map(str, counts))} numbers "
                                         "separated by commas") from None
    if len(vals) not in counts or not all(math.isfinite(v) for v in vals):
        raise ParameterError(what, text, f"{' or '.join(map(str, counts))} finite numbers "
                                         "separated by commas")
    return vals


def _size(text: str) -> tuple[int, int]:
    parts = text.lower().replace(",", "x").split("x")
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        raise ParameterError("--size", text, "WIDTHxHEIGHT in pixels, e.g. 640x480") from None
    if w < 8 or h < 8:
        raise ParameterError("--size", text, "at least 8x8 pixels")
    return w, h


def _say(text: str) -> None:
    print(text, file=sys.stdout)


def _note(text: str) -> None:
    print(text, file=sys.stderr)


# -- calibrate ---------------------------------------------------------------------------


def _read_points(path: str) -> tuple[list[list[float]], list[list[float]]]:
    text = read_text(path, "points", "CSV text with columns x,y (floor, m) and u,v (pixel)")
    rows = [ln.strip() for ln in text.splitlines()
            if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        raise RollerbladerError(f"points file {path!r}: empty")
    header = [h.strip().lower() for h in rows[0].replace(";", ",").split(",")]
    need = ["x", "y", "u", "v"]
    if not all(k in header for k in need):
        raise RollerbladerError(f"points file {path!r}: the header must name the columns "
                                f"x, y (floor, m) and u, v (pixel); it is {header}")
    floor, image = [], []
    for no, line in enumerate(rows[1:], start=2):
        vals = [v.strip() for v in line.replace(";", ",").split(",")]
        if len(vals) != len(header):
            raise RollerbladerError(f"points file {path!r}: row {no} has {len(vals)} values, "
                                    f"the header {len(header)}")
        try:
            d = {h: float(v) for h, v in zip(header, vals, strict=True) if h in need}
        except ValueError:
            raise RollerbladerError(f"points file {path!r}: row {no} is not all numbers") \
                from None
        floor.append([d["x"], d["y"]])
        image.append([d["u"], d["v"]])
    return floor, image


def _first_frame(path: str) -> Any:
    from ..tracking._optional import cv2 as _cv2
    cv2 = _cv2()
    p = Path(path)
    if not p.is_file():
        raise RollerbladerError(f"image {path!r}: no such file")
    img = cv2.imread(str(p), cv2.IMREAD_COLOR)
    if img is None:
        cap = cv2.VideoCapture(str(p))
        ok, img = cap.read()
        cap.release()
        if not ok:
            raise RollerbladerError(f"image {path!r}: neither an image nor a video OpenCV "
                                    "reads")
    return img


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Run ``rollerblader calibrate``: fit a camera calibration from floor points.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    with Outputs() as outs:  # every output checked first; all written, or none
        return _calibrate(args, outs)


def _calibrate(args: argparse.Namespace, outs: Outputs) -> int:
    from ..tracking.calibration import Calibration, diagnose_points, draw_calibration
    out = outs.add("--out", args.out, CALIBRATION_EXT, inputs=[args.points])
    size = _size(args.image_size) if args.image_size else None
    if bool(args.check_image) != bool(args.overlay):
        raise RollerbladerError("calibrate: --check-image IMAGE and --overlay OUT.png go "
                                "together")
    ov = outs.add("--overlay", args.overlay, (".png", ".jpg", ".jpeg"),
                  inputs=[args.check_image, args.points])
    modes = sum(bool(v) for v in (args.points, args.point, args.scale is not None))
    if modes != 1:
        raise RollerbladerError("calibrate: give exactly one of --points FILE, --point "
                                "X,Y,U,V (four or more times), or --scale PX_PER_M "
                                "--origin U,V")
    if args.scale is not None:
        if args.origin is None:
            raise RollerbladerError("calibrate: --scale needs --origin U,V (the pixel of the "
                                    "floor origin)")
        if args.distortion:
            raise RollerbladerError("calibrate: --distortion goes with --points/--point")
        cal = Calibration.from_scale(args.scale, _floats(args.origin, 2, "--origin"), size)
    else:
        if args.origin is not None:
            raise RollerbladerError("calibrate: --origin goes with --scale")
        if args.points:
            floor, image = _read_points(args.points)
        else:
            pts = [_floats(p, 4, "--point") for p in args.point]
            floor = [[p[0], p[1]] for p in pts]
            image = [[p[2], p[3]] for p in pts]
        K = dist = None
        if args.distortion:
            if not args.camera_matrix:
                raise RollerbladerError("calibrate: --distortion needs --camera-matrix "
                                        "FX,FY,CX,CY")
            fx, fy, cx, cy = _floats(args.camera_matrix, 4, "--camera-matrix")
            K = [[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]
            dist = list(_floats(args.distortion, (4, 5), "--distortion"))
        elif args.camera_matrix:
            raise RollerbladerError("calibrate: --camera-matrix goes with --distortion")
        cal = Calibration.from_points(floor, image, camera_matrix=K, distortion=dist,
                                      image_size=size)
        err_px = cal.reprojection_errors(floor, image)
        err_m = cal.floor_errors(floor, image)
        _say(f"{len(floor)} points:  point      floor (m)          pixel       residual")
        for i, ((x, y), (u, v), ep, em) in enumerate(zip(floor, image, err_px, err_m,
                                                         strict=True), start=1):
            _say(f"  {i:3d}  ({x:+8.3f}, {y:+8.3f})  ({u:7.1f}, {v:7.1f})  "
                 f"{ep:5.2f} px  {1000 * em:6.1f} mm")
        if len(floor) == 4:
            _note("note: four points fit a homography exactly, so a mistyped point cannot "
                  "show here; give six or more to check them")
        problem = diagnose_points(cal, floor, image, args.max_error,
                                  limit_name="--max-error", camera_matrix=K, distortion=dist)
        if problem:
            raise RollerbladerError(f"calibrate: {problem}")
    _write_calibration(cal, out)
    _say(f"calibration: {cal.describe()}")
    outs.later(f"wrote {args.out}")
    if args.check_image:
        from ..tracking._optional import cv2 as _cv2
        img = _first_frame(args.check_image)
        if size is not None and (img.shape[1], img.shape[0]) != size:
            raise RollerbladerError(f"calibrate: the check image is {img.shape[1]}x"
                                    f"{img.shape[0]}, not the --image-size {size[0]}x{size[1]}")
        drawn = draw_calibration(img, cal, spacing=args.grid)
        with atomic_output(ov, "overlay image") as tmp:
            if not _cv2().imwrite(str(tmp), drawn):
                raise RollerbladerError(f"cannot write {args.overlay!r}")
        outs.later(f"wrote {args.overlay} (floor grid every {args.grid:g} m drawn on the "
                   "image)")
    return 0


# -- track -------------------------------------------------------------------------------


def _read_calibration(path: str) -> Any:
    """A camera calibration file: TOML if its name ends in ``.toml``, else JSON."""
    from ..tracking.calibration import Calibration
    return (Calibration.from_toml(path) if Path(path).suffix.lower() == ".toml"
            else Calibration.from_json(path))


def _write_calibration(cal: Any, path: str | Path) -> None:
    """Write a camera calibration as TOML if the name ends in ``.toml``, else as JSON."""
    if Path(path).suffix.lower() == ".toml":
        cal.to_toml(path)
    else:
        cal.to_json(path)


def _calibration_from_args(args: argparse.Namespace) -> tuple[Any, str]:
    from ..tracking.calibration import Calibration
    if args.calibration and (args.scale is not None or args.origin is not None):
        raise RollerbladerError("track: give --calibration FILE or --scale PX_PER_M --origin "
                                "U,V, not both")
    if args.calibration:
        return _read_calibration(args.calibration), str(args.calibration)
    if args.scale is None or args.origin is None:
        raise RollerbladerError("track: the pixels need a floor frame: give --calibration "
                                "FILE (from 'rollerblader calibrate'), or --scale PX_PER_M "
                                "and --origin U,V for a camera looking straight down")
    return Calibration.from_scale(args.scale, _floats(args.origin, 2, "--origin")), \
        f"scale {args.scale:g} px/m, origin {args.origin}"


def _marker_from_args(args: argparse.Namespace, side: float | None = None) -> Any:
    from ..tracking.marker import ColourRange, MarkerSpec
    colour = ColourRange(hue=_floats(args.hue, 2, "--hue"),
                         saturation_min=args.saturation_min, value_min=args.value_min)
    side = args.marker_side if side is None else side
    return MarkerSpec(colour=colour) if side is None else MarkerSpec(side=side, colour=colour)


def _measured_side(args: argparse.Namespace, cal: Any, detector: Any) -> float | None:
    """Without --marker-side: the side measured from the first frames (None: default)."""
    from ..tracking.marker import MarkerSpec
    from ..tracking.tracker import MEASURE_FRAMES, measure_marker_side
    if args.marker_side is not None:
        return None
    m = measure_marker_side(args.video, cal, _marker_from_args(args).colour, detector)
    if m is None:
        _note(f"marker side: no clean marker-coloured square in the first {MEASURE_FRAMES} "
              f"frames to measure; using {100 * MarkerSpec().side:g} cm (give --marker-side)")
        return None
    _say(f"marker side {100 * m.side:.1f} cm, measured in {m.fits} of the first {m.frames} "
         f"frames (spread {100 * m.spread:.1f}%); --marker-side sets it")
    return m.side


def cmd_track(args: argparse.Namespace) -> int:
    """Run ``rollerblader track``: track the marker in an overhead video.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    with Outputs() as outs:  # every output checked first; all written, or none
        return _track(args, outs)


def _track(args: argparse.Namespace, outs: Outputs) -> int:
    from ..tracking.marker import DetectorOptions
    from ..tracking.plots import save_figure, track_figure
    from ..tracking.tracker import TrackerOptions, track_video
    from ..tracking.video import WRITE_FORMATS
    inputs = [args.video, args.calibration]
    out = outs.add("--out", args.out, (".csv",), inputs=inputs)
    preview = outs.add("--preview", args.preview, WRITE_FORMATS, inputs=inputs,
                       kind="video file")
    plot = outs.add("--plot", args.plot, FIGURE_EXT, inputs=inputs)
    lost_csv = outs.add("--lost", args.lost, (".csv",), inputs=inputs)
    cal, cal_label = _calibration_from_args(args)
    detector = DetectorOptions(min_visible=args.min_visible, max_residual=args.max_residual)
    side = _measured_side(args, cal, detector)
    options = TrackerOptions(marker=_marker_from_args(args, side), detector=detector,
                             initial_heading=math.radians(args.initial_heading),
                             max_speed=args.max_speed, heading_gaps=args.heading_gaps)
    res = track_video(args.video, cal, options, fps=args.fps, timestamps=args.timestamps,
                      max_frames=args.max_frames, duration=args.duration,
                      progress=not args.no_progress, preview=preview,
                      meta={"calibration_file": cal_label})
    exp = res.to_experiment()
    exp.to_csv(out)
    _say(res.report())
    outs.later(f"wrote {args.out} ({len(exp)} samples, {exp.duration:.2f} s)")
    lost = res.lost
    if lost:
        shown = ", ".join(f"{r.frame} ({r.status})" for r in lost[:8])
        _note(f"left out: frames {shown}" + (f" and {len(lost) - 8} more" if len(lost) > 8
                                             else "")
              + ("" if args.lost else "; --lost FILE lists them all with reasons"))
        if len(lost) > 0.2 * len(res.records):
            _note(f"warning: {100 * len(lost) / len(res.records):.0f}% of the frames were "
                  "left out")
    if args.lost:
        res.lost_to_csv(lost_csv)
        outs.later(f"wrote {args.lost} ({len(lost)} frames left out, with reasons)")
    if args.preview:
        outs.later(f"wrote {args.preview}")
    if args.plot:
        import numpy as np
        fig = track_figure(exp, title=f"tracked: {Path(str(args.video)).name}",
                           lost_times=np.array([r.t for r in lost]))
        save_figure(fig, plot)
        outs.later(f"wrote {args.plot}")
    return 0


# -- render ------------------------------------------------------------------------------


def cmd_render(args: argparse.Namespace) -> int:
    """Run ``rollerblader render``: render a synthetic overhead video of a trajectory.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..tracking.video import WRITE_FORMATS
    with Outputs() as outs:  # every output checked first; all written, or none
        return _render(args, outs, WRITE_FORMATS)


def _render(args: argparse.Namespace, outs: Outputs, video_ext: tuple[str, ...]) -> int:
    from ..tracking.calibration import Calibration
    from ..tracking.marker import MarkerSpec
    from ..tracking.render import CameraEffects, RenderOptions, auto_camera, render_video
    from ..tracking.synthetic import KINDS, demo_trajectory
    from ..trajectory import Trajectory
    inputs = [args.sim, args.calibration]
    out = outs.add("--out", args.out, video_ext, inputs=inputs, kind="video file")
    cal_name = args.calibration_out or str(Path(args.out).with_name(
        Path(args.out).stem + ".calibration.json"))
    cal_out = outs.add("--calibration-out", cal_name, CALIBRATION_EXT, inputs=inputs)
    truth = outs.add("--truth", args.truth, (".csv",), inputs=inputs)
    if args.sim.startswith("demo:"):
        kind = args.sim[5:]
        if kind not in KINDS:
            raise ParameterError("SIM", args.sim, f"a CSV file or one of "
                                                  f"{['demo:' + k for k in KINDS]}")
        traj = demo_trajectory(kind, duration=args.demo_duration)
    else:
        traj = Trajectory.from_csv(args.sim)
        if len(traj) < 2:
            raise RollerbladerError(f"{args.sim!r}: fewer than 2 samples")
    place = _floats(args.place, 3, "--place")
    place = (place[0], place[1], math.radians(place[2]))
    dist = list(_floats(args.distortion, (1, 2, 4, 5), "--distortion")) \
        if args.distortion else None
    if dist is not None:
        dist = (dist + [0.0] * 5)[:5] if len(dist) != 4 else dist + [0.0]
    effects = CameraEffects(noise=args.noise, blur=args.blur, lighting=args.lighting,
                            occlusion_rate=args.occlusion_rate,
                            occlusion_duration=args.occlusion_duration,
                            exposure=args.exposure, seed=args.seed)
    options = RenderOptions(fps=args.fps, marker=MarkerSpec(side=args.marker_side),
                            effects=effects, place=place, pre_roll=args.pre_roll,
                            post_roll=args.post_roll, floor=args.floor)
    size = _size(args.size)
    if args.calibration:
        cal = _read_calibration(args.calibration)
        if cal.image_size is None:
            cal = Calibration(cal.homography, cal.camera_matrix, cal.distortion, size, cal.kind)
    elif args.view_width is not None:
        centre = _floats(args.centre, 2, "--centre") if args.centre else (0.0, 0.0)
        cal = Calibration.pinhole(size, view_width=args.view_width, centre=centre,
                                  tilt=math.radians(args.tilt), yaw=math.radians(args.yaw),
                                  distortion=dist)
    else:
        if args.centre:
            raise RollerbladerError("render: --centre goes with --view-width")
        cal = auto_camera(traj, options, image_size=size, tilt=math.radians(args.tilt),
                          yaw=math.radians(args.yaw), distortion=dist)
    res = render_video(traj, out, cal, options, progress=not args.no_progress,
                       quality=args.quality)
    _write_calibration(cal, cal_out)
    outs.later(f"wrote {args.out} ({len(res.truth.t)} frames at {args.fps:g} fps, "
               f"{res.codec}; camera: {cal.describe()})")
    outs.later(f"wrote {cal_name} (the camera's calibration: use it with 'rollerblader "
               "track --calibration')")
    if args.truth:
        res.truth.to_experiment({"source": str(args.out), "what": "ground truth of the "
                                 "rendered video (t is video time, t_source the "
                                 "trajectory's)",
                                 "frame_rate": f"{args.fps:g}"}).to_csv(truth)
        outs.later(f"wrote {args.truth} (ground truth per frame)")
    return 0


# -- compare -----------------------------------------------------------------------------


def cmd_compare(args: argparse.Namespace) -> int:
    """Run ``rollerblader compare``: compare a real run with the simulation.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..tracking.calibration import write_text_atomic
    from ..tracking.compare import CompareOptions, compare
    from ..tracking.experiment import read_experiment
    from ..tracking.plots import comparison_figure, save_figure
    with Outputs() as outs:  # every output checked first; all written, or none
        return _compare(args, outs, compare, CompareOptions, read_experiment,
                        comparison_figure, save_figure, write_text_atomic)


def _compare(args, outs, compare, CompareOptions, read_experiment, comparison_figure,
             save_figure, write_text_atomic) -> int:
    inputs = [args.sim, args.exp]
    plot = outs.add("--plot", args.plot, FIGURE_EXT, inputs=inputs)
    jsn = outs.add("--json", args.json, (".json",), inputs=inputs)
    aligned = outs.add("--aligned", args.aligned, (".csv",), inputs=inputs)
    sim = read_experiment(args.sim)
    exp = read_experiment(args.exp, angle_unit=args.angle_unit, length_unit=args.length_unit)
    options = CompareOptions(time_offset=args.time_offset, max_offset=args.max_offset,
                             align=args.align, align_window=args.align_window,
                             period=args.period, branch=not args.no_branch)
    cmp = compare(sim, exp, options)
    _say(f"simulation  {args.sim}  ({len(sim)} samples, {sim.duration:.2f} s)")
    _say(f"experiment  {args.exp}  ({len(exp)} samples, {exp.duration:.2f} s)")
    _say(cmp.report())
    if args.json:
        write_text_atomic(jsn, json.dumps(cmp.summary(), indent=2) + "\n")
        outs.later(f"wrote {args.json}")
    if args.aligned:
        a = cmp.aligned
        meta = dict(a.meta, aligned_to=str(args.sim),
                    time_offset=f"{cmp.time_offset:.6f}",
                    transform=f"x0={cmp.transform[0]:.6f} y0={cmp.transform[1]:.6f} "
                              f"phi={cmp.transform[2]:.6f}")
        type(a)(a.t, a.x, a.y, a.theta, meta, dict(a.extra)).to_csv(aligned)
        outs.later(f"wrote {args.aligned} (the experiment in the simulation's time and "
                   "frame)")
    if args.plot:
        fig = comparison_figure(cmp, title=args.title or
                                f"{Path(args.sim).name} vs {Path(args.exp).name}",
                                layout=args.layout)
        save_figure(fig, plot)
        outs.later(f"wrote {args.plot}")
    return 0


# -- registration ------------------------------------------------------------------------


def _add_marker_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("marker")
    g.add_argument("--marker-side", type=float, default=None, metavar="M",
                   help="side of the square marker [m] (default: measured from the first "
                        "frames; 0.08 if no clean square is seen there)")
    g.add_argument("--hue", default="10,45", metavar="LO,HI",
                   help="hue range of the marker [deg, 0-360; LO > HI wraps through red] "
                        "(orange)")
    g.add_argument("--saturation-min", type=float, default=0.45, metavar="S",
                   help="lowest saturation [0-1]")
    g.add_argument("--value-min", type=float, default=0.2, metavar="V",
                   help="lowest brightness [0-1]")


class _Help(argparse.HelpFormatter):
    """Shows an option's default when it has a meaningful one and the help does not."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        d = action.default
        if "default" not in text and action.option_strings \
                and not (d is None or d is False or d == argparse.SUPPRESS):
            text += " (default: %(default)s)"
        return text


def register(subparsers: Any) -> None:
    """Add ``calibrate``, ``track``, ``render`` and ``compare`` to the ``rollerblader``
    command.

    Parameters
    ----------
    subparsers : argparse.ArgumentParser._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    fmt = _Help

    # calibrate
    p = subparsers.add_parser(
        "calibrate", help="pixel-to-floor calibration from floor points or a scale",
        formatter_class=fmt,
        description="Make a calibration file for 'track'. Either fit a homography to four "
                    "or more floor points whose pixels you know (--points FILE with columns "
                    "x,y,u,v, or --point X,Y,U,V repeated), or, for a camera looking "
                    "straight down, give the scale and the pixel of the floor origin. Image "
                    "rows grow downwards; the floor's y axis points up the image. Measure "
                    "the points at the height of the marker.")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="calibration file to write (.json, or .toml)")
    p.add_argument("--points", metavar="CSV", help="floor points: CSV with columns x,y "
                   "(floor, m) and u,v (pixel)")
    p.add_argument("--point", action="append", metavar="X,Y,U,V",
                   help="one floor point (m) and its pixel; repeat four or more times "
                        "(write --point=-0.5,0,U,V when a number starts with a minus)")
    p.add_argument("--scale", type=float, metavar="PX_PER_M",
                   help="straight-down camera: pixels per metre")
    p.add_argument("--origin", metavar="U,V", help="straight-down camera: pixel of the "
                   "floor origin")
    p.add_argument("--image-size", metavar="WxH", help="image size in pixels (checked "
                   "against the video when tracking)")
    p.add_argument("--camera-matrix", metavar="FX,FY,CX,CY",
                   help="lens model from an intrinsic calibration (with --distortion)")
    p.add_argument("--distortion", metavar="K1,K2,P1,P2[,K3]",
                   help="lens distortion coefficients (OpenCV's)")
    p.add_argument("--max-error", type=float, default=3.0, metavar="PX",
                   help="refuse the calibration if a point is further than this from the "
                        "fit [px]")
    p.add_argument("--check-image", metavar="IMAGE", help="an image (or video: its first "
                   "frame) from the camera, to draw the floor grid on")
    p.add_argument("--overlay", metavar="PNG", help="where to write that drawing")
    p.add_argument("--grid", type=float, default=0.25, metavar="M",
                   help="grid spacing of the drawing [m]")
    p.set_defaults(func=cmd_calibrate)

    # track
    p = subparsers.add_parser(
        "track", help="track the orange marker in a video (or camera) -> t,x,y,theta CSV",
        description="Find the orange square marker in every frame and write the robot's "
                    "path (t [s], x, y [m], theta [rad, unwrapped]) as an experiment CSV. "
                    "Frames where the marker is lost, hidden or ambiguous are left out and "
                    "reported.", formatter_class=fmt)
    p.add_argument("video", metavar="VIDEO", help="video file (MP4, AVI/MJPG, ...) or a "
                   "camera index (0, 1, ...)")
    p.add_argument("--calibration", metavar="FILE", help="calibration from 'rollerblader "
                   "calibrate' (or 'render')")
    p.add_argument("--scale", type=float, metavar="PX_PER_M",
                   help="straight-down camera: pixels per metre (with --origin)")
    p.add_argument("--origin", metavar="U,V", help="straight-down camera: pixel of the "
                   "floor origin (image rows grow downwards, floor y points up the image)")
    p.add_argument("--out", required=True, metavar="CSV", help="experiment file to write")
    p.add_argument("--preview", metavar="MP4", help="also write the video with the marker "
                   "and heading drawn on it")
    p.add_argument("--plot", metavar="PNG", help="also plot the tracked path and theta(t)")
    p.add_argument("--lost", metavar="CSV", help="also list every left-out frame with its "
                   "reason")
    _add_marker_options(p)
    g = p.add_argument_group("tracking")
    g.add_argument("--initial-heading", type=float, default=0.0, metavar="DEG",
                   help="rough heading at the start [deg]; picks the square's 90-degree "
                        "branch")
    g.add_argument("--max-speed", type=float, default=2.0, metavar="M_PER_S",
                   help="detections implying a faster motion are rejected as jumps")
    g.add_argument("--min-visible", type=float, default=0.97, metavar="F",
                   help="fraction of the marker that must be seen; less is 'occluded'")
    g.add_argument("--max-residual", type=float, default=0.45, metavar="PX",
                   help="largest RMS distance of the marker's edges from a square [px]")
    g.add_argument("--heading-gaps", choices=("strict", "nearest"), default="strict",
                   help="after a gap where the 90-degree branch is uncertain: leave the "
                        "frames out (strict) or take the nearest branch (nearest)")
    g = p.add_argument_group("video")
    g.add_argument("--fps", type=float, metavar="HZ", help="frame rate, if the file's is "
                   "wrong or missing")
    g.add_argument("--timestamps", choices=("frames", "container"), default="frames",
                   help="frame times from the frame rate, or from the file's timestamps")
    g.add_argument("--max-frames", type=int, metavar="N", help="stop after N frames")
    g.add_argument("--duration", type=float, metavar="S", help="camera: stop after S "
                   "seconds (Ctrl-C stops too)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_track)

    # render
    p = subparsers.add_parser(
        "render", help="synthetic overhead video of a trajectory (ground truth for tracking)",
        description="Draw a trajectory (a simulation CSV, or demo:KIND) as an overhead "
                    "video with the orange marker on the robot, with camera effects. Also "
                    "writes the camera's calibration next to the video.",
        formatter_class=fmt)
    p.add_argument("sim", metavar="SIM.csv", help="trajectory CSV (t,x,y,theta[,gamma1,"
                   "d1,gamma2,d2,...]) or demo:undulate|circle|spin|wander")
    p.add_argument("--out", required=True, metavar="MP4", help="video to write (.mp4, "
                   ".mov or .mkv: H.264 in that container; .avi: Motion-JPEG)")
    p.add_argument("--fps", type=float, default=10.0, help="frame rate [1/s]")
    p.add_argument("--size", default="640x480", metavar="WxH", help="image size [px]")
    g = p.add_argument_group("camera")
    g.add_argument("--view-width", type=float, metavar="M", help="floor width seen at the "
                   "image centre [m] (default: fit the whole run)")
    g.add_argument("--centre", metavar="X,Y", help="floor point at the image centre [m] "
                   "(with --view-width)")
    g.add_argument("--tilt", type=float, default=0.0, metavar="DEG",
                   help="camera tilt from straight down [deg] (perspective)")
    g.add_argument("--yaw", type=float, default=0.0, metavar="DEG",
                   help="camera rotation about the vertical [deg]")
    g.add_argument("--distortion", metavar="K1[,K2[,P1,P2[,K3]]]", help="lens distortion")
    g.add_argument("--calibration", metavar="FILE", help="use this camera instead (its "
                   "image size, if it has one, wins over --size)")
    g.add_argument("--calibration-out", metavar="FILE",
                   help="where to write the camera's calibration (default: VIDEO "
                        "name + .calibration.json)")
    g = p.add_argument_group("effects")
    g.add_argument("--noise", type=float, default=4.0, help="sensor noise [grey levels]")
    g.add_argument("--blur", type=float, default=0.7, help="optical blur [px]")
    g.add_argument("--lighting", type=float, default=0.4,
                   help="uneven lighting depth [0-1]")
    g.add_argument("--occlusion-rate", type=float, default=0.0, metavar="PER_S",
                   help="occlusions of the marker per second")
    g.add_argument("--occlusion-duration", type=float, default=0.3, metavar="S",
                   help="mean occlusion length [s]")
    g.add_argument("--exposure", type=float, default=0.0, metavar="S",
                   help="exposure time for motion blur [s]")
    g.add_argument("--seed", type=int, default=0, help="random seed of the effects")
    g.add_argument("--quality", type=int, default=17, metavar="CRF",
                   help="H.264 constant rate factor, 0..51 (0 lossless, 17 visually "
                        "lossless, 23 ffmpeg's usual)")
    g = p.add_argument_group("scene")
    g.add_argument("--place", default="0,0,0", metavar="X,Y,DEG",
                   help="where the trajectory's origin lies on the floor")
    g.add_argument("--pre-roll", type=float, default=0.0, metavar="S",
                   help="seconds at rest before the trajectory starts")
    g.add_argument("--post-roll", type=float, default=0.0, metavar="S",
                   help="seconds at rest after it ends")
    g.add_argument("--marker-side", type=float, default=0.08, metavar="M",
                   help="side of the marker [m]")
    g.add_argument("--floor", type=float, default=112.0, metavar="GREY",
                   help="grey level of the floor [0-255]")
    g.add_argument("--demo-duration", type=float, default=6.0, metavar="S",
                   help="length of a demo: trajectory [s]")
    g.add_argument("--truth", metavar="CSV", help="also write the ground truth per frame")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_render)

    # compare
    p = subparsers.add_parser(
        "compare", help="align an experiment with a simulation and measure the gap",
        description="Estimate the time offset and initial pose that align the tracked run "
                    "with the simulation, then report the final-pose gap, the RMS path "
                    "gap, the heading drift rate and the displacement per cycle of each.",
        formatter_class=fmt)
    p.add_argument("sim", metavar="SIM.csv", help="simulation CSV (t,x,y,theta,...)")
    p.add_argument("exp", metavar="EXP.csv", help="experiment CSV (from 'track', or any "
                   "t,x,y,theta file)")
    p.add_argument("--time-offset", type=float, metavar="S",
                   help="known offset (experiment time + S = simulation time); default: "
                        "estimate it")
    p.add_argument("--max-offset", type=float, metavar="S", help="search the offset within "
                   "+-S seconds")
    p.add_argument("--align", choices=("start", "best", "none"), default="start",
                   help="start: same initial pose; best: best fit over the whole run; none")
    p.add_argument("--align-window", type=float, default=0.5, metavar="S",
                   help="seconds of the start used to fit the initial pose")
    p.add_argument("--period", type=float, metavar="S", help="gait cycle period T "
                   "(default: from the simulation file, else 1 s)")
    p.add_argument("--no-branch", action="store_true",
                   help="keep the experiment's 90-degree heading branch as it is")
    p.add_argument("--angle-unit", choices=("rad", "deg"), help="unit of the experiment's "
                   "theta, if the file does not say")
    p.add_argument("--length-unit", choices=("m", "cm", "mm"), help="unit of the "
                   "experiment's x, y, if the file does not say")
    p.add_argument("--plot", metavar="PNG", help="write the overlay figure (.png, .pdf, "
                   ".svg)")
    p.add_argument("--layout", choices=("auto", "grid", "rows"), default="auto",
                   help="figure layout")
    p.add_argument("--title", help="figure title")
    p.add_argument("--json", metavar="FILE", help="write the numbers as JSON")
    p.add_argument("--aligned", metavar="CSV", help="write the aligned experiment")
    p.set_defaults(func=cmd_compare)
