"""Figures of control runs: the path, the robot at each cycle boundary, the run, and the
cross-track error per cycle."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def plot_follow(result, path: str | os.PathLike, robot=None, title: str = "") -> Path:
    """Write the figure of a :class:`~rollerblader.control.follow.FollowResult`.

    Parameters
    ----------
    result : FollowResult
        The run.
    path : str or path-like
        The figure file (.png, .svg or .pdf).
    robot : Robot, optional
        Drawn at each cycle boundary (the reference robot by default).
    title : str, optional
        A title.
    """
    from ..analysis.plots import draw_robot, new_figure, save_figure
    from ..model.robot import Robot

    robot = robot or Robot()
    fig = new_figure((11.0, 5.0))
    ax, ax2 = fig.subplots(1, 2, width_ratios=(1.4, 1.0))
    ref = result.path.sample(600)
    ax.plot(ref[:, 0], ref[:, 1], "--", color="0.4", lw=1.2, label="path")
    tr = result.trajectory
    ax.plot(tr.q[:, 0], tr.q[:, 1], color="tab:blue", lw=1.0, label="robot (point O)")
    at = np.searchsorted(tr.t, result.cycle_t - 1e-9)
    every = max(1, len(at) // 24)
    for k, i in enumerate(np.minimum(at, len(tr.t) - 1)):
        if k % every and k != len(at) - 1:
            continue
        draw_robot(ax, tr.q[i], robot, tuple(bool(c) for c in tr.contacts[i]),
                   alpha=0.25 if k else 0.8, gid=None)
    ax.plot(result.cycle_pose[:, 0], result.cycle_pose[:, 1], ".", color="tab:orange",
            ms=5, label="cycle boundaries")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    ax.set_title(title or "path following", fontsize=9)
    ax2.plot(np.arange(len(result.cross_track)), 100 * result.cross_track, "o-", ms=3,
             color="tab:red")
    ax2.axhline(0.0, color="0.5", lw=0.8)
    ax2.set_xlabel("cycle")
    ax2.set_ylabel("cross-track error [cm] (+ left of the path)")
    s = result.summary()
    ax2.set_title(f"RMS {100 * s['cross_track_rms']:.2f} cm, last "
                  f"{100 * s['cross_track_last']:.2f} cm", fontsize=9)
    ax2.grid(alpha=0.3)
    return save_figure(fig, path)


def plot_plan(plan, run, path: str | os.PathLike) -> Path:
    """Write the figure of a plan: its simulated path with the robot at each cycle
    boundary, start and goal.

    Parameters
    ----------
    plan : MotionPlan
        The plan.
    run : SimResult
        Its simulation from rest (poses relative to the plan's start).
    path : str or path-like
        The figure file (.png, .svg or .pdf).
    """
    from ..analysis.plots import draw_robot, new_figure, save_figure
    from ..trajectory import place

    tr = place(run.trajectory, plan.start, 0.0)
    fig = new_figure((6.6, 5.6))
    ax = fig.add_subplot()
    ax.plot(tr.q[:, 0], tr.q[:, 1], color="tab:blue", lw=1.0, label="planned path (O)")
    period = plan.legs[0][3].period
    at = np.searchsorted(tr.t, np.arange(plan.cycles + 1) * period - 1e-9)
    for k, i in enumerate(np.minimum(at, len(tr.t) - 1)):
        draw_robot(ax, tr.q[i], run.robot, tuple(bool(c) for c in tr.contacts[i]),
                   alpha=0.8 if k in (0, plan.cycles) else 0.3, gid=None)
    g = plan.goal
    ax.plot([g[0]], [g[1]], "x", color="tab:red", ms=10, mew=2, label="goal")
    ax.quiver([g[0]], [g[1]], [np.cos(g[2])], [np.sin(g[2])], color="tab:red",
              angles="xy", scale=12, width=0.006)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(plan.description, fontsize=9)
    return save_figure(fig, path)
