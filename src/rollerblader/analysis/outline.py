"""The robot's outline in the world frame, for drawing (plots, animations, video)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.robot import Robot


@dataclass(frozen=True)
class OutlineStyle:
    """Drawing sizes [m]: the hexagonal plate, and the blade's length along its rolling
    direction. The plate's circumradius defaults to 1.25 b so the pivots lie inside it.

    Parameters
    ----------
    plate_radius : float, optional
        Circumradius of the hexagonal plate [m]; 1.25 b when None.
    blade_length : float, optional
        Length of a blade along its rolling direction [m] (default 0.07).
    """

    plate_radius: float | None = None
    blade_length: float = 0.07


def robot_outline(q: np.ndarray, robot: Robot, style: OutlineStyle = OutlineStyle()) -> dict:
    """World-frame polylines of the robot at configuration ``q``.

    Returns a dict with ``plate`` (7, 2) closed hexagon, ``legs`` (2, 2, 2) pivot->blade
    segments, ``blades`` (2, 2, 2) segments along each blade's rolling direction,
    ``heading`` (2, 2) from O along the body x axis, and ``contacts`` (2, 2) blade points.

    Parameters
    ----------
    q : numpy.ndarray, shape (7,)
        Configuration (x, y, theta, gamma1, d1, gamma2, d2) [m, m, rad, rad, m, rad, m].
    robot : Robot
        The robot (its pivot offset b).
    style : OutlineStyle, optional
        Drawing sizes.
    """
    x, y, th, g1, d1, g2, d2 = (float(v) for v in q[:7])
    b = robot.b
    rad = style.plate_radius or 1.25 * b
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    O = np.array([x, y])
    ang = np.arange(7) * np.pi / 3 + np.pi / 6
    plate = O + (R @ np.vstack([rad * np.cos(ang), rad * np.sin(ang)])).T
    pivots = [O + R @ np.array([0.0, b]), O + R @ np.array([0.0, -b])]
    w1 = np.array([-np.sin(th + g1), np.cos(th + g1)])
    w2 = np.array([np.sin(th + g2), -np.cos(th + g2)])
    blades_pt = [pivots[0] + d1 * w1, pivots[1] + d2 * w2]
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    half = 0.5 * style.blade_length
    blades = [np.array([p - half * (J @ w), p + half * (J @ w)])
              for p, w in ((blades_pt[0], w1), (blades_pt[1], w2))]
    legs = [np.array([pivots[i], blades_pt[i]]) for i in (0, 1)]
    heading = np.array([O, O + R @ np.array([0.8 * rad, 0.0])])
    return {"plate": plate, "legs": np.array(legs), "blades": np.array(blades),
            "heading": heading, "contacts": np.array(blades_pt)}
