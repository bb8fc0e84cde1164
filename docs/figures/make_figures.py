"""Draw the figures of docs/ (run: python docs/figures/make_figures.py)."""

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Arc, Polygon

from rollerblader import Robot
from rollerblader.analysis.outline import robot_outline

HERE = Path(__file__).parent


def frames() -> None:
    robot = Robot()
    q = np.array([0.25, 0.18, 0.35, 0.45, 0.32, -0.3, 0.36])
    x, y, th, g1, d1, g2, d2 = q
    o = robot_outline(q, robot)
    fig = Figure(figsize=(7.5, 6.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.add_patch(Polygon(o["plate"], closed=True, fc="#dce6f2", ec="#44546a"))
    for leg in o["legs"]:
        ax.plot(*leg.T, color="#333", lw=2.5)
    for bl in o["blades"]:
        ax.plot(*bl.T, color="black", lw=7, solid_capstyle="butt")
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    O = np.array([x, y])
    # world frame
    ax.annotate("", (0.25, 0), (0, 0), arrowprops=dict(arrowstyle="->", lw=1.5))
    ax.annotate("", (0, 0.25), (0, 0), arrowprops=dict(arrowstyle="->", lw=1.5))
    ax.text(0.26, -0.02, "x (world)", fontsize=9)
    ax.text(-0.02, 0.26, "y (world)", fontsize=9, ha="right")
    # body frame
    for v, lab in ((np.array([0.2, 0]), "body x (forward)"), (np.array([0, 0.2]), "body y (left)")):
        tip = O + R @ v
        ax.annotate("", tip, O, arrowprops=dict(arrowstyle="->", color="#c0392b", lw=1.5))
        ax.text(*(tip + R @ (0.02 * v / 0.2)), lab, color="#c0392b", fontsize=9)
    ax.plot(*O, "o", color="#c0392b")
    ax.text(*(O + [0.01, -0.035]), "O", color="#c0392b")
    ax.add_patch(Arc(O, 0.22, 0.22, theta1=0, theta2=np.degrees(th), color="#c0392b"))
    ax.text(*(O + [0.12, 0.025]), "θ", color="#c0392b")
    # pivots, legs, angles
    for i, (c, g, d, sgn) in enumerate(((np.array([0, robot.b]), g1, d1, 1),
                                         (np.array([0, -robot.b]), g2, d2, -1)), start=1):
        P = O + R @ c
        ax.plot(*P, "s", color="#2c7fb8")
        ax.text(*(P + R @ [0.015, -0.03 * sgn]), f"c{i} = (0, {'+' if sgn > 0 else '−'}b)",
                fontsize=8, color="#2c7fb8")
        ref = P + R @ np.array([0, sgn * 0.16])
        ax.plot(*np.array([P, ref]).T, ":", color="#2c7fb8")
        a0 = np.degrees(th) + (90 if sgn > 0 else -90)
        ax.add_patch(Arc(P, 0.2, 0.2, theta1=min(a0, a0 + np.degrees(g)),
                         theta2=max(a0, a0 + np.degrees(g)), color="#2c7fb8"))
        w = np.array([-np.sin(th + g), np.cos(th + g)]) * sgn
        mid = P + 0.5 * d * w
        ax.text(*(mid + 0.02 * np.array([w[1], -w[0]]) * sgn), f"d{i}", fontsize=10)
        ax.text(*(P + 0.13 * (R @ np.array([-np.sin(g / 2), np.cos(g / 2)]) * sgn)), f"γ{i}",
                color="#2c7fb8", fontsize=10)
        B = P + d * w
        Jw = np.array([-w[1], w[0]])
        ax.annotate("", B + 0.12 * Jw, B, arrowprops=dict(arrowstyle="->", color="#238b45"))
        ax.text(*(B + 0.13 * Jw), f"rolls along J·w{i}", color="#238b45", fontsize=8)
        ax.annotate("", B + 0.1 * w, B, arrowprops=dict(arrowstyle="->", color="#756bb1"))
        ax.text(*(B + 0.11 * w), f"axle w{i}", color="#756bb1", fontsize=8)
        ax.text(*(B + [0.015, -0.04]), f"B{i}", fontsize=9)
    ax.set_xlim(-0.15, 0.85)
    ax.set_ylim(-0.45, 0.75)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Frames and shape variables (leg 1 = left, leg 2 = right)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "frames.png", dpi=130)


if __name__ == "__main__":
    frames()
    print("wrote", HERE / "frames.png")
