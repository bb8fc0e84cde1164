"""Ask for a motion, get a gait: :func:`synthesize`.

The search, for one target and one family:

1. Starting points: the geometric seeds (two-blade families) or the family's own starts,
   each simulated; the best few go on.
2. Reach the target: SciPy's ``least_squares`` (trust-region reflective, within the
   parameters' bounds) on the residual of :mod:`.objective` plus a hinge on every hardware
   margin of :mod:`.limits`, with the Jacobian by forward differences, all of its
   columns simulated as one batch.
3. Choose among the gaits that reach it: steps along the cost's gradient projected onto
   the null space of the residual's Jacobian (and of the hardware margins that are nearly
   active), each followed by step 2 to return to the target exactly (a gradient-projection
   method with restoration). A step stands only if the target stays reached and the cost
   falls; if none does, the reached gait stands.

Why these optimisers: the problem is a smooth system of 3 to 6 equations in 12 or more
unknowns whose evaluations are exact simulations costing a few milliseconds; Gauss-Newton
with a trust region converges in a few Jacobians where a derivative-free simplex needs
hundreds of evaluations and stalls short of 1 % (``benchmarks/bench_synthesis.py``
measures both). SciPy's SLSQP was tried for the cost stage and failed: the periodicity
equations are rank-deficient (with both blades down one momentum carries them all), which
its least-squares subproblem does not survive; the projection works on the SVD's null
space and does not mind. docs/synthesis.md has the details and the limits.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .._validation import ParameterError, RollerbladerError, finite
from ..gaits import Gait
from ..model.robot import Robot
from .families import Family
from .families import family as make_family
from .limits import Limits, measure
from .objective import COSTS, Evaluation, Join, Objective
from .seed import Seed, geometric_seeds
from .target import LENGTH_SCALE, Target, size

DEFAULT_TOLERANCE = 1e-3   # relative error of the reached displacement accepted
_HINGE = 10.0              # weight of a broken margin in the residual [m per unit]
_FD_STEP = 1e-6
MAX_COST_STEPS = 8          # projected steps of the cost stage
TIME_BUDGET = 9.0           # wall seconds a search may take before its cost stage stops
PERIODIC_TOL = 1e-9         # m: change of body velocity over a cycle x T, two-blade gaits
SETTLED_TOL = 1e-6          # m: the same after SETTLE_CYCLES, gaits that lift blades


class UnreachableTarget(RollerbladerError):
    """The family has no gait that reaches the target within the limits.

    Parameters
    ----------
    message : str
        What was asked, and what came closest.
    closest : SynthesisResult
        The best gait found (it misses the target).
    """

    def __init__(self, message: str, closest: SynthesisResult):
        super().__init__(message)
        self.closest = closest


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """A synthesised gait and how it was found.

    Attributes
    ----------
    gait : Gait
        The gait.
    target : Target
        What was asked.
    family : Family
        Where it was searched.
    x : numpy.ndarray
        Its parameters (``family.names`` order).
    initial_velocity : numpy.ndarray or None
        For a periodic target of a family that lifts its blades: the body velocity
        (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]) at the start of the periodic orbit; None
        otherwise (the motion from rest is periodic).
    orbit_multiplier : float or None
        With ``initial_velocity``: the spectral radius of the cycle map's Jacobian at the
        orbit (d xi(T) / d xi0). Below 1 the orbit attracts, and a run from rest nearby
        settles onto it; above 1 a run must start on it to stay on it.
    achieved : numpy.ndarray
        The displacement per cycle the exact simulation gives (x [m], y [m], theta [rad]):
        periodic, or the mean of the first N cycles from rest (g with g^N the pose after N).
    error : numpy.ndarray
        ``achieved - target`` per component [m, m, rad].
    relative_error : float
        :func:`~rollerblader.synthesis.target.size` of the error over that of the target.
    periodicity : float
        Change of the body velocity over the measured cycle, times the period [m]
        (0: the motion repeats; NaN for a from-rest target).
    cost_name : str
        The cost chosen.
    cost : float
        Its value: energy [J per cycle], peak servo speed [fraction of allowed] or servo
        travel [rad per cycle].
    peak_servo_speed : float
        Fastest servo as a fraction of the allowed speed.
    servo_travel : float
        Angle the six servos turn through per cycle [rad].
    energy : float
        Work of the shape actuators over the measured cycle, both signs counted [J].
    simulations : int
        Exact simulations run.
    wall_time : float
        Wall time of the search [s].
    seed : str
        Where the search started.
    stages : tuple of str
        One line per stage of the search.
    """

    gait: Gait
    target: Target
    family: Family
    x: np.ndarray
    initial_velocity: np.ndarray | None
    orbit_multiplier: float | None
    achieved: np.ndarray
    error: np.ndarray
    relative_error: float
    periodicity: float
    cost_name: str
    cost: float
    peak_servo_speed: float
    servo_travel: float
    energy: float
    simulations: int
    wall_time: float
    seed: str
    stages: tuple[str, ...] = field(default=())

    @property
    def periodic(self) -> bool | None:
        """Whether the measured cycle repeats (None for a from-rest target)."""
        if self.target.from_rest is not None:
            return None
        return bool(self.periodicity <= 1e-6)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready report."""
        return {
            "target": self.target.to_dict(),
            "family": self.family.name,
            "order": getattr(self.family, "order", 1),
            "period": self.family.period,
            "achieved": dict(zip(("dx", "dy", "dtheta"), map(float, self.achieved),
                                 strict=True)),
            "error": dict(zip(("dx", "dy", "dtheta"), map(float, self.error), strict=True)),
            "relative_error": self.relative_error,
            "periodic": self.periodic,
            "periodicity_residual": None if math.isnan(self.periodicity)
            else self.periodicity,
            "cost": {"name": self.cost_name, "value": self.cost},
            "peak_servo_speed": self.peak_servo_speed,
            "servo_travel": self.servo_travel,
            "energy": self.energy,
            "simulations": self.simulations,
            "wall_time": self.wall_time,
            "seed": self.seed,
            "stages": list(self.stages),
            "parameters": dict(zip(self.family.names, map(float, self.x), strict=True)),
            "initial_velocity": None if self.initial_velocity is None
            else [float(v) for v in self.initial_velocity],
            "orbit_multiplier": self.orbit_multiplier,
        }

    def report(self) -> str:
        """A few lines for people."""
        t, a, e = self.target.vector, self.achieved, self.error
        mode = (f"first {self.target.from_rest} cycles from rest"
                if self.target.from_rest is not None else "periodic regime")
        rows = [f"target ({mode}): dx {t[0]:+.4f} m, dy {t[1]:+.4f} m, "
                f"dtheta {t[2]:+.4f} rad per cycle",
                f"achieved (exact simulation): dx {a[0]:+.4f} m, dy {a[1]:+.4f} m, "
                f"dtheta {a[2]:+.4f} rad",
                f"error: dx {e[0]:+.2e} m, dy {e[1]:+.2e} m, dtheta {e[2]:+.2e} rad "
                f"({100 * self.relative_error:.3g} % of the target)"]
        if self.target.from_rest is None:
            rows.append(f"periodic: {'yes' if self.periodic else 'no'} (body velocity "
                        f"change over a cycle x T: {self.periodicity:.1e} m)")
        if self.initial_velocity is not None:
            v, rho = self.initial_velocity, self.orbit_multiplier
            how = ("it attracts: runs nearby settle onto it" if rho < 1 else "it does not "
                   "attract: a run must start on it (simulate --initial-velocity) or use "
                   "--from-rest")
            rows.append(f"periodic orbit starts at body velocity ({v[0]:+.4f} m/s, "
                        f"{v[1]:+.4f} m/s, {v[2]:+.4f} rad/s); cycle-map multiplier "
                        f"{rho:.3g}: {how}")
        rows += [f"cost ({self.cost_name}): {self.cost:.4g}; peak servo speed "
                 f"{100 * self.peak_servo_speed:.0f} % of allowed, servo travel "
                 f"{self.servo_travel:.2f} rad, actuator work {self.energy:.3g} J per cycle",
                 f"family {self.family.name}"
                 + (f" order {self.family.order}" if hasattr(self.family, "order") else "")
                 + f", period {self.family.period:g} s; {self.simulations} simulations, "
                 f"{self.wall_time:.2f} s",
                 f"seed: {self.seed}"]
        return "\n".join(rows)


