"""Starting points for the search.

Two-blade families are seeded from the geometry: a few elementary loops (in the slices
gamma1-gamma2, gamma1-d1, gamma2-d2 and d1-d2, each both ways round) are estimated with the
height functions plus the momentum term's drift
(:func:`rollerblader.geometry.estimate_loop`); the loop whose estimate points most nearly
along the target is scaled to the target's size (a small loop's displacement grows with its
area, the square of its amplitude) and becomes the first candidate. The height functions
alone point the wrong way for some loops (the momentum term is of the same order:
docs/geometry.md), which is why the drift is included. Families that lift their blades
have no height functions; their starts are the family's own (the paper's gaits), ranked by
an exact simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..gaits import FourierSeries
from ..geometry import ShapeSlice, SinusoidalLoop, estimate_loop
from ..model.robot import Robot
from .families import Type2Family
from .target import LENGTH_SCALE, Target

_D0 = 0.345
# elementary loops: (varied pair, centre, amplitude); the fixed variables sit at
# gamma = +-0.35 (legs swept back, away from the singular gamma1 = gamma2 = 0) and d = _D0
_LOOPS = (
    (("gamma1", "gamma2"), (0.35, -0.35), (0.2, 0.2)),
    (("gamma1", "gamma2"), (0.35, 0.35), (0.2, 0.2)),
    (("gamma1", "d1"), (0.35, _D0), (0.2, 0.05)),
    (("gamma2", "d2"), (-0.35, _D0), (0.2, 0.05)),
    (("d1", "d2"), (_D0, _D0), (0.05, 0.05)),
)
_FIXED = {"gamma1": 0.35, "d1": _D0, "gamma2": -0.35, "d2": _D0}
_NAMES = ("gamma1", "d1", "gamma2", "d2")


@dataclass(frozen=True)
class Seed:
    """A starting point and where it came from.

    Attributes
    ----------
    x : numpy.ndarray
        The parameters.
    source : str
        One line: which loop, its estimate, the scale applied.
    estimate : numpy.ndarray or None
        The geometric estimate of the seed's displacement per cycle (x, y, theta), if any.
    """

    x: np.ndarray
    source: str
    estimate: np.ndarray | None = None


def _estimates(robot: Robot) -> list[tuple[str, SinusoidalLoop, np.ndarray]]:
    out = []
    for vary, centre, amp in _LOOPS:
        fixed = {k: v for k, v in _FIXED.items() if k not in vary}
        sl = ShapeSlice(vary, tuple(fixed.items()))
        for sense, phase in (("+", (0.0, 0.5 * math.pi)), ("-", (0.0, -0.5 * math.pi))):
            loop = SinusoidalLoop(sl, centre, amp, phase)
            est = estimate_loop(robot, loop, n_t=32, n_s=4).total
            way = "forwards" if sense == "+" else "backwards"
            out.append((f"the {vary[0]}-{vary[1]} loop run {way}", loop, est))
    return out


def _loop_series(loop: SinusoidalLoop, scale: float) -> list[FourierSeries]:
    """gamma1, d1, gamma2, d2 of a slice loop with amplitudes times ``scale``."""
    vary = loop.shape_slice.vary
    out = []
    for name in _NAMES:
        if name in vary:
            k = vary.index(name)
            a, ph = loop.amplitude[k] * scale, loop.phase[k]
            # a sin(w t + ph) = a sin(ph) cos(w t) + a cos(ph) sin(w t)
            out.append(FourierSeries(loop.center[k], (a * math.sin(ph),), (a * math.cos(ph),)))
        else:
            out.append(FourierSeries(_FIXED[name]))
    return out


def geometric_seeds(robot: Robot, family: Type2Family, target: Target,
                    count: int = 3) -> list[Seed]:
    """The ``count`` elementary loops whose geometric estimates best match ``target``,
    scaled to its size.

    Parameters
    ----------
    robot : Robot
        The robot.
    family : Type2Family
        A two-blade family (its period is the loops').
    target : Target
        The displacement per cycle wanted.
    count : int, optional
        How many seeds.
    """
    w = np.array([1.0, 1.0, LENGTH_SCALE])
    goal = target.vector * w
    scored = []
    for label, loop, est in _estimates(robot):
        e = est * w
        n = float(np.linalg.norm(e))
        if n < 1e-9:
            continue
        scored.append((-float(goal @ e) / (n * float(np.linalg.norm(goal))), label, loop, est, n))
    scored.sort(key=lambda s: s[0])
    seeds = []
    for align, label, loop, est, n in scored[:count]:
        scale = float(np.clip(math.sqrt(target.size / n), 0.2, 2.5))
        series = _loop_series(loop, scale)
        x = family.clip(family.vector(series))
        seeds.append(Seed(x, f"{label} (estimate {np.round(est, 4).tolist()}, alignment "
                             f"{-align:.2f}), amplitude x{scale:.2f}", est * scale**2))
    return seeds
