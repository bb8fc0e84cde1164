"""Figures in the manner of the paper's Figs. 5(c)-(d), 6 and 8: the simulated and the
experimental path side by side and overlaid, and the heading theta(t) of both.

All functions return a Matplotlib figure (drawn with the Agg backend, no display needed);
:func:`~rollerblader.analysis.plots.save_figure` (also importable from here) writes it
atomically (PNG, PDF or SVG by the file name).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError
from ..analysis.plots import save_figure  # noqa: F401 - the package's one figure writer
from .compare import Comparison
from .experiment import Experiment

SIM_STYLE = {"color": "tab:blue", "lw": 1.6}
EXP_STYLE = {"color": "tab:orange", "lw": 1.4}


def _figure(figsize: tuple[float, float]) -> Any:
    from matplotlib.figure import Figure
    return Figure(figsize=figsize, layout="constrained")


def _ticks(ax: Any, run: Experiment, times: np.ndarray, length: float, style: dict) -> None:
    """Short heading arrows at the given times."""
    P = run.at(times)
    ok = np.all(np.isfinite(P), axis=1)
    for x, y, th in P[ok]:
        ax.annotate("", xy=(x + length * math.cos(th), y + length * math.sin(th)),
                    xytext=(x, y),
                    arrowprops={"arrowstyle": "-|>", "color": style["color"], "lw": 0.9,
                                "shrinkA": 0, "shrinkB": 0, "mutation_scale": 7})


def _outline_polylines(run: Experiment, times: np.ndarray, robot: Any) -> list[np.ndarray]:
    """The robot's plate, legs and blades at the given times, if the run has shape columns."""
    need = ("gamma1", "d1", "gamma2", "d2")
    if not all(k in run.extra for k in need):
        return []
    from ..analysis.outline import robot_outline
    from ..model.robot import Robot
    robot = robot or Robot()
    lines = []
    for t in times:
        q = [float(np.interp(t, run.t, v)) for v in (run.x, run.y, run.theta)]
        q += [float(np.interp(t, run.t, run.extra[k])) for k in need]
        o = robot_outline(np.array(q), robot)
        lines.append(o["plate"])
        lines.extend(list(o["legs"]) + list(o["blades"]))
    return lines


def _path_axes(ax: Any, title: str) -> None:
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)


def _limits(*runs: Experiment, extra: list[np.ndarray] = (), pad: float = 0.08
            ) -> tuple[tuple[float, float], tuple[float, float]]:
    pts = [np.column_stack([r.x, r.y]) for r in runs] + list(extra)
    allp = np.vstack(pts)
    lo = allp.min(axis=0) - pad
    hi = allp.max(axis=0) + pad
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))


def comparison_figure(cmp: Comparison, *, title: str | None = None, robot: Any = None,
                      layout: str = "auto") -> Any:
    """Simulated vs experimental run.

    Parameters
    ----------
    cmp : Comparison
        From :func:`~.compare.compare` (holds both runs, aligned).
    title : str, optional
        Figure title.
    robot : Robot, optional
        For drawing the robot along the simulated path (if it has shape columns).
    layout : {"auto", "grid", "rows"}
        ``grid``: 2 x 2 panels (simulated path, experimental path, overlay, theta(t));
        ``rows``: the four panels one above the other (for long, straight paths);
        ``auto`` picks by the paths' aspect ratio.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if cmp.sim is None or cmp.aligned is None:
        raise RollerbladerError("comparison_figure: the comparison holds no runs to draw")
    if layout not in ("auto", "grid", "rows"):
        raise ParameterError("layout", layout, "'auto', 'grid' or 'rows'")
    sim, exp = cmp.sim, cmp.aligned
    t0, t1 = cmp.overlap
    sim_c = sim.select((sim.t >= t0 - 1e-9) & (sim.t <= t1 + 1e-9))
    exp_c = exp.select((exp.t >= t0 - 1e-9) & (exp.t <= t1 + 1e-9))
    cycles = np.arange(t0, t1 + 1e-9, cmp.period)
    shown = cycles[:: max(1, int(math.ceil(len(cycles) / 4)))]
    outlines = _outline_polylines(sim_c, shown, robot)
    xl, yl = _limits(sim_c, exp_c, extra=outlines)
    aspect = (xl[1] - xl[0]) / (yl[1] - yl[0])
    if layout == "auto":
        layout = "rows" if aspect > 2.2 else "grid"
    if layout == "grid":
        fig = _figure((10.5, 8.6))
        axs = np.asarray(fig.subplots(2, 2)).ravel()
    else:
        h_path = max(1.4, min(4.0, 9.5 / aspect))
        fig = _figure((10.0, 3 * h_path + 3.4 + (0.4 if title else 0.0)))
        axs = np.asarray(fig.subplots(4, 1, height_ratios=[h_path] * 3 + [3.0]))
    span = max(xl[1] - xl[0], yl[1] - yl[0])
    arrow = 0.05 * span
    # (a) simulated, with the robot drawn at a few cycle starts
    ax = axs[0]
    for line in outlines:
        ax.plot(line[:, 0], line[:, 1], color="0.6", lw=0.6)
    ax.plot(sim_c.x, sim_c.y, **SIM_STYLE)
    _ticks(ax, sim_c, cycles, arrow, SIM_STYLE)
    ax.plot(sim_c.x[0], sim_c.y[0], "o", color=SIM_STYLE["color"], ms=4)
    _path_axes(ax, "(a) simulation" + (" (robot drawn every few cycles)" if outlines else ""))
    # (b) experiment, same scale
    ax = axs[1]
    ax.plot(exp_c.x, exp_c.y, color=EXP_STYLE["color"], lw=0.6, alpha=0.6)
    ax.plot(exp_c.x, exp_c.y, ".", color=EXP_STYLE["color"], ms=2.5)
    _ticks(ax, exp_c, cycles, arrow, EXP_STYLE)
    ax.plot(exp_c.x[0], exp_c.y[0], "o", color=EXP_STYLE["color"], ms=4)
    _path_axes(ax, "(b) experiment (tracked, aligned to the simulation's start)"
               if cmp.align == "start" else "(b) experiment (tracked, aligned)")
    # (c) overlay with the final gap
    ax = axs[2]
    ax.plot(sim_c.x, sim_c.y, label="simulation", **SIM_STYLE)
    ax.plot(exp_c.x, exp_c.y, label="experiment", **EXP_STYLE)
    ps = sim.at([exp_c.t[-1]])[0]
    ax.plot([ps[0], exp_c.x[-1]], [ps[1], exp_c.y[-1]], "k--", lw=0.9,
            label=f"final gap {100 * cmp.final_gap:.1f} cm")
    ax.plot(ps[0], ps[1], "s", color=SIM_STYLE["color"], ms=4)
    ax.plot(exp_c.x[-1], exp_c.y[-1], "s", color=EXP_STYLE["color"], ms=4)
    _path_axes(ax, f"(c) overlay: RMS gap {100 * cmp.rms_path_gap:.1f} cm")
    ax.legend(fontsize=8, loc="best")
    for a in axs[:3]:
        a.set_xlim(*xl)
        a.set_ylim(*yl)
    # (d) heading
    ax = axs[3]
    ax.plot(sim_c.t, np.degrees(sim_c.theta), label="simulation", **SIM_STYLE)
    ax.plot(exp_c.t, np.degrees(exp_c.theta), ".", color=EXP_STYLE["color"], ms=3,
            label="experiment")
    ax.set_xlabel("t (s, simulation time)")
    ax.set_ylabel("θ (deg)")
    ax.set_title(f"(d) heading: drift {math.degrees(cmp.heading_drift_rate):+.2f} deg/s",
                 fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def track_figure(exp: Experiment, *, title: str | None = None,
                 lost_times: np.ndarray | None = None) -> Any:
    """A tracked run alone: its path, and theta(t) with the lost frames marked.

    Parameters
    ----------
    exp : Experiment
        The tracked run.
    title : str, optional
        Figure title.
    lost_times : array, optional
        Times [s] of frames left out, drawn as ticks on the theta(t) panel.
    """
    fig = _figure((10.5, 4.2))
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(exp.x, exp.y, color=EXP_STYLE["color"], lw=0.8)
    ax1.plot(exp.x, exp.y, ".", color=EXP_STYLE["color"], ms=2.5)
    ax1.plot(exp.x[0], exp.y[0], "o", color="k", ms=4, label="start")
    xl, yl = _limits(exp)
    span = max(xl[1] - xl[0], yl[1] - yl[0])
    _ticks(ax1, exp, np.linspace(exp.t[0], exp.t[-1], 12), 0.06 * span, EXP_STYLE)
    _path_axes(ax1, "path (floor frame)")
    ax1.legend(fontsize=8)
    ax2.plot(exp.t, np.degrees(exp.theta), ".", color=EXP_STYLE["color"], ms=2.5)
    if lost_times is not None and len(lost_times):
        lo = float(np.degrees(exp.theta).min())
        ax2.plot(lost_times, np.full(len(lost_times), lo), "|", color="tab:red", ms=8,
                 label=f"{len(lost_times)} frames left out")
        ax2.legend(fontsize=8)
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("θ (deg, unwrapped)")
    ax2.set_title("heading", fontsize=10)
    ax2.grid(True, lw=0.4, alpha=0.5)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