def synthesize(target: Target, family: Family | str = "type2", *, robot: Robot | None = None,
               order: int = 1, period: float = 1.0, cost: str = "energy",
               limits: Limits | None = None, seed: int = 0,
               tolerance: float = DEFAULT_TOLERANCE, workers: int | None = 1,
               client: Any = None, progress: Callable[[str], None] | None = None,
               start: np.ndarray | None = None, choose: bool = True,
               join: Join | None = None, initial_velocity: np.ndarray | None = None,
               time_budget: float = TIME_BUDGET) -> SynthesisResult:
    """Find a gait of ``family`` that moves ``robot`` by ``target`` per cycle.

    Parameters
    ----------
    target : Target
        The displacement per cycle (periodic, or over the first N cycles from rest).
    family : Family or str, optional
        A family, or its name (``type2``, ``type1``, ``mixed``) built with ``order`` and
        ``period``.
    robot : Robot, optional
        The robot (default: the reference robot).
    order : int, optional
        Fourier order K of a ``type2`` family named by string (K = 1: Eq. 18).
    period : float, optional
        The gait's period [s], for a family named by string.
    cost : {"energy", "servo-speed", "path-length"}
        What to minimise among the gaits that reach the target: the shape actuators' work
        per cycle (both signs) [J], the peak servo speed, or the servos' travel per cycle.
    limits : Limits, optional
        The prototype (default: the shipped leg, HS-805BB servos at 4.8 V).
    seed : int, optional
        Seed of the random perturbations of extra starting points (the result is
        deterministic for a given seed).
    tolerance : float, optional
        Largest accepted relative error of the achieved displacement (default 1e-3).
    workers : int or None, optional
        Worker processes for the candidates' simulations (1: this process, the fastest for
        the cheap two-blade runs; None: one per core via Dask).
    client : distributed.Client, optional
        An existing Dask client to run on (left open).
    progress : callable, optional
        Called with one line per stage.
    start : numpy.ndarray, optional
        A starting point to use instead of the seeds.
    choose : bool, optional
        Run the cost stage (default); False returns the first gait that reaches the target
        (a quick refinement from a good start).
    join : Join, optional
        Make the gait start (and, being periodic in shape, end) every cycle at this shape,
        with the shape rates zero there, so that gaits with the same join can follow one
        another at cycle boundaries (a controller's family). Two-blade families only.
    initial_velocity : numpy.ndarray, optional
        A periodic target of a two-blade family only: start the cycle from this body
        velocity (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]) and end it at rest, moving by
        the target on the way (a controller's correction of left-over momentum).
    time_budget : float, optional
        Wall seconds after which the cost stage stops (default 9 s).

    Returns
    -------
    SynthesisResult

    Raises
    ------
    UnreachableTarget
        No gait of the family reaches the target within the tolerance and the limits;
        the exception's message gives the closest displacement found.
    """
    wall0 = time.perf_counter()
    if not isinstance(target, Target):
        raise ParameterError("target", target, "a rollerblader.synthesis.Target")
    fam = make_family(family, order=order, period=period) if isinstance(family, str) \
        else family
    if not isinstance(fam, Family):
        raise ParameterError("family", family, "a family name or a synthesis Family")
    if cost not in COSTS:
        raise ParameterError("cost", cost, f"one of {', '.join(COSTS)}")
    tolerance = finite("tolerance", tolerance, low=1e-8, high=0.5)
    robot = robot or Robot()
    limits = limits or Limits()
    say = progress or (lambda line: None)
    obj = Objective(robot, fam, target, limits, cost, workers=workers, client=client,
                    join=join, initial_velocity=initial_velocity)
    stages: list[str] = []

    def note(line: str) -> None:
        stages.append(line)
        say(line)

    seeds = _starting_points(obj, robot, fam, target, seed, start)
    note(f"{len(seeds)} starting point(s); best: {seeds[0].source}")
    best: tuple[float, np.ndarray, Seed] | None = None
    for s in seeds:
        x = _reach(obj, s.x)
        err = _relative_error(obj, x)
        note(f"reached {100 * err:.3g} % from {s.source.split(' (')[0]}")
        if best is None or err < best[0]:
            best = (err, x, s)
        if err <= tolerance:
            break
    err, x, s = best
    if err <= tolerance and choose:
        x = _choose(obj, x, tolerance, note, wall0 + time_budget)
    result = _result(obj, x, s.source, wall0, stages)
    why = _shortfall(obj, x, tolerance)
    if why:
        a = result.achieved
        raise UnreachableTarget(
            f"the {fam.name} family cannot reach the target (dx {target.dx:g} m, dy "
            f"{target.dy:g} m, dtheta {target.dtheta:g} rad per cycle) within the limits: the "
            f"closest it came is dx {a[0]:.4f} m, dy {a[1]:.4f} m, dtheta {a[2]:.4f} rad "
            f"({why})", result)
    return result


