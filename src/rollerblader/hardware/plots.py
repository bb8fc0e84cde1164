"""Figures of a gait on the prototype: the blades' paths in 3D relative to the body, with
the ground plane (after the paper's Fig. 5b), and the servo angles and speeds against time
with the servo's rated speed drawn.

Uses matplotlib's object interface only (no pyplot state), so it works headless (Agg).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..analysis.plots import save_figure  # noqa: F401 - the package's one figure writer
from ..model import Robot
from .legs import LEGS, SERVO_NAMES, LegGeometry
from .loads import LoadReport, LoadSeries
from .playback import GaitCheck, ServoSeries
from .servos import SpeedReport

LEG_COLOURS = {"left": "tab:blue", "right": "tab:red"}
SERVO_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:red", "tab:brown")
SERVO_STYLES = ("-", "-", "-", "--", "--", "--")


def leg_direction(side: str, gamma: np.ndarray) -> np.ndarray:
    """Unit leg direction in the body frame (x forward, y left), shape (..., 2).

    Parameters
    ----------
    side : {"left", "right"}
        The leg.
    gamma : numpy.ndarray
        Leg angle [rad].
    """
    g = np.asarray(gamma, dtype=float)
    if side == "left":
        return np.stack([-np.sin(g), np.cos(g)], -1)
    return np.stack([np.sin(g), -np.cos(g)], -1)


def body_points(side: str, gamma: np.ndarray, planar: np.ndarray, b: float) -> np.ndarray:
    """Points given in a leg's vertical plane (reach, height) (..., 2) as body-frame
    (x, y, z) (..., 3) [m], for leg ``side`` at angle ``gamma`` [rad].

    Parameters
    ----------
    side : {"left", "right"}
        The leg.
    gamma : numpy.ndarray
        Leg angle [rad].
    planar : numpy.ndarray, shape (..., 2)
        Points (reach, height) in the leg's vertical plane [m].
    b : float
        Pivot offset from the platform centre O [m].
    """
    w = leg_direction(side, gamma)
    pivot = np.array([0.0, b if side == "left" else -b])
    xy = pivot + planar[..., :1] * w
    return np.concatenate([xy, planar[..., 1:2]], axis=-1)


def blade_paths(series: ServoSeries, b: float) -> dict[str, np.ndarray]:
    """Each blade's contact point over the series in the body frame, (n, 3) [m].

    Parameters
    ----------
    series : ServoSeries
        The sampled motion of both legs.
    b : float
        Pivot offset from the platform centre O [m].
    """
    out = {}
    for i, side in enumerate(LEGS):
        task = series.task[:, i]
        out[side] = body_points(side, task[:, 0], task[:, 1:3], b)
    return out


def draw_blade_paths(ax: Axes, series: ServoSeries, leg: LegGeometry, b: float,
                     snapshots: int = 3, title: str = "", z_scale: float = 2.0) -> None:
    """Draw both blade paths in 3D relative to the body, the ground plane, the plate and
    the leg linkage at a few instants, on a 3D axes ``ax``; heights are drawn
    ``z_scale`` times larger than lengths in the plane (the lift is small).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        The 3D axes to draw on.
    series : ServoSeries
        The sampled motion of both legs.
    leg : LegGeometry
        The legs' geometry (both alike), for the linkage.
    b : float
        Pivot offset from the platform centre O [m].
    snapshots : int, optional
        Number of instants at which the linkage is drawn (default 3).
    title : str, optional
        The axes' title.
    z_scale : float, optional
        Vertical exaggeration (default 2).
    """
    paths = blade_paths(series, b)
    allpts = np.concatenate(list(paths.values()))
    # the linkage at a few instants
    idx = np.linspace(0, len(series.t) - 1, snapshots + 1).astype(int)[:-1] if snapshots else []
    for i, side in enumerate(LEGS):
        col = LEG_COLOURS[side]
        p = paths[side]
        up = ~series.down[:, i]
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=col, lw=2.0,
                label=f"{side} blade (leg {i + 1})")
        ax.scatter([p[0, 0]], [p[0, 1]], [p[0, 2]], color=col, marker="s", s=25)
        if up.any():
            pu = np.where(up[:, None], p, np.nan)
            ax.plot(pu[:, 0], pu[:, 1], pu[:, 2], color=col, lw=4.0, alpha=0.35)
        for j in idx:
            pts = leg.points(series.joints[j, i])
            chain = np.array([pts[k] for k in ("pivot", "hip", "knee", "ankle", "axle",
                                                "contact")])
            chain3 = body_points(side, np.full(len(chain), series.task[j, i, 0]), chain, b)
            ax.plot(chain3[:, 0], chain3[:, 1], chain3[:, 2], color=col, lw=1.0,
                    alpha=0.5, marker="o", ms=2.5)
            allpts = np.concatenate([allpts, chain3])
    # the plate (hexagon, circumradius 1.25 b) at hip height, and the pivots' axes
    ang = np.linspace(0, 2 * math.pi, 7)
    rad = 1.25 * b
    ax.plot(rad * np.cos(ang), rad * np.sin(ang), np.full(7, leg.hip_height), color="0.3",
            lw=1.5, label="platform")
    for y in (b, -b):
        ax.plot([0, 0], [y, y], [0, leg.hip_height], color="0.5", lw=0.8, ls=":")
    ax.quiver(0, 0, leg.hip_height, 0.6 * rad, 0, 0, color="k", lw=1.0,
              arrow_length_ratio=0.25)
    ax.text(0.65 * rad, 0, leg.hip_height, "x (forward)", fontsize=8)
    # the ground plane
    lo, hi = allpts.min(0), allpts.max(0)
    pad = 0.05
    gx = np.array([lo[0] - pad, hi[0] + pad])
    gy = np.array([lo[1] - pad, hi[1] + pad])
    X, Y = np.meshgrid(gx, gy)
    ax.plot_surface(X, Y, np.zeros_like(X), color="tab:green", alpha=0.15, shade=False)
    ax.set_xlabel("body x [m]")
    ax.set_ylabel("body y [m]")
    ax.set_zlabel(f"height [m] (drawn x{z_scale:g})" if z_scale != 1 else "height [m]")
    span = np.array([gx[1] - gx[0], gy[1] - gy[0], max(hi[2], leg.hip_height) + 0.02])
    ax.set_xlim(*gx)
    ax.set_ylim(*gy)
    ax.set_zlim(0.0, span[2])
    aspect = span * np.array([1.0, 1.0, z_scale])
    ax.set_box_aspect(tuple(aspect / aspect.max()), zoom=1.15)
    ax.view_init(elev=25, azim=-50)
    from matplotlib.ticker import MaxNLocator
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax.legend(loc="upper left", fontsize=8, title="square: t = 0", title_fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)


SERVO_COLOURS_BY_JOINT = ("tab:blue", "tab:orange", "tab:green")


def _leg_servos(side: str) -> list[int]:
    return [k for k, n in enumerate(SERVO_NAMES) if n.startswith(side)]


def draw_servo_angles(ax: Axes, series: ServoSeries, side: str) -> None:
    """Angles [deg] of one leg's three servos against time.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    series : ServoSeries
        The sampled motion of both legs.
    side : {"left", "right"}
        The leg whose servos are drawn.
    """
    for j, k in enumerate(_leg_servos(side)):
        ax.plot(series.t, np.degrees(series.servo[:, k]), color=SERVO_COLOURS_BY_JOINT[j],
                label=f"{SERVO_NAMES[k]}" + (" (2:1 to the shank)" if j == 2 else ""))
    ax.set_ylabel("servo angle [deg]")
    ax.set_title(f"{side} leg: servo angles", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def draw_servo_speeds(ax: Axes, series: ServoSeries, report: SpeedReport, side: str,
                      top: float | None = None) -> None:
    """Speeds [deg/s] of one leg's servos against time, with the rated speed at the
    chosen voltage (solid black), at 4.8 V and 6.0 V (dotted grey) and the allowed speed
    if lower (dashed).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    series : ServoSeries
        The sampled motion of both legs.
    report : SpeedReport
        The speed report (voltage and allowed speed).
    side : {"left", "right"}
        The leg whose servos are drawn.
    top : float, optional
        Upper limit of the speed axis [deg/s].
    """
    ks = _leg_servos(side)
    for j, k in enumerate(ks):
        ax.plot(series.t, np.degrees(series.servo_rates[:, k]),
                color=SERVO_COLOURS_BY_JOINT[j], label=SERVO_NAMES[k])
    model = report.model
    t_end = series.t[-1]
    for v in model.volts:
        r = math.degrees(model.rated_speed(v))
        for sgn in (1, -1):
            ax.axhline(sgn * r, color="0.55", ls=":", lw=1.0)
        if not math.isclose(v, report.voltage):
            ax.text(t_end, -r, f"rated at {v:g} V ", fontsize=7, color="0.4", ha="right",
                    va="bottom")
    rated = math.degrees(report.rated)
    for sgn in (1, -1):
        ax.axhline(sgn * rated, color="k", lw=1.2)
    ax.text(t_end, rated, f"rated {rated:.0f} deg/s at {report.voltage:g} V ", fontsize=8,
            ha="right", va="bottom")
    if report.speed_fraction < 1.0:
        allowed = rated * report.speed_fraction
        for sgn in (1, -1):
            ax.axhline(sgn * allowed, color="k", ls="--", lw=1.0)
        ax.text(t_end, allowed, f"allowed ({report.speed_fraction:g} x rated) ", fontsize=7,
                ha="right", va="top")
    peaks = [p for p in report.peaks if p.servo in {SERVO_NAMES[k] for k in ks}]
    w = max(peaks, key=lambda p: p.ratio)
    k = SERVO_NAMES.index(w.servo)
    i = int(np.argmin(np.abs(series.t - w.t)))
    y = math.degrees(series.servo_rates[i, k])
    ax.plot([w.t], [y], "o", mfc="none", mec="red" if not w.ok else "k", ms=9)
    right_half = w.t > 0.5 * (series.t[0] + series.t[-1])
    ax.annotate(f"peak {w.servo}: {math.degrees(w.speed):.0f} deg/s "
                f"({100 * w.ratio:.0f}% of allowed)", (w.t, y), textcoords="offset points",
                xytext=(-8 if right_half else 8, -14 if y > 0 else 8),
                ha="right" if right_half else "left", fontsize=8)
    if top is None:
        top = _speed_top(series, report)
    ax.set_ylim(-top, top)
    ax.set_ylabel("servo speed [deg/s]")
    ax.set_xlabel("gait time [s]")
    ax.set_title(f"{side} leg: servo speeds", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")


def _speed_top(series: ServoSeries, report: SpeedReport) -> float:
    fastest = float(np.degrees(np.abs(series.servo_rates)).max())
    return max(math.degrees(report.model.rated_speed(report.model.volts[1])), fastest) * 1.1


def draw_servo_torques(ax: Axes, loads: LoadSeries, report: LoadReport, side: str) -> None:
    """Torques [N m] of one leg's servos against time (blade-up spans shaded), with the
    rated torque at the report's voltage (solid black) and the peak circled.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    loads : LoadSeries
        Servo torques of the motion.
    report : LoadReport
        The load report (voltage and peaks).
    side : {"left", "right"}
        The leg whose servos are drawn.
    """
    ks = _leg_servos(side)
    for j, k in enumerate(ks):
        ax.plot(loads.t, loads.torque[:, k], color=SERVO_COLOURS_BY_JOINT[j],
                label=SERVO_NAMES[k])
    up = ~loads.down[:, LEGS.index(side)]
    if up.any():
        ax.fill_between(loads.t, 0, 1, where=up, transform=ax.get_xaxis_transform(),
                        color="0.85", alpha=0.5, lw=0, label="blade up")
    for sgn in (1, -1):
        ax.axhline(sgn * report.rated, color="k", lw=1.2)
    ax.text(loads.t[-1], report.rated, f"rated {report.rated:.2f} N m at "
            f"{report.voltage:g} V ", fontsize=8, ha="right", va="top")
    w = max((report.peak(SERVO_NAMES[k]) for k in ks), key=lambda p: p.peak)
    ax.plot([w.t], [w.signed], "o", mfc="none", ms=9,
            mec="red" if w.peak > report.rated else "k")
    ax.annotate(f"peak {w.servo}: {w.peak:.2f} N m ({100 * w.peak / report.rated:.0f}% of "
                "rated)", (w.t, w.signed), textcoords="offset points", xytext=(8, -14),
                fontsize=8)
    top = max(report.rated, float(np.abs(loads.torque[:, ks]).max())) * 1.15
    ax.set_ylim(-top, top)
    ax.set_ylabel("servo torque [N m]")
    ax.set_xlabel("gait time [s]")
    ax.set_title(f"{side} leg: servo torques (+: raising / CCW)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")


def check_figure(check: GaitCheck, robot: Robot | None = None,
                 loads: LoadSeries | None = None) -> Figure:
    """The figure of a gait check: 3D blade paths relative to the body (left), each leg's
    servo angles (top) and speeds with the rated limits (middle), and with ``loads``
    (:func:`~rollerblader.hardware.loads.gait_loads`) the servo torques against the
    rated torque (bottom).

    Parameters
    ----------
    check : GaitCheck
        The gait's check on the prototype.
    robot : Robot, optional
        The planar robot (for the pivot offset b); the default robot when None.
    loads : LoadSeries, optional
        Servo torques of the gait; adds the torque row.
    """
    robot = robot or Robot()
    rows = 2 if loads is None else 3
    fig = Figure(figsize=(18, 8.5 if loads is None else 12), layout="constrained")
    gs = fig.add_gridspec(rows, 3, width_ratios=(1.5, 1.0, 1.0))
    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    g = check.gait
    draw_blade_paths(ax3, check.series, check.rig.leg, robot.b,
                     title="blade paths relative to the body (thick: blade up)")
    top = _speed_top(check.series, check.speeds)
    first = None
    for col, side in enumerate(LEGS):
        a = fig.add_subplot(gs[0, col + 1], sharex=first)
        first = first or a
        draw_servo_angles(a, check.series, side)
        b = fig.add_subplot(gs[1, col + 1], sharex=first)
        draw_servo_speeds(b, check.series, check.speeds, side, top)
        if loads is not None:
            c = fig.add_subplot(gs[2, col + 1], sharex=first)
            draw_servo_torques(c, loads, loads.report(check.speeds.voltage), side)
    verdict = ("within the rating" if check.speeds.ok else
               "TOO FAST for the servos: " + ", ".join(p.servo for p in check.speeds.peaks
                                                        if not p.ok))
    fig.suptitle(f"gait {g.name!r} on the prototype: {check.cycles} cycle(s) of "
                 f"{g.period:g} s, {check.speeds.model.name} at {check.speeds.voltage:g} V,"
                 f" {verdict}", fontsize=12)
    return fig


def received_figure(t: Sequence[np.ndarray], angles: Sequence[np.ndarray],
                    names: tuple[str, ...],
                    commanded: tuple[np.ndarray, np.ndarray] | None = None) -> Figure:
    """Servo angles received by the emulator against time: per servo k, arrival times
    ``t[k]`` [s] and angles ``angles[k]`` [rad]; optionally over the commanded ones
    (times (n,), angles (n, k)) drawn wide and pale.

    Parameters
    ----------
    t : sequence of numpy.ndarray
        Arrival times of each servo's packets [s].
    angles : sequence of numpy.ndarray
        The angles received for each servo [rad].
    names : tuple of str
        Servo names, one per series.
    commanded : (numpy.ndarray, numpy.ndarray), optional
        Commanded times (n,) [s] and angles (n, k) [rad].
    """
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax = fig.add_subplot()
    for k, name in enumerate(names):
        col = SERVO_COLOURS[k % len(SERVO_COLOURS)]
        ax.plot(t[k], np.degrees(angles[k]), color=col, ls=SERVO_STYLES[k % 6],
                drawstyle="steps-post", label=f"{name} received")
        if commanded is not None:
            ax.plot(commanded[0], np.degrees(commanded[1][:, k]), color=col, lw=4,
                    alpha=0.25)
    ax.set_xlabel("time after the first packet [s]")
    ax.set_ylabel("servo angle [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=6, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    ax.set_title("what the MiniSSC II emulator received")
    return fig
