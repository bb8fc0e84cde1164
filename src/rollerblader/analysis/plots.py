"""Static figures of a simulation and of a gait, in the manner of the paper's Figs. 5, 7, 8.

* :func:`plot_result` -- the overview of a run: the path of O with the robot drawn at
  regular intervals, theta(t), the body velocity xi(t) and the kinetic energy with every
  touchdown marked and annotated with the energy it cost.
* :func:`plot_gait_diagram` -- a gait on its own: the timing diagram of the blades (with
  the PUSH / COAST / RETURN phases when the legs have them) and each blade's path
  relative to the platform over one cycle.

Both build a :class:`matplotlib.figure.Figure` with its own Agg canvas and never touch
pyplot's global state, so they work headless, in scripts, in threads and in notebooks.
Files are written atomically: a temporary file in the target folder, then
:func:`os.replace`, so a failed save leaves nothing behind.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrowPatch, Patch, Polygon

from .._io import atomic_output
from .._validation import ParameterError, finite
from ..model.robot import Robot
from .outline import OutlineStyle, robot_outline

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..gaits.gait import Gait
    from ..simulation.result import SimResult

__all__ = ["FIGURE_FORMATS", "new_figure", "plot_gait_diagram", "plot_result", "save_figure"]

#: File extensions :func:`save_figure` writes, and the matplotlib format of each.
FIGURE_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}

# Colours of the drawing (colour-blind-safe Okabe-Ito hues where it matters).
PLATE_FACE = "#d9e4f0"
PLATE_EDGE = "#2f4b6e"
LEG_COLOR = "#444444"
BLADE_DOWN = "#1a1a1a"
BLADE_UP = "#9a9a9a"
HEADING_COLOR = "#d55e00"
BLADE_COLORS = ("#0072b2", "#e69f00")  # blade 1 (left), blade 2 (right)
TOUCHDOWN_COLOR = "#cc3311"
BLADE_WIDTH = 0.022  # drawn width of a blade across its rolling direction [m]
PATH_CMAP = "viridis"
WIDE_ASPECT = 2.2  # path panels wider than tall by more than this go in a top row
MAX_OUTLINES = 8  # default upper bound on the robots drawn in the path panel (plus one)

# gids by which tests and users find the artists of a figure.
GID_OUTLINE = "robot-outline"
GID_TOUCHDOWN = "touchdown"


# --------------------------------------------------------------------------------------
# saving
# --------------------------------------------------------------------------------------
def _figure_format(path: str | os.PathLike, what: str) -> str:
    ext = Path(path).suffix.lower()
    if ext not in FIGURE_FORMATS:
        raise ParameterError(what, str(path), "a .png, .svg or .pdf path")
    return FIGURE_FORMATS[ext]


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: float = 150,
                what: str = "plot file") -> Path:
    """Write ``fig`` to ``path`` atomically, in the format its extension names.

    The package's one figure writer: the simulation, tracking and hardware figures all
    go through it (``rollerblader.tracking.save_figure`` and
    ``rollerblader.hardware.plots.save_figure`` are this function).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (it gets an Agg canvas if it has none).
    path : str or path-like
        Target file; ``.png``, ``.svg`` or ``.pdf`` (case-insensitive).
    dpi : float
        Resolution of raster output [dots per inch].
    what : str
        Name used in the error raised for an unknown extension.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ParameterError
        For any other extension (nothing is written).
    """
    fmt = _figure_format(path, what)
    path = Path(path)
    if fig.canvas is None or not hasattr(fig.canvas, "print_figure"):
        FigureCanvasAgg(fig)
    with atomic_output(path, what) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=_metadata(fmt))
    return path


def _metadata(fmt: str) -> dict[str, Any] | None:
    if fmt == "png":
        return {"Software": "rollerblader"}
    if fmt in ("svg", "pdf"):
        return {"Creator": "rollerblader"}
    return None


def new_figure(size: tuple[float, float]) -> Figure:
    """A new empty figure with its own Agg canvas and the constrained layout, outside
    pyplot's global state (headless, thread-safe), as every figure of the package is.

    Parameters
    ----------
    size : tuple of 2 floats
        Width and height [inch].

    Returns
    -------
    matplotlib.figure.Figure
        Ready for ``add_subplot`` and :func:`save_figure`.
    """
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


# --------------------------------------------------------------------------------------
# the robot, drawn
# --------------------------------------------------------------------------------------
def blade_polygon(outline: dict, blade: int, width: float = BLADE_WIDTH) -> np.ndarray:
    """The (4, 2) world corners of blade ``blade`` (0 or 1) of a :func:`robot_outline`:
    a rectangle along the blade's rolling direction, ``width`` [m] across it.

    Parameters
    ----------
    outline : dict
        A :func:`~rollerblader.analysis.outline.robot_outline`.
    blade : int
        0 for the left blade, 1 for the right one.
    width : float, optional
        Width across the blade [m] (default 0.022).
    """
    seg = np.asarray(outline["blades"][blade])
    leg = np.asarray(outline["legs"][blade])
    w = leg[1] - leg[0]
    n = float(np.hypot(*w))
    if n < 1e-12:  # degenerate leg: take the normal of the blade itself
        along = seg[1] - seg[0]
        w = np.array([-along[1], along[0]])
        n = float(np.hypot(*w)) or 1.0
    off = 0.5 * width * w / n
    return np.array([seg[0] - off, seg[1] - off, seg[1] + off, seg[0] + off])


def blade_style(down: bool) -> dict[str, Any]:
    """Patch properties of a blade on the ground (solid) or lifted (hollow, grey, dashed).

    Parameters
    ----------
    down : bool
        Whether the blade is on the ground.
    """
    if down:
        return {"facecolor": BLADE_DOWN, "edgecolor": BLADE_DOWN, "linestyle": "-",
                "linewidth": 1.0, "fill": True}
    return {"facecolor": "none", "edgecolor": BLADE_UP, "linestyle": (0, (2, 1.5)),
            "linewidth": 1.0, "fill": False}


def draw_robot(ax: Axes, q: np.ndarray, robot: Robot, contacts: Sequence[bool] = (True, True),
               *, color: Any = PLATE_EDGE, alpha: float = 1.0, zorder: float = 3,
               heading: bool = True, style: OutlineStyle | None = None,
               gid: str | None = GID_OUTLINE) -> list:
    """Draw the robot at configuration ``q`` onto ``ax``: the hexagonal plate, the legs,
    the blades (solid when down, hollow grey and dashed when lifted) and the heading.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes (world coordinates [m]).
    q : array_like (7,)
        Configuration (x, y, theta, gamma1, d1, gamma2, d2) [m, rad].
    robot : Robot
        Supplies the pivot offset b.
    contacts : (bool, bool)
        Whether blade 1 (left) and blade 2 (right) are down.
    color : colour
        Edge colour of the plate (and of the heading arrow unless it is the default).
    alpha : float
        Opacity of the whole drawing.
    zorder : float
        Drawing order of the plate; legs and blades go just above it.
    heading : bool
        Draw the heading arrow along the body x axis.
    style : OutlineStyle, optional
        Plate and blade sizes; the defaults of :class:`OutlineStyle` when omitted.
    gid : str or None
        gid given to the plate patch (one per drawn robot), for finding it again.

    Returns
    -------
    list of matplotlib artists
        The plate, two legs, two blades and the heading arrow (when drawn), in that order.
    """
    out = robot_outline(np.asarray(q, dtype=float), robot, style or OutlineStyle())
    arts: list = []
    plate = Polygon(out["plate"][:-1], closed=True, facecolor=PLATE_FACE, edgecolor=color,
                    linewidth=1.2, alpha=alpha, zorder=zorder)
    plate.set_gid(gid)
    ax.add_patch(plate)
    arts.append(plate)
    for i in (0, 1):
        (leg,) = ax.plot(*out["legs"][i].T, color=LEG_COLOR, linewidth=1.6, alpha=alpha,
                         solid_capstyle="round", zorder=zorder + 0.1)
        arts.append(leg)
    for i in (0, 1):
        blade = Polygon(blade_polygon(out, i), closed=True, alpha=alpha,
                        zorder=zorder + 0.2, **blade_style(bool(contacts[i])))
        ax.add_patch(blade)
        arts.append(blade)
    if heading:
        arrow = FancyArrowPatch(out["heading"][0], out["heading"][1], arrowstyle="-|>",
                                mutation_scale=9, color=HEADING_COLOR, linewidth=1.3,
                                alpha=alpha, zorder=zorder + 0.3, shrinkA=0, shrinkB=0)
        ax.add_patch(arrow)
        arts.append(arrow)
    return arts


def _robot_legend_handles() -> list:
    return [Patch(facecolor=PLATE_FACE, edgecolor=PLATE_EDGE, label="platform"),
            Patch(label="blade down", **blade_style(True)),
            Patch(label="blade lifted", **blade_style(False)),
            Line2D([], [], color=HEADING_COLOR, marker=">", markersize=5, label="heading")]


# --------------------------------------------------------------------------------------
# plot_result
# --------------------------------------------------------------------------------------
def _outline_times(t0: float, t1: float, period: float, every: float | None) -> np.ndarray:
    """Instants at which to draw the robot: every ``every`` s, or by default a few per
    cycle (4, 2 or 1, or one every few cycles, so that at most ``MAX_OUTLINES + 1`` are
    drawn), always including the start and (unless one is drawn close before) the end."""
    duration = max(t1 - t0, 0.0)
    if every is None:
        every = period / 4.0
        for k in (4, 2, 1):
            every = period / k
            if duration / every <= MAX_OUTLINES + 1e-9:
                break
        else:
            every = period * math.ceil(duration / (MAX_OUTLINES * period))
    if duration == 0.0 or every <= 0.0:
        return np.array([t0])
    n = int(math.floor(duration / every + 1e-9))
    times = t0 + every * np.arange(n + 1)
    if t1 - times[-1] > 0.25 * every:
        times = np.append(times, t1)
    return times


def _state_at(result: SimResult, t: float) -> tuple[np.ndarray, tuple[bool, bool]]:
    """q interpolated at t, and the contact state of the last sample at or before t."""
    q = np.array([np.interp(t, result.t, result.q[:, j]) for j in range(7)])
    k = int(np.clip(np.searchsorted(result.t, t, side="right") - 1, 0, len(result.t) - 1))
    c = result.contacts[k]
    return q, (bool(c[0]), bool(c[1]))


def _all_outline_points(result: SimResult, times: np.ndarray) -> np.ndarray:
    pts = [result.q[:, :2]]
    for t in times:
        q, _ = _state_at(result, float(t))
        o = robot_outline(q, result.robot)
        pts += [o["plate"], o["legs"].reshape(-1, 2), o["blades"].reshape(-1, 2)]
    return np.vstack(pts)


def _plot_path(ax: Axes, result: SimResult, times: np.ndarray, bounds: np.ndarray,
               fig: Figure, wide: bool) -> int:
    """Panel (a); returns the number of robot outlines drawn."""
    t, q = result.t, result.q
    norm = Normalize(float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1.0)
    cm = mpl.colormaps[PATH_CMAP]
    # tracks of the blade contact points, faint, solid while down
    for i in (0, 1):
        bx, by = _blade_world(result, i)
        down = result.contacts[:, i]
        ax.plot(np.where(down, bx, np.nan), np.where(down, by, np.nan), color=BLADE_COLORS[i],
                linewidth=0.8, alpha=0.45, zorder=1,
                label=f"blade {i + 1} track ({'left' if i == 0 else 'right'})")
    # the path of O; the robots drawn along it are coloured by time
    ax.plot(q[:, 0], q[:, 1], color="0.25", linewidth=1.4, zorder=2, label="path of O")
    n = 0
    for tk in times:
        qk, ck = _state_at(result, float(tk))
        draw_robot(ax, qk, result.robot, ck, color=cm(0.9 * norm(tk)), alpha=0.9,
                   zorder=3 + 0.01 * n)
        n += 1
    ax.plot(q[0, 0], q[0, 1], marker="o", markersize=7, markerfacecolor="white",
            markeredgecolor="black", linestyle="none", zorder=10, label="start")
    ax.plot(q[-1, 0], q[-1, 1], marker="s", markersize=7, color="black", linestyle="none",
            zorder=10, label="end")
    ax.update_datalim(bounds)
    ax.margins(0.04)
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"(a) path of O, robot every {_fmt_s(_spacing(times))}", loc="left",
                 fontsize="medium")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    sm = mpl.cm.ScalarMappable(norm=norm, cmap=mpl.colors.ListedColormap(
        cm(np.linspace(0.0, 0.9, 256))))
    handles, _labels = ax.get_legend_handles_labels()
    handles = handles + _robot_legend_handles()
    if wide:
        cb = fig.colorbar(sm, ax=ax, location="right", shrink=0.9, aspect=15, pad=0.01)
        ax.legend(handles=handles, loc="lower right", bbox_to_anchor=(1.0, 1.01),
                  fontsize="x-small", framealpha=0.85, ncols=5, borderaxespad=0.0)
    else:
        cb = fig.colorbar(sm, ax=ax, location="bottom", shrink=0.6, aspect=40, pad=0.02)
        ax.legend(handles=handles, loc="best", fontsize="x-small", framealpha=0.85, ncols=2)
    cb.set_label("time of the drawn robot [s]")
    return n


def _spacing(times: np.ndarray) -> float:
    return float(times[1] - times[0]) if len(times) > 1 else 0.0


def _fmt_s(v: float) -> str:
    return f"{v:.3g} s"


def _blade_world(result: SimResult, i: int) -> tuple[np.ndarray, np.ndarray]:
    """World position of blade ``i``'s contact point over the run [m]."""
    x, y, th = result.q[:, 0], result.q[:, 1], result.q[:, 2]
    b = result.robot.b
    if i == 0:
        g, d = result.q[:, 3], result.q[:, 4]
        px, py = x - b * np.sin(th), y + b * np.cos(th)
        return px - d * np.sin(th + g), py + d * np.cos(th + g)
    g, d = result.q[:, 5], result.q[:, 6]
    px, py = x + b * np.sin(th), y - b * np.cos(th)
    return px + d * np.sin(th + g), py - d * np.cos(th + g)