def _starting_points(obj: Objective, robot: Robot, fam: Family, target: Target, seed: int,
                     start: np.ndarray | None) -> list[Seed]:
    if start is not None:
        x = np.asarray(start, dtype=float)
        if x.shape != (fam.size,):
            raise ParameterError("start", f"{x.size} values", f"{fam.size} (the {fam.name} "
                                 "family's parameters)")
        return [Seed(obj.start_vector(x), "the given start")]
    if fam.always_down and target.from_rest is None:
        seeds = geometric_seeds(robot, fam, target)  # (no orbit part: from rest)
    else:
        seeds = [Seed(x, f"the family's start {i}") for i, x in enumerate(fam.starts())]
        rng = np.random.default_rng(seed)
        lo, hi = fam.bounds
        base = seeds[0].x
        seeds += [Seed(fam.clip(base + 0.1 * (hi - lo) * rng.standard_normal(fam.size)),
                       f"a perturbed start {k} (seed {seed})") for k in range(2)]
        seeds = [Seed(obj.start_vector(s.x), s.source) for s in seeds]
        # rank by the residual of one batch of simulations
        evs = obj.evaluate([s.x for s in seeds])
        order = np.argsort([np.linalg.norm(e.residual) for e in evs], kind="stable")
        seeds = [seeds[i] for i in order]
    return seeds


