"""An animation of a simulated run: the robot skating, written as GIF or MP4.

The robot is drawn as in :func:`~rollerblader.analysis.plots.plot_result`: the hexagonal
plate, the legs, the blades (solid black on the ground, hollow grey and dashed while
lifted), the heading arrow, the trail of O and a time stamp. Frames are sampled from the
result by linear interpolation at ``fps / speed`` frames per simulated second.

GIFs are written with Pillow; MP4s with ffmpeg as shipped by the ``imageio-ffmpeg``
package. The file appears atomically (temporary file + :func:`os.replace`), so a failed or
interrupted write leaves nothing behind. Only the object-oriented matplotlib API is used
(no pyplot state), so this works headless.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib as mpl
import numpy as np
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch, Polygon

from .._io import atomic_output
from .._validation import ParameterError, RollerbladerError, finite
from .outline import robot_outline
from .plots import (
    BLADE_COLORS,
    HEADING_COLOR,
    LEG_COLOR,
    PLATE_EDGE,
    PLATE_FACE,
    blade_polygon,
    blade_style,
)

if TYPE_CHECKING:  # pragma: no cover
    from ..simulation.result import SimResult

__all__ = ["ANIMATION_FORMATS", "PROGRESS_THRESHOLD", "animate_result", "frame_times"]

#: Extensions :func:`animate_result` writes.
ANIMATION_FORMATS = (".gif", ".mp4")
#: A progress bar is shown on stderr for animations with more frames than this.
PROGRESS_THRESHOLD = 100


def frame_times(t0: float, t1: float, fps: float, speed: float = 1.0) -> np.ndarray:
    """Simulated instants of the frames [s]: every ``speed / fps`` s from ``t0``, and
    ``t1`` itself as the last frame.

    Parameters
    ----------
    t0, t1 : float
        First and last simulated time [s].
    fps : float
        Frames per second of the animation [1/s].
    speed : float
        Simulated seconds per second of animation (2 plays twice as fast).
    """
    dt = speed / fps
    n = int(math.floor((t1 - t0) / dt + 1e-9)) if t1 > t0 else 0
    times = t0 + dt * np.arange(n + 1)
    if t1 - times[-1] > 1e-9 * max(1.0, abs(t1)):
        times = np.append(times, t1)
    return times


def _interpolate(result: SimResult, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q (m, 7) interpolated linearly at ``times``, and the contacts (m, 2) of the last
    sample at or before each instant."""
    q = np.column_stack([np.interp(times, result.t, result.q[:, j]) for j in range(7)])
    k = np.clip(np.searchsorted(result.t, times, side="right") - 1, 0, len(result.t) - 1)
    return q, np.asarray(result.contacts, dtype=bool)[k]


def _even_figsize(width: float, height: float, dpi: float) -> tuple[float, float]:
    """A figure size [inch] whose pixel dimensions at ``dpi`` are even (libx264 needs it)."""
    w = max(2, 2 * round(width * dpi / 2))
    h = max(2, 2 * round(height * dpi / 2))
    return w / dpi, h / dpi


class _FrameCanvas(FigureCanvasAgg):
    """An Agg canvas whose ``draw_idle`` does nothing: :class:`FuncAnimation` asks for an
    idle redraw after every frame, which the writer's own render makes redundant."""

    def draw_idle(self, *args, **kwargs) -> None:
        pass


def _mp4_writer(fps: float) -> tuple[FFMpegWriter, str]:
    try:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
    except Exception as exc:  # ImportError, or no binary for this platform
        raise RollerbladerError(
            "writing an .mp4 needs ffmpeg from the 'imageio-ffmpeg' package "
            f"(pip install imageio-ffmpeg) ({type(exc).__name__}: {exc}); "
            "or write a .gif instead") from None
    writer = FFMpegWriter(fps=fps, codec="libx264",
                          extra_args=["-pix_fmt", "yuv420p", "-preset", "veryfast"],
                          metadata={"comment": "rollerblader"})
    return writer, exe