def _shade_lifts(ax: Axes, result: SimResult) -> None:
    """Light bands over the intervals in which a blade is lifted."""
    t = result.t
    for i in (0, 1):
        up = ~result.contacts[:, i].astype(bool)
        if not up.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate([[0], up.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            ta, tb = t[a], t[min(b, len(t) - 1)]
            ax.axvspan(ta, tb, color=BLADE_COLORS[i], alpha=0.08, linewidth=0, zorder=0)


def _mark_slips(ax: Axes, result: SimResult) -> None:
    """With friction (docs/slip.md): each blade's slip intervals as a bar in its colour
    along the bottom of the axes (gid ``"slip"``), at the exact event times."""
    intervals = getattr(result, "slip_intervals", None)
    if intervals is None:
        return
    for i in (0, 1):
        for k, (ta, tb) in enumerate(intervals(i)):
            ax.axvspan(ta, max(tb, ta + 1e-6 * float(result.gait.period)),
                       ymin=0.02 + 0.05 * i, ymax=0.06 + 0.05 * i, color=BLADE_COLORS[i],
                       alpha=0.8, linewidth=0, gid="slip",
                       label=f"blade {i + 1} slips" if k == 0 else None)


def _cycle_lines(ax: Axes, result: SimResult) -> None:
    T = float(result.gait.period)
    t0, t1 = float(result.t[0]), float(result.t[-1])
    k = math.ceil(t0 / T + 1e-9)
    while k * T < t1 - 1e-9:
        ax.axvline(k * T, color="0.6", linewidth=0.6, linestyle=":", zorder=0)
        k += 1


def _plot_theta(ax: Axes, result: SimResult) -> None:
    ax.plot(result.t, result.q[:, 2], color="#332288", linewidth=1.4)
    _min_span(ax, 0.1)
    ax.set_ylabel(r"$\theta$ [rad]")
    ax.set_title(r"(b) heading $\theta(t)$", loc="left", fontsize="medium")


def _plot_velocity(ax: Axes, result: SimResult, ncols: int = 3) -> Axes:
    xi = np.asarray(result.body_velocity)
    l1 = ax.plot(result.t, xi[:, 0], color="#0072b2", linewidth=1.4, label=r"$\xi_x$ [m/s]")
    l2 = ax.plot(result.t, xi[:, 1], color="#009e73", linewidth=1.4, label=r"$\xi_y$ [m/s]")
    ax.set_ylabel("linear [m/s]")
    ax2 = ax.twinx()
    ax2.set_label("velocity-angular")
    l3 = ax2.plot(result.t, xi[:, 2], color="#cc79a7", linewidth=1.2, linestyle="--",
                  label=r"$\xi_\theta$ [rad/s]")
    ax2.set_ylabel("angular [rad/s]", color="#a0507f")
    ax2.tick_params(axis="y", colors="#a0507f")
    lines = l1 + l2 + l3
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize="x-small",
              ncols=ncols, framealpha=0.85)
    ax.set_title(r"(c) body velocity at O, $\xi = (\xi_x, \xi_y, \xi_\theta)$", loc="left",
                 fontsize="medium")
    _min_span(ax, max(0.02, 0.05 * float(np.nanmax(np.abs(xi[:, :2])))))
    _min_span(ax2, max(0.02, 0.05 * float(np.nanmax(np.abs(xi[:, 2])))))
    top = 0.3 if ncols >= 3 else 0.6
    _pad_ylim(ax, top=top)
    _pad_ylim(ax2, top=top)
    return ax2


def _min_span(ax: Axes, span: float) -> None:
    """Widen the y range to at least ``span`` about its centre, so that rounding noise
    (a signal that is zero up to 1e-16) is drawn flat instead of magnified."""
    lo, hi = ax.get_ylim()
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return
    if hi - lo < span:
        c = 0.5 * (lo + hi)
        if abs(c) < 0.5 * span:
            c = 0.0
        ax.set_ylim(c - 0.5 * span, c + 0.5 * span)


def _pad_ylim(ax: Axes, top: float = 0.0, bottom: float = 0.0) -> None:
    lo, hi = ax.get_ylim()
    span = (hi - lo) or 1.0
    ax.set_ylim(lo - bottom * span, hi + top * span)


def _plot_energy(ax: Axes, result: SimResult, ncols: int = 3) -> int:
    """Panel (d); returns the number of touchdowns marked."""
    ax.plot(result.t, result.energy, color="black", linewidth=1.4, label="kinetic energy")
    touch = [e for e in result.events if e.kind == "touchdown"]
    annotate = len(touch) <= 12
    for k, e in enumerate(touch):
        ax.axvline(e.t, color=TOUCHDOWN_COLOR, linewidth=0.8, linestyle="--", alpha=0.6,
                   zorder=1)
        ax.plot([e.t, e.t], [e.energy_before, e.energy_after], color=TOUCHDOWN_COLOR,
                linewidth=2.0, zorder=4)
        (m,) = ax.plot(e.t, e.energy_after, marker="v", color=TOUCHDOWN_COLOR,
                       markersize=6, linestyle="none", zorder=5,
                       label="touchdown" if k == 0 else "_nolegend_")
        m.set_gid(GID_TOUCHDOWN)
        if annotate:
            lost = e.energy_before - e.energy_after
            blade = "" if e.blade is None else f"blade {e.blade + 1}: "
            ax.annotate(f"{blade}{'-' if lost >= 0 else '+'}{abs(lost):.3g} J",
                        (e.t, e.energy_after), xytext=(5, -11 - 9 * (k % 2)),
                        textcoords="offset points", fontsize="x-small",
                        color=TOUCHDOWN_COLOR)
    st = result.events[0] if result.events and result.events[0].kind == "start" else None
    scale = float(np.nanmax(np.abs(result.energy))) if len(result.energy) else 0.0
    if st is not None and abs(st.energy_after - st.energy_before) > 1e-9 * max(scale, 1e-12):
        ax.plot(st.t, st.energy_after, marker="o", markerfacecolor="white",
                markeredgecolor="black", linestyle="none", zorder=5,
                label=f"impulsive start ({st.energy_before:.3g} -> {st.energy_after:.3g} J)")
    ax.set_ylabel("energy [J]")
    ax.set_xlabel("t [s]")
    total = sum(e.energy_before - e.energy_after for e in touch)
    extra = f", {len(touch)} touchdown(s), {total:.3g} J lost" if touch else ""
    ax.set_title(f"(d) kinetic energy{extra}", loc="left", fontsize="medium")
    _pad_ylim(ax, top=0.25 if ncols >= 3 else 0.5, bottom=0.15 if touch else 0.05)
    ax.legend(loc="upper right", fontsize="x-small", framealpha=0.85, ncols=ncols)
    return len(touch)


def plot_result(result: SimResult, path: str | os.PathLike | None = None, *,
                robot_every: float | None = None, title: str | None = None,
                dpi: float = 150, figsize: tuple[float, float] | None = None) -> Figure:
    """The overview figure of a run (cf. the paper's Figs. 7 and 8).

    Panels: (a) the path of O in the plane, with the robot (plate, legs, blades -- solid
    when down, hollow grey when lifted -- and heading) drawn at regular intervals and the
    start and end marked; (b) theta(t); (c) the body velocity xi_x, xi_y [m/s] (left axis)
    and xi_theta [rad/s] (right axis); (d) the kinetic energy, each touchdown marked and
    annotated with the energy it cost. Intervals in which a blade is lifted are shaded in
    (b)-(d), and cycle boundaries are dotted; in a run with friction each blade's slip
    intervals are bars along the bottom of (b)-(d) (gid ``"slip"``).

    Parameters
    ----------
    result : SimResult
        What :func:`~rollerblader.simulation.simulate` returned.
    path : str or path-like, optional
        Where to save the figure (``.png``, ``.svg`` or ``.pdf``), atomically.
    robot_every : float, optional
        Time between drawn robots [s]; by default a few per cycle (a quarter, half or a
        whole cycle apart), at most about a dozen in all.
    title : str, optional
        Figure title; by default the gait, formulation and duration.
    dpi : float
        Resolution of a saved PNG [dots per inch].
    figsize : (float, float), optional
        Figure size [inch]; by default 13 in wide and as tall as the layout needs.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (with an Agg canvas). A path much wider than tall (a robot skating
        straight ahead) goes in a full-width top row with the time plots side by side
        below it; otherwise the path fills the left column. Its axes have labels ``"path"``, ``"theta"``,
        ``"velocity"`` (twin ``"velocity-angular"``) and ``"energy"``; each drawn robot's
        plate has gid ``"robot-outline"`` and each touchdown marker gid ``"touchdown"``.

    Raises
    ------
    ParameterError
        For an unknown file extension or a non-positive ``robot_every``.
    """
    if path is not None:
        _figure_format(path, "plot")
    if robot_every is not None:
        robot_every = finite("robot_every", robot_every, low=0.0, low_open=True)
    t0, t1 = float(result.t[0]), float(result.t[-1])
    times = _outline_times(t0, t1, float(result.gait.period), robot_every)
    bounds = _all_outline_points(result, times)
    extent = np.nanmax(bounds, axis=0) - np.nanmin(bounds, axis=0)
    aspect = float(extent[0] / max(extent[1], 1e-9))
    wide = aspect > WIDE_ASPECT
    if wide:
        path_h = min(5.0, 10.0 / aspect + 1.2)
        fig = new_figure(figsize or (13.0, path_h + 3.8))
        gs = fig.add_gridspec(2, 3, height_ratios=(path_h, 3.4))
        ax_path = fig.add_subplot(gs[0, :], label="path")
        ax_th = fig.add_subplot(gs[1, 0], label="theta")
        ax_v = fig.add_subplot(gs[1, 1], sharex=ax_th, label="velocity")
        ax_e = fig.add_subplot(gs[1, 2], sharex=ax_th, label="energy")
    else:
        fig = new_figure(figsize or (13.0, 7.5))
        gs = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.15))
        ax_path = fig.add_subplot(gs[:, 0], label="path")
        ax_th = fig.add_subplot(gs[0, 1], label="theta")
        ax_v = fig.add_subplot(gs[1, 1], sharex=ax_th, label="velocity")
        ax_e = fig.add_subplot(gs[2, 1], sharex=ax_th, label="energy")

    _plot_path(ax_path, result, times, bounds, fig, wide)
    _plot_theta(ax_th, result)
    _plot_velocity(ax_v, result, 1 if wide else 3)
    _plot_energy(ax_e, result, 1 if wide else 3)
    for ax in (ax_th, ax_v, ax_e):
        _shade_lifts(ax, result)
        _cycle_lines(ax, result)
        _mark_slips(ax, result)
        ax.grid(True, linewidth=0.4, alpha=0.5)
        ax.set_xlim(float(result.t[0]), float(result.t[-1]))
    if wide:
        for ax in (ax_th, ax_v):
            ax.set_xlabel("t [s]")
    else:
        for ax in (ax_th, ax_v):
            ax.tick_params(labelbottom=False)
    lifted = [i for i in (0, 1) if not np.all(result.contacts[:, i])]
    if lifted:
        ax_th.legend(handles=[Patch(facecolor=BLADE_COLORS[i], alpha=0.25,
                                    label=f"blade {i + 1} lifted") for i in lifted],
                     loc="upper right", fontsize="x-small", framealpha=0.85, ncols=2)
    if title is None:
        g = result.gait
        title = (f"{g.name} gait: {result.cycles:g} cycle(s) of T = {g.period:g} s, "
                 f"{result.formulation} formulation")
    fig.suptitle(title, fontsize="large")
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig


# --------------------------------------------------------------------------------------
# plot_gait_diagram
# --------------------------------------------------------------------------------------
PHASE_COLORS = {"PUSH": "#0072b2", "COAST": "#56b4e9", "RETURN": "white"}


def _phase_name(kind: Any) -> str:
    name = getattr(kind, "name", None)
    if name is None:
        name = getattr(kind, "value", kind)
    return str(name).upper()


def _leg_phases(leg: Any) -> list[tuple[str, float, float]] | None:
    """(kind, start, duration) of each phase as cycle fractions, start in [0, 1); None
    when the leg does not describe phases."""
    phases = getattr(leg, "phases", None)
    if not phases:
        return None
    try:
        start = float(getattr(leg, "offset", 0.0) or 0.0)
        out = []
        for ph in phases:
            dur = float(ph.duration)
            out.append((_phase_name(ph.kind), start % 1.0, dur))
            start += dur
        return out
    except (AttributeError, TypeError, ValueError):
        return None


def _down_intervals(gait: Gait, blade: int, t0: float, t1: float) -> list[tuple[float, float]]:
    """Intervals of [t0, t1] in which blade ``blade`` is down [s]."""
    sched = getattr(gait, "schedule", None)
    if sched is not None:
        down = bool(gait.contacts(t0)[blade])
        cuts = [e.t for e in gait.contact_events(t0, t1) if e.blade == blade and e.t < t1]
    else:  # sample finely
        ts = np.linspace(t0, t1, 4001)
        st = np.array([gait.contacts(float(t))[blade] for t in ts])
        down = bool(st[0])
        cuts = [float(ts[k + 1]) for k in np.flatnonzero(np.diff(st.astype(int)))]
    out, start = [], t0
    for c in cuts:
        if down and c > start:
            out.append((start, c))
        down = not down
        start = c
    if down and t1 > start:
        out.append((start, t1))
    return out