def _penalised(obj: Objective, xs: list[np.ndarray]) -> list[np.ndarray]:
    evs = obj.evaluate(xs)
    return [np.concatenate([e.residual, _HINGE * np.minimum(obj.margins(x), 0.0)])
            for e, x in zip(evs, xs, strict=True)]


def _fd_points(obj: Objective, x: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    lo, hi = obj.bounds
    h = _FD_STEP * np.maximum(1.0, np.abs(x))
    h = np.where(x + h > hi, -h, h)  # step inwards at an upper bound
    pts = [x]
    for j in range(x.size):
        p = x.copy()
        p[j] += h[j]
        pts.append(p)
    return pts, h


def _reach(obj: Objective, x0: np.ndarray, max_nfev: int = 60) -> np.ndarray:
    """least_squares on the residual and the margins' hinges, from ``x0``."""
    lo, hi = obj.bounds

    def fun(x):
        return _penalised(obj, [x])[0]

    def jac(x):
        pts, h = _fd_points(obj, x)
        vals = _penalised(obj, pts)
        return np.stack([(v - vals[0]) / hj for v, hj in zip(vals[1:], h, strict=True)],
                        axis=1)

    x0 = np.clip(x0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), x_scale=(hi - lo) / 10,
                        xtol=1e-12, ftol=1e-14, gtol=1e-12, max_nfev=max_nfev)
    return sol.x


