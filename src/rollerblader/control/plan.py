"""Point-to-point: a gait sequence that takes the robot from rest to rest at a goal.

The members of a joined gait family start and end every cycle at the join shape with
the legs still and, being periodic from rest, with the robot at rest: a sequence of them
is at rest at every join, so "rest to rest" needs no brake. The plan is three legs of a
journey, each a whole number of cycles of one motion per cycle from the family (refined
onto it, so the model reaches the goal exactly): turn in place to face the goal, go
straight to it, turn in place to the goal's heading. Each leg takes the fewest cycles
whose motion per cycle lies inside the family's grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import dumps_toml, write_text_atomic
from .._validation import ParameterError, finite
from ..gaits import Gait, gait_sequence
from ..synthesis.gait_family import GaitFamily
from .follow import family_range

TURN_MARGIN = 0.98  # use at most this fraction of the family's turn and step per cycle


def relative(start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """``goal`` seen from ``start``: the rigid motion g with start o g = goal.

    Parameters
    ----------
    start, goal : numpy.ndarray
        Poses (x [m], y [m], theta [rad]).
    """
    c, s = math.cos(start[2]), math.sin(start[2])
    d = np.asarray(goal[:2], dtype=float) - start[:2]
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], goal[2] - start[2]])


@dataclass(frozen=True, eq=False)
class MotionPlan:
    """A plan from rest to rest.

    Attributes
    ----------
    start, goal : numpy.ndarray
        Poses (x [m], y [m], theta [rad]).
    legs : tuple of (str, numpy.ndarray, int, Gait)
        Each leg of the journey: what it is (``turn``, ``straight``), its motion per cycle
        (dx [m], dy [m], dtheta [rad]), its cycles, and the gait.
    """

    start: np.ndarray
    goal: np.ndarray
    legs: tuple

    @property
    def cycles(self) -> int:
        return sum(n for _, _, n, _ in self.legs)

    def sequence(self) -> Gait:
        """The plan as one gait sequence."""
        return gait_sequence([(g, n) for _, _, n, g in self.legs], name="plan",
                             description=self.description)

    @property
    def description(self) -> str:
        g = self.goal
        return (f"plan to ({g[0]:g} m, {g[1]:g} m, {g[2]:g} rad): "
                + ", ".join(f"{kind} x {n}" for kind, _, n, _ in self.legs))

    def to_dict(self) -> dict:
        """The plan as a sequence file's table (inline gaits)."""
        return {"name": "plan", "description": self.description,
                "segment": [{"cycles": n, "gait": g.to_dict()} for _, _, n, g in self.legs]}

    def save(self, path: str | Path) -> None:
        """Write the plan as a gait sequence file that ``simulate`` and ``servo play`` read.

        Parameters
        ----------
        path : str or Path
            The ``.toml`` file (written whole or not at all).
        """
        s, g = self.start, self.goal
        head = (f"# rollerblader plan: from ({s[0]:g}, {s[1]:g}, {s[2]:g}) to ({g[0]:g}, "
                f"{g[1]:g}, {g[2]:g}) [m, m, rad], {self.cycles} cycles; simulate it from "
                "rest (poses are relative to the start)\n")
        write_text_atomic(path, head + dumps_toml(self.to_dict()), "plan file")


def plan_motion(goal, family: GaitFamily, start=(0.0, 0.0, 0.0), *,
                tolerance: float = 1e-6) -> MotionPlan:
    """Plan from rest at ``start`` to rest at ``goal`` with the family's gaits.

    Parameters
    ----------
    goal : sequence of 3 float
        (x [m], y [m], theta [rad]) in the world frame.
    family : GaitFamily
        A joined family over dx and dtheta (dy = 0), with dx = 0 and dtheta = 0 on its
        grid (turns in place and straight steps).
    start : sequence of 3 float, optional
        Where the robot stands, at rest.
    tolerance : float, optional
        Relative error each leg's gait is refined to.

    Raises
    ------
    ParameterError
        For a family that cannot turn in place or go straight.
    UnreachableTarget
        If the family has no gait for one of the plan's motions per cycle.
    """
    goal = np.array([finite(f"--to ({n})", v) for n, v in zip("x y theta".split(), goal,
                                                              strict=True)])
    start = np.array([finite(f"--from ({n})", v) for n, v in
                      zip("x y theta".split(), start, strict=True)])
    if family.join is None:
        raise ParameterError("family", "a family without a join", "a joined family (the "
                             "members must follow one another at rest)")
    (x0, x1), (t0, t1) = family_range(family)
    if not (x0 <= 0.0 < x1 and t0 < 0.0 < t1):
        raise ParameterError("family", f"dx {x0:g}..{x1:g}, dtheta {t0:g}..{t1:g}",
                             "a grid with dx from 0 up and dtheta on both sides of 0")
    rel = relative(start, goal)
    dist = math.hypot(rel[0], rel[1])
    face = math.atan2(rel[1], rel[0]) if dist > 1e-6 else 0.0
    last = math.remainder(rel[2] - face, 2 * math.pi)
    turn_max = TURN_MARGIN * min(-t0, t1)
    step_max = TURN_MARGIN * x1
    legs = []

    def add(kind, total, per_max, axis):
        if abs(total) < 1e-9:
            return
        n = max(1, math.ceil(abs(total) / per_max - 1e-12))
        motion = np.zeros(3)
        motion[axis] = total / n
        gait = family.gait(motion[0], 0.0, motion[2], f"plan-{kind}-{len(legs)}",
                           tolerance=tolerance, strict=True)
        legs.append((kind, motion, n, gait))

    add("turn", face, turn_max, 2)
    add("straight", dist, step_max, 0)
    add("turn", last, turn_max, 2)
    if not legs:
        raise ParameterError("--to", tuple(goal), "a goal away from the start")
    return MotionPlan(start, goal, tuple(legs))
