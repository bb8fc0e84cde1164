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
from dataclasses import dataclass, replace
from itertools import product

import numpy as np

from ..gaits import FourierSeries
from ..geometry import ShapeSlice, SinusoidalLoop, estimate_loop
from ..model.robot import Robot
from .families import Family, Type1Family, Type2Family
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


SCALES = (0.5, 1.0)            # amplitude factors of the built-in type2 gaits as starts
STROKES = (0.5, 1.0, 1.5)      # stroke factors of the built-in type1 gaits as starts
PHASES = (0.0, 0.25, 0.5, 0.75)  # time shifts of the built-in gaits as starts [periods]
TURNED = 0.1                   # rad: both legs' angle offsets of the turned variants
_VARIANT = {False: "", None: ", legs turned 0.1 rad"}
RANDOM_STARTS = 6              # uniform random starts in the family's bounds


def global_starts(family: Family, seed: int) -> list[Seed]:
    """Starting points spread over the family: the built-in gaits of the family scaled
    (type2: amplitudes x SCALES, shifted by PHASES of a period, as they are and with both
    legs turned by TURNED, and mirrored; type1: strokes x STROKES, legs swept back or
    forward, the right leg a quarter, half or three quarters of a period later), and
    RANDOM_STARTS uniform random points within the bounds (from ``seed``). They are meant
    to be simulated as one batch and ranked.

    Parameters
    ----------
    family : Family
        The family (its period is the starts').
    seed : int
        Seed of the random starts.
    """
    from ..gaits import get_gait

    out: list[Seed] = []
    if isinstance(family, Type2Family):
        for name, variants in (("symmetric", (False, None)), ("antisymmetric", (False, None)),
                               ("asymmetric", (False,))):
            base = get_gait(name)
            for back, mirrored in product(variants, (False, True)):
                if mirrored and name == "symmetric" and back is False:
                    continue  # its own mirror image
                g = base.mirrored() if mirrored else base
                for scale, shift in product(SCALES, PHASES):
                    series = [_sinusoid_series(s, scale, shift) for leg in (g.left, g.right)
                              for s in (leg.gamma, leg.d)]
                    if back is None:  # both legs turned a little: clear of gamma1 = gamma2 = 0
                        series[0] = replace(series[0], offset=series[0].offset + TURNED)
                        series[2] = replace(series[2], offset=series[2].offset + TURNED)
                    out.append(Seed(family.clip(family.vector(series)),
                                    f"{name}{' mirrored' if mirrored else ''} x{scale:g}, "
                                    f"shifted {shift:g} T{_VARIANT[back]}"))
    elif isinstance(family, Type1Family):
        for k, x in enumerate(family.starts()):
            for scale in STROKES:
                for sign in (1.0, -1.0):
                    for offset in (0.25, 0.5, 0.75):
                        y = np.array(x, dtype=float)
                        for i in (0, 5):
                            y[i + 2] = y[i + 1] + scale * (y[i + 2] - y[i + 1])
                            y[i] *= sign
                        y[10] = offset
                        out.append(Seed(family.clip(y), f"GAIT {2 - k} strokes x{scale:g}"
                                        f"{', legs swept forward' if sign < 0 else ''}, "
                                        f"right leg {offset:g} T later"))
    rng = np.random.default_rng(seed)
    lo, hi = family.bounds
    out += [Seed(lo + (hi - lo) * rng.random(family.size), f"random start {k} (seed {seed})")
            for k in range(RANDOM_STARTS)]
    return out


def _sinusoid_series(s, scale: float, shift: float) -> FourierSeries:
    """A sinusoid ``offset + a sin(2 pi t / T + phase)`` with ``a`` times ``scale``,
    delayed by ``shift`` periods, as a Fourier series of order 1."""
    a = s.amplitude * scale
    ph = s.phase - 2.0 * math.pi * shift
    return FourierSeries(s.offset, (a * math.sin(ph),), (a * math.cos(ph),))