def _plot_timing(ax: Axes, gait: Gait, cycles: float) -> None:
    T = float(gait.period)
    t1 = cycles * T
    legs = (gait.left, gait.right)
    duties = gait.duty_factors
    yticks, ylabels = [], []
    any_phase = False
    used_kinds: list[str] = []
    for i, leg in enumerate(legs):
        y = 1 - i  # leg 1 on top
        yticks.append(y)
        side = "left" if i == 0 else "right"
        ylabels.append(f"leg {i + 1} ({side})\nduty {duties[i]:.2f}")
        h = 0.6
        ax.broken_barh([(0.0, t1)], (y - h / 2, h), facecolors="none",
                       edgecolors=BLADE_UP, linewidth=0.8, linestyle=(0, (2, 1.5)), zorder=1)
        phases = _leg_phases(leg)
        if phases is not None:
            any_phase = True
            for k in range(-1, math.ceil(cycles) + 1):
                for kind, s, dur in phases:
                    a = (k + s) * T
                    b = a + dur * T
                    lo, hi = max(a, 0.0), min(b, t1)
                    if hi - lo <= 1e-12 * T:
                        continue
                    fc = PHASE_COLORS.get(kind, "#bbbbbb")
                    if kind not in used_kinds:
                        used_kinds.append(kind)
                    ax.broken_barh([(lo, hi - lo)], (y - h / 2, h), facecolors=fc,
                                   edgecolors="0.3", linewidth=0.6, zorder=2,
                                   hatch="///" if kind == "RETURN" else None)
                    if hi - lo >= 0.09 * T * max(1.0, cycles / 2):
                        ax.text(0.5 * (lo + hi), y, kind, ha="center", va="center",
                                fontsize="x-small", zorder=3,
                                color="white" if kind == "PUSH" else "black",
                                bbox={"boxstyle": "round,pad=0.1", "fc": "white",
                                      "ec": "none", "alpha": 0.7}
                                if kind == "RETURN" else None)
        for a, b in _down_intervals(gait, i, 0.0, t1):
            if phases is None:
                ax.broken_barh([(a, b - a)], (y - h / 2, h), facecolors=BLADE_COLORS[i],
                               edgecolors="0.2", linewidth=0.6, zorder=2)
                if b - a >= 0.09 * T:
                    ax.text(0.5 * (a + b), y, "down", ha="center", va="center",
                            fontsize="x-small", color="white", zorder=3)
            else:  # the contact schedule, as a thin strip under the phases
                ax.broken_barh([(a, b - a)], (y - h / 2 - 0.09, 0.06),
                               facecolors=BLADE_DOWN, zorder=2)
    for k in range(0, math.floor(cycles + 1e-9) + 1):
        ax.axvline(k * T, color="0.5", linewidth=0.7, linestyle=":", zorder=0)
    ax.set_yticks(yticks, ylabels)
    ax.set_ylim(-0.7, 1.7)
    ax.set_xlim(0.0, t1)
    ax.set_xlabel(f"t [s]  (cycle period T = {T:g} s)")
    ax.set_title("(a) timing diagram: when each blade is down", loc="left",
                 fontsize="medium")
    secax = ax.secondary_xaxis("top", functions=(lambda t: t / T, lambda c: c * T))
    secax.set_xlabel("cycle fraction t / T", fontsize="small")
    if any_phase:
        handles = [Patch(facecolor=PHASE_COLORS.get(k, "#bbbbbb"), edgecolor="0.3",
                         hatch="///" if k == "RETURN" else None, label=k.lower())
                   for k in used_kinds]
        handles.append(Patch(facecolor=BLADE_DOWN, label="blade down (schedule)"))
    else:
        handles = [Patch(facecolor=BLADE_COLORS[0], edgecolor="0.2", label="blade 1 down"),
                   Patch(facecolor=BLADE_COLORS[1], edgecolor="0.2", label="blade 2 down"),
                   Patch(facecolor="none", edgecolor=BLADE_UP, linestyle=(0, (2, 1.5)),
                         label="blade lifted")]
    ax.legend(handles=handles, loc="upper center", ncols=len(handles), fontsize="x-small",
              framealpha=0.9, bbox_to_anchor=(0.5, 1.0))


