"""Draw docs/figures/steer-sideways.png: the gait `steer-sideways` (docs/steering.md).
Run: python docs/make_steering_figures.py

(a) the path of the platform centre O and of both blades over three cycles from rest, with
    the platform drawn every half second; beside it the same legs with the steering held
    at its start values, which only shuffles back and forth;
(b) the steering angles delta1, delta2 and the reach d over one cycle.

It prints the displacement per cycle (body frame of the cycle's start) of the gait, of the
same legs with the steering held, and of the fixed-blade reference gaits, for the table in
docs/steering.md.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rollerblader import Robot, get_gait
from rollerblader._io import atomic_output
from rollerblader.dynamics import steered as D
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation import simulate

OUT = Path(__file__).parent / "figures" / "steer-sideways.png"
CYCLES = 3


def held_gait():
    """steer-sideways with the blades held at their start angles (delta1 = 0, delta2 =
    -pi/2)."""
    return replace(get_gait("steer-sideways"), name="steer-sideways-held",
                   steering=Steering(BladeSteering(0.0), BladeSteering(-0.5 * math.pi)))


def table() -> list[tuple[str, np.ndarray]]:
    """(name, displacement per cycle (dx, dy, dtheta) of the last of 3 cycles)."""
    rows = []
    for gait in (get_gait("steer-sideways"), held_gait(), get_gait("symmetric"),
                 get_gait("asymmetric"), get_gait("gait1"), get_gait("gait2")):
        res = simulate(Robot(), gait, cycles=CYCLES, rate=20)
        rows.append((gait.name, res.cycle_displacements()[-1], gait.period))
    return rows


def _blades(res) -> np.ndarray:
    P = D.steer_params(res.robot)
    q9 = np.hstack([res.q, res.steering])
    return np.array([D.blade_points(q, P) for q in q9])


def draw(path: Path = OUT) -> None:
    """Write the figure.

    Parameters
    ----------
    path : Path
        The PNG to write.
    """
    fig = Figure(figsize=(10, 6.5))
    FigureCanvasAgg(fig)
    axa = fig.add_subplot(1, 3, 1)
    axb = fig.add_subplot(2, 3, (2, 3))
    axc = fig.add_subplot(2, 3, (5, 6))
    for gait, dx, style in ((get_gait("steer-sideways"), 0.0, "-"), (held_gait(), 0.6, "--")):
        res = simulate(Robot(), gait, cycles=CYCLES, rate=100)
        B = _blades(res)
        x, y, th = res.q[:, 0] + dx, res.q[:, 1], res.q[:, 2]
        axa.plot(x, y, "k" + style, lw=1.5, label=f"O, {gait.name}")
        axc.plot(res.t, res.q[:, 1], "k" + style, lw=1.2, label=f"y, {gait.name}")
        axc.plot(res.t, res.q[:, 0], "C2" + style, lw=1.0, label=f"x, {gait.name}")
        axa.plot(B[:, 0, 0] + dx, B[:, 0, 1], "C0" + style, lw=0.8)
        axa.plot(B[:, 1, 0] + dx, B[:, 1, 1], "C3" + style, lw=0.8)
        for k in range(0, len(res.t), 50):
            c, s = math.cos(th[k]), math.sin(th[k])
            pts = np.array([[0.1, 0.12], [-0.1, 0.12], [-0.1, -0.12], [0.1, -0.12],
                            [0.1, 0.12]])
            w = pts @ np.array([[c, s], [-s, c]])
            axa.plot(x[k] + w[:, 0], y[k] + w[:, 1], color="0.6", lw=0.6)
            for i in range(2):
                axa.plot([x[k], B[k, i, 0] + dx], [y[k], B[k, i, 1]], color="0.75", lw=0.5)
    axa.plot([], [], "C0", label="left blade")
    axa.plot([], [], "C3", label="right blade")
    axa.set_aspect("equal")
    axa.set_xlabel("x [m]")
    axa.set_ylabel("y [m]")
    axa.set_title("(a) three cycles from rest;\nheld steering drawn 0.6 m to the right",
                  fontsize=10)
    axa.legend(loc="lower left", fontsize=8)
    g = get_gait("steer-sideways")
    t = np.linspace(0.0, g.period, 401)
    delta = g.steering(t, g.period)[0]
    d = g.shape(t).r[:, 1]
    axb.plot(t, np.degrees(delta[:, 0]), "C0", label="delta1 (left)")
    axb.plot(t, np.degrees(delta[:, 1]), "C3", label="delta2 (right)")
    axb.set_xlabel("t [s]")
    axb.set_ylabel("steering angle [deg]")
    axb.set_yticks([-90, -45, 0, 45, 90])
    ax2 = axb.twinx()
    ax2.plot(t, d, "k:", label="d1 = d2")
    ax2.set_ylabel("reach d [m]")
    axb.set_title("(b) one cycle")
    lines = axb.get_lines() + ax2.get_lines()
    axb.legend(lines, [ln.get_label() for ln in lines], loc="upper center", fontsize=8,
               ncol=3, bbox_to_anchor=(0.5, -0.18))
    axc.set_xlabel("t [s]")
    axc.set_ylabel("position of O [m]")
    axc.set_title("(c) sideways (y) and forward (x) position", fontsize=10)
    axc.legend(loc="lower left", fontsize=8)
    axc.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_output(path, "figure") as tmp:
        fig.savefig(tmp, dpi=110, format="png")


def main() -> None:
    """Print the table and write the figure."""
    print("displacement per cycle, body frame of the cycle's start (last of 3 cycles)")
    for name, (dx, dy, dth), period in table():
        print(f"  {name:<22} T = {period:g} s  dx {dx:+.4f} m  dy {dy:+.4f} m  "
              f"dtheta {dth:+.4f} rad")
    draw()
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