def _relative_error(obj: Objective, x: np.ndarray) -> float:
    """How far the gait at ``x`` misses: the size of the displacement error over the
    target's, or infinity if it fails any other test of :func:`_shortfall` (simulation,
    periodicity or rest at the end, join, hardware limits)."""
    if _shortfall(obj, x, math.inf):
        return math.inf
    e = obj.evaluate([x])[0]
    return size(e.achieved - obj.target.vector) / obj.target.size


def _shortfall(obj: Objective, x: np.ndarray, tolerance: float) -> str:
    """Why the gait at ``x`` does not do what was asked ("" if it does), each test named:
    the simulation, the displacement within ``tolerance`` (relative), periodicity (or
    rest at the end), the join, the hardware limits."""
    e = obj.evaluate([x])[0]
    if not e.ok:
        return f"its simulation failed: {e.message}"
    out = []
    err = size(e.achieved - obj.target.vector) / obj.target.size
    if err > tolerance:
        out.append(f"{100 * err:.1f} % off")
    per = float(np.linalg.norm(e.residual[obj.periodic_rows]))
    if obj.target.from_rest is None and per > _periodic_tol(obj):
        out.append(f"that motion is not periodic (body velocity change x T {per:.1e} m)"
                   if obj.initial_velocity is None else
                   f"it does not end at rest ({per:.1e} m)")
    j = float(np.linalg.norm(e.residual[obj.join_rows]))
    if j > PERIODIC_TOL:
        out.append(f"it misses the join by {j:.1e} m")
    try:
        m = measure(obj.gait(x), obj.limits, obj.family.always_down)
        broken = [n for n, v in zip(m.names, m.margins, strict=True) if v < -1e-9]
    except ParameterError as exc:
        broken = [str(exc)]
    if broken:
        out.append("it breaks " + ", ".join(broken))
    return "; ".join(out)


def _periodic_tol(obj: Objective) -> float:
    return PERIODIC_TOL if obj.family.always_down else SETTLED_TOL


def _jacobian(obj: Objective, x: np.ndarray, what: Callable[[np.ndarray], np.ndarray]
              ) -> np.ndarray:
    pts, h = _fd_points(obj, x)
    obj.evaluate(pts)  # one batch
    vals = [what(p) for p in pts]
    return np.stack([(v - vals[0]) / hj for v, hj in zip(vals[1:], h, strict=True)], axis=1)