def _blade_body_paths(gait: Gait, robot: Robot, n: int = 721):
    """Blade contact points in the body frame over one cycle: (t (n,), p1 (n, 2),
    p2 (n, 2), down (n, 2))."""
    T = float(gait.period)
    t = np.linspace(0.0, T, n)
    r = np.asarray(gait.shape(t).r)
    g1, d1, g2, d2 = r[:, 0], r[:, 1], r[:, 2], r[:, 3]
    b = robot.b
    p1 = np.column_stack([-d1 * np.sin(g1), b + d1 * np.cos(g1)])
    p2 = np.column_stack([d2 * np.sin(g2), -b - d2 * np.cos(g2)])
    down = np.array([gait.contacts(float(min(tk, T * (1 - 1e-12)))) for tk in t], dtype=bool)
    return t, p1, p2, down


def _split_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index ranges (stop inclusive of the joining sample) of True runs."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [(int(a), int(min(b, len(mask) - 1))) for a, b in zip(edges[::2], edges[1::2],
                                                                    strict=True)]


def _plot_blade_paths(ax: Axes, gait: Gait, robot: Robot) -> None:
    t, p1, p2, down = _blade_body_paths(gait, robot)
    r0 = np.asarray(gait.shape(0.0).r)
    q0 = np.concatenate([[0.0, 0.0, 0.0], r0])
    # the platform and the legs at t = 0 (dashed, as in the paper's Fig. 5(b))
    out = robot_outline(q0, robot)
    ax.add_patch(Polygon(out["plate"][:-1], closed=True, facecolor=PLATE_FACE,
                         edgecolor=PLATE_EDGE, linewidth=1.2, zorder=1))
    for i in (0, 1):
        ax.plot(*out["legs"][i].T, color=LEG_COLOR, linewidth=1.0, linestyle=":", zorder=2)
        ax.plot(*out["legs"][i][0], marker="o", markersize=4, color=LEG_COLOR, zorder=3)
    ax.add_patch(FancyArrowPatch(out["heading"][0], out["heading"][1], arrowstyle="-|>",
                                 mutation_scale=10, color=HEADING_COLOR, linewidth=1.3,
                                 zorder=3, shrinkA=0, shrinkB=0))
    ax.annotate("body x", out["heading"][1], xytext=(3, 3), textcoords="offset points",
                color=HEADING_COLOR, fontsize="x-small")
    ax.plot(0, 0, marker="+", color="black", markersize=6, zorder=3)
    for i, p in enumerate((p1, p2)):
        col = BLADE_COLORS[i]
        dn = down[:, i]
        for a, b in _split_runs(dn):
            ax.plot(p[a:b + 1, 0], p[a:b + 1, 1], color=col, linewidth=3.0, zorder=4,
                    solid_capstyle="round")
        for a, b in _split_runs(~dn):
            lo = max(a - 1, 0)
            ax.plot(p[lo:b + 1, 0], p[lo:b + 1, 1], color=col, linewidth=1.3,
                    linestyle=(0, (3, 2)), zorder=5)
            if dn.any():  # drawn over a down stretch it would vanish: add a grey core
                ax.plot(p[lo:b + 1, 0], p[lo:b + 1, 1], color="white", linewidth=0.6,
                        linestyle=(3, (3, 2)), zorder=5)
        ax.plot(*p[0], marker="o", markersize=6, markerfacecolor="white", markeredgecolor=col,
                zorder=6)
        # direction of travel along the path
        k = len(t) // 8
        ax.annotate("", p[k + 4], xytext=p[k], zorder=6,
                    arrowprops={"arrowstyle": "-|>", "color": col, "lw": 1.2,
                                "mutation_scale": 11})
    pts = np.vstack([p1, p2, out["plate"], out["legs"].reshape(-1, 2)])
    ax.update_datalim(pts)
    ax.margins(0.05)
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("body x [m] (forward)")
    ax.set_ylabel("body y [m] (left)")
    ax.set_title("(b) blade paths relative to the body, one cycle", loc="left",
                 fontsize="medium")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    handles = [Line2D([], [], color=BLADE_COLORS[0], linewidth=2.2, label="blade 1 (left)"),
               Line2D([], [], color=BLADE_COLORS[1], linewidth=2.2, label="blade 2 (right)"),
               Line2D([], [], color="0.3", linewidth=3.0, label="blade down"),
               Line2D([], [], color="0.3", linewidth=1.3, linestyle=(0, (3, 2)),
                      label="blade lifted"),
               Line2D([], [], color="0.3", marker="o", markerfacecolor="white",
                      linestyle="none", label="blade at t = 0"),
               Line2D([], [], color=LEG_COLOR, linestyle=":", label="legs at t = 0"),
               Patch(facecolor=PLATE_FACE, edgecolor=PLATE_EDGE, label="platform")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
              fontsize="x-small", framealpha=0.9, ncols=1, borderaxespad=0.0)