def animate_result(result: SimResult, path: str | os.PathLike, *, fps: float = 25,
                   speed: float = 1.0, trail: bool = True, dpi: float = 100,
                   width: float = 6.4, progress: bool | None = None) -> None:
    """Write an animation of the robot moving, as GIF or MP4.

    Parameters
    ----------
    result : SimResult
        What :func:`~rollerblader.simulation.simulate` returned.
    path : str or path-like
        Target file, ``.gif`` (Pillow) or ``.mp4`` (H.264 through imageio-ffmpeg).
    fps : float
        Frames per second of the animation [1/s].
    speed : float
        Simulated seconds per second of animation; frames are taken every
        ``speed / fps`` simulated seconds.
    trail : bool
        Draw the path of O up to the current time.
    dpi : float
        Pixels per inch of the frames; the frame is ``width * dpi`` pixels wide.
    width : float
        Frame width [inch]; the height follows the extent of the motion.
    progress : bool, optional
        Show a tqdm progress bar on stderr; by default when there are more than
        :data:`PROGRESS_THRESHOLD` frames.

    Raises
    ------
    ParameterError
        For an extension other than ``.gif`` / ``.mp4`` or non-positive ``fps``, ``speed``
        or ``dpi`` (nothing is written).
    RollerbladerError
        For an ``.mp4`` when imageio-ffmpeg is not installed.
    """
    ext = Path(path).suffix.lower()
    if ext not in ANIMATION_FORMATS:
        raise ParameterError("animate", path, "a .gif or .mp4 path")
    fps = finite("fps", fps, low=0.0, low_open=True)
    speed = finite("speed", speed, low=0.0, low_open=True)
    dpi = finite("dpi", dpi, low=1.0)
    width = finite("width", width, low=1.0)
    if ext == ".mp4":
        writer, ffmpeg = _mp4_writer(fps)
    else:
        writer, ffmpeg = PillowWriter(fps=fps), None

    times = frame_times(float(result.t[0]), float(result.t[-1]), fps, speed)
    q, contacts = _interpolate(result, times)
    robot = result.robot

    # fixed view: everything the robot covers, with a margin
    pts = [result.q[:, :2]]
    for k in range(0, len(times), max(1, len(times) // 200)):
        o = robot_outline(q[k], robot)
        pts += [o["plate"], o["legs"].reshape(-1, 2), o["blades"].reshape(-1, 2)]
    o = robot_outline(q[-1], robot)
    pts += [o["plate"], o["legs"].reshape(-1, 2)]
    pts = np.vstack(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 0.2)
    margin = 0.06 * float(span.max())
    lo, hi = lo - margin, hi + margin
    extent = hi - lo
    height = float(np.clip(width * 0.86 * extent[1] / extent[0] + 0.6, 2.4, 1.6 * width))
    # a fixed layout (margins in inches), no layout engine: an engine would be re-run for
    # every frame that is saved
    fw, fh = _even_figsize(width, height, dpi)
    fig = Figure(figsize=(fw, fh), dpi=dpi)
    _FrameCanvas(fig)
    fig.subplots_adjust(left=0.75 / fw, right=1 - 0.15 / fw, bottom=0.5 / fh,
                        top=1 - 0.32 / fh)
    ax = fig.add_subplot()
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    g = result.gait
    ax.set_title(f"{g.name} gait (T = {g.period:g} s)"
                 + (f", {speed:g}x speed" if speed != 1.0 else ""), fontsize="medium",
                 loc="left")

    ax.plot(result.q[0, 0], result.q[0, 1], marker="o", markersize=6, markerfacecolor="white",
            markeredgecolor="black", linestyle="none", zorder=2)
    (trail_line,) = ax.plot([], [], color="0.25", linewidth=1.3, zorder=2)
    tracks = [ax.plot([], [], color=BLADE_COLORS[i], linewidth=0.8, alpha=0.5, zorder=1)[0]
              for i in (0, 1)]
    plate = Polygon(np.zeros((6, 2)), closed=True, facecolor=PLATE_FACE,
                    edgecolor=PLATE_EDGE, linewidth=1.3, zorder=3)
    ax.add_patch(plate)
    legs = [ax.plot([], [], color=LEG_COLOR, linewidth=2.0, solid_capstyle="round",
                    zorder=3.1)[0] for _ in (0, 1)]
    blades = [Polygon(np.zeros((4, 2)), closed=True, zorder=3.2) for _ in (0, 1)]
    for bl in blades:
        ax.add_patch(bl)
    heading = FancyArrowPatch((0, 0), (1, 0), arrowstyle="-|>", mutation_scale=11,
                              color=HEADING_COLOR, linewidth=1.5, zorder=3.3, shrinkA=0,
                              shrinkB=0)
    ax.add_patch(heading)
    stamp = ax.text(1.0, 1.012, "", transform=ax.transAxes, ha="right", va="bottom",
                    fontsize="small", family="monospace")

    # the world positions of the blades over the run, for their faint tracks
    world = [np.array([robot_outline(qk, robot)["contacts"][i] for qk in q]) for i in (0, 1)]

    def draw(k: int):
        o = robot_outline(q[k], robot)
        plate.set_xy(o["plate"][:-1])
        for i in (0, 1):
            legs[i].set_data(o["legs"][i][:, 0], o["legs"][i][:, 1])
            blades[i].set_xy(blade_polygon(o, i))
            st = blade_style(bool(contacts[k, i]))
            blades[i].set_facecolor(st["facecolor"])
            blades[i].set_edgecolor(st["edgecolor"])
            blades[i].set_linestyle(st["linestyle"])
            blades[i].set_linewidth(st["linewidth"] + 0.3)
            blades[i].set_fill(st["fill"])
            if trail:
                w = world[i][: k + 1]
                down = contacts[: k + 1, i]
                tracks[i].set_data(np.where(down, w[:, 0], np.nan),
                                   np.where(down, w[:, 1], np.nan))
        heading.set_positions(tuple(o["heading"][0]), tuple(o["heading"][1]))
        if trail:
            trail_line.set_data(q[: k + 1, 0], q[: k + 1, 1])
        state = " ".join(f"{side} {'down' if contacts[k, i] else 'up  '}"
                         for i, side in enumerate(("L", "R")))
        stamp.set_text(f"t = {times[k]:6.2f} s | {state}")
        return []

    anim = FuncAnimation(fig, draw, frames=len(times), init_func=lambda: [],
                         blit=False, repeat=False, cache_frame_data=False)

    show = len(times) > PROGRESS_THRESHOLD if progress is None else bool(progress)
    bar = None
    if show:
        from .._progress import progress_bar

        # already known to be long (PROGRESS_THRESHOLD frames): the bar shows at once
        bar = progress_bar(len(times), f"animate {Path(path).name}", "frame", delay=0.0)

    def on_frame(i: int, n: int) -> None:
        if bar is not None:
            bar.update(1)

    try:
        with atomic_output(path, "animation") as tmp, \
                mpl.rc_context({"animation.ffmpeg_path": ffmpeg} if ffmpeg else {}):
            anim.save(tmp, writer=writer, dpi=dpi, progress_callback=on_frame)
    finally:
        if bar is not None:
            bar.close()