def _choose(obj: Objective, x: np.ndarray, tolerance: float, note, deadline: float
            ) -> np.ndarray:
    """Lower the cost while keeping the target reached: steps along the cost's gradient
    projected onto the null space of the residual's Jacobian (and of the margins that are
    active), each followed by :func:`_reach` back onto the target; a step is kept only if
    the target stays reached and the cost falls. Keeps ``x`` if nothing is better."""
    lo, hi = obj.bounds
    span = hi - lo
    before = cost = obj.cost(x)
    steps = 0
    alpha = 0.05
    for _ in range(MAX_COST_STEPS):
        if time.perf_counter() > deadline:
            note("cost stage stopped: the search's time budget is spent")
            break
        J = _jacobian(obj, x, lambda p: obj.evaluate([p])[0].residual)
        g = _jacobian(obj, x, lambda p: np.array([obj.cost(p)]))[0]
        m = obj.margins(x)
        active = m < 0.02
        if active.any():
            J = np.vstack([J, _jacobian(obj, x, obj.margins)[active]])
        # work in scaled coordinates u = x / span so that the step is balanced
        Js, gs = J * span, g * span
        u, sv, vt = np.linalg.svd(Js, full_matrices=True)
        rank = int((sv > 1e-8 * sv.max()).sum()) if sv.size else 0
        null = vt[rank:]
        d = -(null.T @ (null @ gs))
        if np.linalg.norm(d) < 1e-12:
            break
        d /= np.linalg.norm(d)
        improved = False
        while alpha > 1e-3:
            y = _reach(obj, np.clip(x + alpha * d * span, lo, hi), max_nfev=8)
            c = obj.cost(y)
            if _relative_error(obj, y) <= tolerance and c < cost:
                x, improved = y, c < cost * (1 - 1e-3)
                cost = c
                steps += 1
                alpha = min(0.2, 2 * alpha)
                break
            alpha *= 0.5
        if not improved:
            break
    if cost < before:
        note(f"cost {obj.cost_name}: {before:.4g} -> {cost:.4g} in {steps} projected "
             "step(s) along the gaits that reach the target")
    else:
        note(f"cost {obj.cost_name}: {before:.4g}; no step along the gaits that reach the "
             "target lowers it")
    return x


def _multiplier(obj: Objective, x: np.ndarray) -> float:
    """Spectral radius of d xi(T) / d xi0 at an orbit (forward differences in xi0)."""
    n = obj.family.size
    T = obj.family.period
    w = np.array([1.0, 1.0, 1.0 / LENGTH_SCALE]) / T  # the residual's weights, undone
    pts = [x]
    for j in range(3):
        p = x.copy()
        p[n + j] += 1e-6 * max(1.0, abs(x[n + j]))
        pts.append(p)
    evs = obj.evaluate(pts)
    ends = [e.residual[obj.periodic_rows] * w + obj.start_velocity(p, obj.gait(p))
            for e, p in zip(evs, pts, strict=True)]
    M = np.stack([(ends[j + 1] - ends[0]) / (pts[j + 1][n + j] - x[n + j])
                  for j in range(3)], axis=1)
    return float(np.abs(np.linalg.eigvals(M)).max())


def _result(obj: Objective, x: np.ndarray, source: str, wall0: float,
            stages: list[str]) -> SynthesisResult:
    fam, target = obj.family, obj.target
    ev: Evaluation = obj.evaluate([x])[0]
    m = measure(obj.gait(x), obj.limits, fam.always_down)
    kind = (f"first {target.from_rest} cycles from rest" if target.from_rest is not None
            else "per cycle, periodic")
    desc = (f"synthesised {fam.name} gait: dx {target.dx:g} m, dy {target.dy:g} m, "
            f"dtheta {target.dtheta:g} rad ({kind})")
    gait = obj.gait(x, "synthesized", desc)
    achieved = ev.achieved
    err = achieved - target.vector
    periodicity = (float(np.linalg.norm(ev.residual[obj.periodic_rows])) if target.from_rest is None
                   else math.nan)
    return SynthesisResult(
        gait=gait, target=target, family=fam, x=fam.clip(x[:fam.size]),
        initial_velocity=obj.start_velocity(x, gait) if obj.orbit else None,
        orbit_multiplier=_multiplier(obj, x) if obj.orbit else None,
        achieved=achieved, error=err,
        relative_error=(size(err) / target.size) if ev.ok else math.inf,
        periodicity=periodicity, cost_name=obj.cost_name, cost=obj.cost(x),
        peak_servo_speed=m.peak_speed, servo_travel=m.travel, energy=ev.energy,
        simulations=obj.simulations, wall_time=time.perf_counter() - wall0, seed=source,
        stages=tuple(stages))