def plot_gait_diagram(result_or_gait: SimResult | Gait, path: str | os.PathLike | None = None,
                      *, cycles: float = 2.0, robot: Robot | None = None,
                      title: str | None = None, dpi: float = 150,
                      figsize: tuple[float, float] = (12.0, 5.2)) -> Figure:
    """A gait's timing diagram and blade paths (cf. the paper's Fig. 5(a)-(b)).

    Panels: (a) for each leg, bars over ``cycles`` cycles showing when its blade is down
    (coloured by PUSH / COAST / RETURN phase when the leg has ``phases``); (b) each blade's
    contact point relative to the body over one cycle, solid while down and dashed while
    lifted, over the platform and the legs at t = 0.

    Parameters
    ----------
    result_or_gait : SimResult or Gait
        A simulation result (its gait and robot are used) or a gait.
    path : str or path-like, optional
        Where to save the figure (``.png``, ``.svg`` or ``.pdf``), atomically.
    cycles : float
        Number of cycles in the timing diagram (> 0).
    robot : Robot, optional
        The robot for panel (b) when a gait is given; default ``Robot()`` (a result's own
        robot otherwise).
    title : str, optional
        Figure title; by default the gait's name and description.
    dpi : float
        Resolution of a saved PNG [dots per inch].
    figsize : (float, float)
        Figure size [inch].

    Returns
    -------
    matplotlib.figure.Figure
        The figure; its axes have labels ``"timing"`` and ``"blade-paths"``.
    """
    if path is not None:
        _figure_format(path, "plot")
    cycles = finite("cycles", cycles, low=0.0, low_open=True)
    if hasattr(result_or_gait, "gait") and hasattr(result_or_gait, "robot"):
        gait = result_or_gait.gait
        rob = robot or result_or_gait.robot
    else:
        gait = result_or_gait
        rob = robot or Robot()
    fig = new_figure(figsize)
    gs = fig.add_gridspec(1, 2, width_ratios=(1.35, 1.0))
    ax_t = fig.add_subplot(gs[0, 0], label="timing")
    ax_b = fig.add_subplot(gs[0, 1], label="blade-paths")
    _plot_timing(ax_t, gait, cycles)
    _plot_blade_paths(ax_b, gait, rob)
    if title is None:
        title = f"gait {gait.name}" + (f": {gait.description}" if gait.description else "")
    fig.suptitle(title, fontsize="large")
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig
