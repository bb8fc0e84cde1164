"""The figure of a synthesised gait: its exact path over a few cycles, the robot drawn at
each cycle's start, and the poses the target asks for."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..model.robot import Robot
from .gait_family import AXES, GaitFamily
from .search import SynthesisResult
from .target import compose

CYCLES = 6


def plot_synthesis(result: SynthesisResult, robot: Robot, path: str | os.PathLike,
                   cycles: int = CYCLES) -> Path:
    """Write the figure of ``result`` to ``path`` (.png, .svg or .pdf).

    Parameters
    ----------
    result : SynthesisResult
        The synthesis.
    robot : Robot
        The robot it was synthesised for.
    path : str or path-like
        The figure file.
    cycles : int, optional
        Cycles simulated and drawn (from rest).
    """
    from ..analysis.plots import draw_robot, new_figure, save_figure
    from ..simulation import simulate

    n = max(cycles, result.target.from_rest or 0)
    run = simulate(robot, result.gait, cycles=n, rate=100.0 / result.gait.period)
    fig = new_figure((6.4, 5.6))
    ax = fig.add_subplot()
    ax.plot(run.q[:, 0], run.q[:, 1], color="tab:blue", lw=1.2, label="exact path")
    at = np.searchsorted(run.t, np.arange(n + 1) * result.gait.period - 1e-9)
    for k, i in enumerate(np.minimum(at, len(run.t) - 1)):
        draw_robot(ax, run.q[i], robot, tuple(bool(c) for c in run.contacts[i]),
                   alpha=0.35 if k else 0.8, gid=None)
    # the target's poses: the per-cycle motion repeated from the start
    g = np.zeros(3)
    wanted = [g]
    for _ in range(n):
        g = compose(g, result.target.vector)
        wanted.append(g)
    wanted = np.array(wanted)
    if result.target.from_rest is not None:
        wanted = wanted[[0, result.target.from_rest]]
    ax.plot(wanted[:, 0], wanted[:, 1], "x", color="tab:red", ms=9, mew=2,
            label="target poses")
    ax.quiver(wanted[:, 0], wanted[:, 1], np.cos(wanted[:, 2]), np.sin(wanted[:, 2]),
              color="tab:red", angles="xy", scale=18, width=0.004)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    t = result.target
    ax.set_title(f"synthesised {result.family.name} gait: target ({t.dx:g} m, {t.dy:g} m, "
                 f"{t.dtheta:g} rad) per cycle\nerror {100 * result.relative_error:.2g} %, "
                 f"{result.simulations} simulations, {result.wall_time:.1f} s", fontsize=9)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


_LABELS = {"dx": "dx [m]", "dy": "dy [m]", "dtheta": "dtheta [rad]"}


def plot_family(family: GaitFamily, path: str | os.PathLike) -> Path:
    """Write a figure of a gait family: each member's target and what it achieves, over
    the family's (up to two) varied axes, and each member's relative error.

    Parameters
    ----------
    family : GaitFamily
        The family.
    path : str or path-like
        The figure file (.png, .svg or .pdf).
    """
    from ..analysis.plots import new_figure, save_figure

    varied = [k for k, a in enumerate(AXES) if len(family.axes[a]) > 1] or [0]
    u = varied[0]
    v = varied[1] if len(varied) > 1 else None
    fig = new_figure((10.0, 4.6))
    ax, ax2 = fig.subplots(1, 2)
    tg = np.array([m.target for m in family.members])
    ac = np.array([m.achieved for m in family.members])
    ok = np.array([m.x is not None for m in family.members])
    yv = (lambda a: a[:, v]) if v is not None else (lambda a: np.zeros(len(a)))
    ax.plot(tg[ok, u], yv(tg)[ok], "o", mfc="none", color="tab:blue", ms=9,
            label="target (reached)")
    ax.plot(tg[~ok, u], yv(tg)[~ok], "o", mfc="none", color="tab:red", ms=9,
            label="target (unreachable)")
    ax.plot(ac[:, u], yv(ac), "x", color="k", label="achieved (exact)")
    for a, b in zip(tg[~ok], ac[~ok], strict=True):
        ax.annotate("", xy=(b[u], b[v] if v is not None else 0.0),
                    xytext=(a[u], a[v] if v is not None else 0.0),
                    arrowprops={"arrowstyle": "->", "color": "tab:red"})
    ax.set_xlabel(_LABELS[AXES[u]])
    ax.set_ylabel(_LABELS[AXES[v]] if v is not None else "")
    ax.set_title(f"{family.family.name} family: targets per cycle", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    err = np.array([m.relative_error for m in family.members])
    shown = np.where(np.isfinite(err), np.maximum(err, 1e-16), np.nan)
    ax2.semilogy(np.arange(len(err)), shown, "o", color="tab:blue")
    ax2.set_xlabel("member")
    ax2.set_ylabel("relative error of the displacement")
    ax2.set_title("members' errors (exact simulation)", fontsize=9)
    ax2.grid(alpha=0.3, which="both")
    return save_figure(fig, path)
