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
from .cycle_map import CycleMap, multiplier_pairs
from .families import Family
from .families import family as make_family
from .limits import Limits, measure
from .objective import COSTS, Evaluation, Join, Objective
from .seed import Seed, geometric_seeds, global_starts
from .target import Target, size

DEFAULT_TOLERANCE = 1e-3   # relative error of the reached displacement accepted
_HINGE = 10.0              # weight of a broken margin in the residual [m per unit]
_FD_STEP = 1e-6
_RHO_FD_STEP = 1e-4        # relative step of the spectral radius' gradient (itself a
                           # difference quotient of simulations)
STABLE_RADIUS = 0.7        # an orbit's multipliers must be this far inside the unit circle
                           # (0.7^25 < 1e-3: settled to 0.1 % within 25 cycles)
PROBE_NFEV = 12            # evaluations of a first, brief reach from each start
REACH_NFEV = 60            # evaluations of a full reach
POLISHED = 2               # closest brief reaches polished by a full one
MAX_STARTS = 8             # ranked starting points the search may reach from
MAX_COST_STEPS = 8          # projected steps of the cost stage
DEFAULT_BUDGET = 1500       # simulations a search may run before it stops trying more
MIN_BUDGET = 50             # fewest a budget may allow (a few Jacobians)
MAX_BUDGET = 1_000_000
PERIODIC_TOL = 1e-9         # m: change of body velocity over a cycle x T, two-blade gaits
SETTLE_CHECK_CYCLES = 30    # cycles from rest a periodic result is checked over
SETTLE_RTOL = 0.01          # relative error within which a cycle counts as on the target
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
    stability : CycleMap or None
        The cycle map at the measured cycle's start state, linearised: its multipliers and
        stability margin (see :mod:`.cycle_map`); for a from-rest target at the rest start
        (how an error in that start grows over a cycle). None if it could not be computed
        (the gait did not simulate).
    settle_cycles : int or None
        Periodic targets: the cycles a run from rest takes before every later cycle, up to
        SETTLE_CHECK_CYCLES, moves by the target within 1 % (0: from its first cycle);
        None if it has not settled by then (or for a from-rest target).
    last_cycle : numpy.ndarray or None
        Periodic targets: the motion of cycle SETTLE_CHECK_CYCLES of that run from rest (x
        [m], y [m], theta [rad]).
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
    stability: CycleMap | None = None
    settle_cycles: int | None = None
    last_cycle: np.ndarray | None = None

    @property
    def attracting(self) -> bool | None:
        """Whether every cycle-map multiplier lies inside the unit circle (None: unknown)."""
        return None if self.stability is None else self.stability.attracting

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
            "multipliers": None if self.stability is None
            else multiplier_pairs(self.stability.multipliers),
            "spectral_radius": None if self.stability is None
            else self.stability.spectral_radius,
            "stability_margin": None if self.stability is None
            else self.stability.stability_margin,
            "attracting": self.attracting,
            "settle_cycles": self.settle_cycles,
            "settle_check_cycles": SETTLE_CHECK_CYCLES,
            "last_cycle": None if self.last_cycle is None
            else dict(zip(("dx", "dy", "dtheta"), map(float, self.last_cycle), strict=True)),
        }

    def report(self, timing: bool = True) -> str:
        """A few lines for people.

        Parameters
        ----------
        timing : bool, optional
            Include the search's wall time (False for a file's header, which must be the
            same on every machine).
        """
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
            v = self.initial_velocity
            rows.append(f"periodic orbit starts at body velocity ({v[0]:+.4f} m/s, "
                        f"{v[1]:+.4f} m/s, {v[2]:+.4f} rad/s)")
        rows += self._stability_rows()
        rows += [f"cost ({self.cost_name}): {self.cost:.4g}; peak servo speed "
                 f"{100 * self.peak_servo_speed:.0f} % of allowed, servo travel "
                 f"{self.servo_travel:.2f} rad, actuator work {self.energy:.3g} J per cycle",
                 f"family {self.family.name}"
                 + (f" order {self.family.order}" if hasattr(self.family, "order") else "")
                 + f", period {self.family.period:g} s; {self.simulations} simulations"
                 + (f", {self.wall_time:.2f} s" if timing else ""),
                 f"seed: {self.seed}"]
        return "\n".join(rows)

    def _stability_rows(self) -> list[str]:
        st = self.stability
        rows = []
        if st is not None:
            mods = ", ".join(f"{abs(m):.3g}" for m in st.multipliers)
            where = ("at the orbit" if self.target.from_rest is None
                     else "at the rest start")
            how = ("every one inside the unit circle: the orbit attracts" if st.attracting
                   else "not all inside the unit circle: the orbit does not attract")
            if self.target.from_rest is not None:
                how = ("errors in the start shrink over a cycle" if st.attracting
                       else "errors in the start grow over a cycle")
            rows.append(f"cycle map {where}: multipliers of modulus {mods}; {how} "
                        f"(stability margin {st.stability_margin:+.3g})")
        if self.target.from_rest is None and self.last_cycle is not None:
            n = SETTLE_CHECK_CYCLES
            c = self.last_cycle
            if self.settle_cycles is None:
                rows.append(f"from rest: not on the target by cycle {n} (cycle {n} moves "
                            f"dx {c[0]:+.4f} m, dy {c[1]:+.4f} m, dtheta {c[2]:+.4f} rad); "
                            "start on the orbit (simulate --initial-velocity) or use "
                            "--from-rest")
            elif self.settle_cycles == 0:
                rows.append(f"from rest: every one of {n} cycles moves by the target "
                            "within 1 % (a run from rest starts on the orbit)")
            else:
                rows.append(f"from rest: settles onto the orbit; every cycle after cycle "
                            f"{self.settle_cycles} (checked to {n}) moves by the target "
                            "within 1 %")
        return rows


def synthesize(target: Target, family: Family | str = "type2", *, robot: Robot | None = None,
               order: int = 1, period: float = 1.0, cost: str = "energy",
               limits: Limits | None = None, seed: int = 0,
               tolerance: float = DEFAULT_TOLERANCE, workers: int | None = 1,
               client: Any = None, progress: Callable[[str], None] | None = None,
               start: np.ndarray | None = None, choose: bool = True,
               join: Join | None = None, initial_velocity: np.ndarray | None = None,
               budget: int = DEFAULT_BUDGET, check: bool = True) -> SynthesisResult:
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
    budget : int, optional
        Simulations the search may run (default 1500, at least 50): no further starting
        point is tried, and no further step of the cost stage taken, once the search has
        run that many. A count, not a time, so that the same call gives the same gait on
        any machine and under any load.
    check : bool, optional
        Compute the result's cycle map and, for a periodic target, simulate
        SETTLE_CHECK_CYCLES cycles from rest (default). False leaves ``stability``,
        ``settle_cycles`` and ``last_cycle`` None (a controller's quick refinement).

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
    budget = check_budget(budget)
    robot = robot or Robot()
    limits = limits or Limits()
    say = progress or (lambda line: None)
    obj = Objective(robot, fam, target, limits, cost, workers=workers, client=client,
                    join=join, initial_velocity=initial_velocity)
    stages: list[str] = []

    def note(line: str) -> None:
        stages.append(line)
        say(line)

    seeds, ranked = _starting_points(obj, robot, fam, target, seed, start)
    note(f"{ranked} starting point(s) ranked by one batch of simulations" if ranked > 1
         else "1 starting point")
    note(f"trying the best {len(seeds)}; best: {_short(seeds[0].source)}" if ranked > 1
         else f"from {_short(seeds[0].source)}")
    # reach the target from the seeds, best first, each briefly (an orbit must also
    # attract); then, if none got there, polish the closest ones
    best: tuple[tuple[int, float], np.ndarray, Seed] | None = None
    probes: list[tuple[float, np.ndarray, Seed]] = []

    def attempt(x: np.ndarray, s: Seed, full: bool) -> bool:
        nonlocal best
        x = _reach(obj, x, max_nfev=REACH_NFEV if full else PROBE_NFEV)
        why = _shortfall(obj, x, tolerance)
        err = _relative_error(obj, x)
        rank: tuple[int, float] = (0 if not why else 1, err)
        if why:
            probes.append((float(np.linalg.norm(_penalised(obj, [x])[0])), x, s))
            if full:
                note(f"from {_short(s.source)}, polished: not reached ({why})")
        elif obj.orbit:
            rho = obj.stability(x).spectral_radius
            rank = (0, rho)
            note(f"from {_short(s.source)}: reached (error {100 * err:.2g} % of the target)"
                 f"; the orbit's cycle-map multipliers reach {rho:.3g} in modulus")
        else:
            note(f"from {_short(s.source)}: reached (error {100 * err:.2g} % of the target)")
        if best is None or rank < best[0]:
            best = (rank, x, s)
        return not why and (not obj.orbit or rank[1] <= STABLE_RADIUS)

    for k, s in enumerate(seeds):
        if k and obj.simulations >= budget:
            note(f"no more starting points tried: the search has run {obj.simulations} "
                 f"simulations, its budget is {budget}")
            break
        if attempt(s.x, s, full=start is not None):
            break
    if best[0][0] != 0 and start is None:
        probes.sort(key=lambda p: p[0])
        note(f"not reached in {PROBE_NFEV} evaluations from any of {len(probes)} starting "
             f"point(s): polishing the {min(POLISHED, len(probes))} closest")
        for _, x, s in probes[:POLISHED]:
            if attempt(x, s, full=True) or obj.simulations >= budget:
                break
    rank, x, s = best
    reached = rank[0] == 0
    if reached and obj.orbit and rank[1] > STABLE_RADIUS:
        x = _descend(obj, x, tolerance, note, budget, stage="stability")
    if reached and choose:
        x = _descend(obj, x, tolerance, note, budget, stage="cost")
    result = _result(obj, x, s.source, wall0, stages, check)
    why = _shortfall(obj, x, tolerance)
    if why:
        a = result.achieved
        raise UnreachableTarget(
            f"the {fam.name} family cannot reach the target (dx {target.dx:g} m, dy "
            f"{target.dy:g} m, dtheta {target.dtheta:g} rad per cycle) within the limits: the "
            f"closest it came is dx {a[0]:.4f} m, dy {a[1]:.4f} m, dtheta {a[2]:.4f} rad "
            f"({why})", result)
    return result


def check_budget(budget: Any, name: str = "budget") -> int:
    """``budget`` as a whole number of simulations, or a ParameterError naming ``name``.

    Parameters
    ----------
    budget : int
        Simulations a search may run, MIN_BUDGET..MAX_BUDGET.
    name : str, optional
        The field's name in the message (the CLI passes its flag).
    """
    allowed = (f"a whole number of simulations {MIN_BUDGET}..{MAX_BUDGET} (a count, not "
               "seconds)")
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)):
        if isinstance(budget, float) and budget.is_integer():
            budget = int(budget)
        else:
            raise ParameterError(name, budget, allowed)
    if not MIN_BUDGET <= budget <= MAX_BUDGET:
        raise ParameterError(name, budget, allowed)
    return int(budget)


def _short(source: str) -> str:
    """A seed's name without its parenthesised details."""
    return source.split(" (")[0]


def _starting_points(obj: Objective, robot: Robot, fam: Family, target: Target, seed: int,
                     start: np.ndarray | None) -> tuple[list[Seed], int]:
    if start is not None:
        x = np.asarray(start, dtype=float)
        if x.shape != (fam.size,):
            raise ParameterError("start", f"{x.size} values", f"{fam.size} (the {fam.name} "
                                 "family's parameters)")
        return [Seed(obj.start_vector(x), "the given start")], 1
    seeds = [Seed(x, f"the family's start {i}") for i, x in enumerate(fam.starts())]
    if fam.always_down and target.from_rest is None:
        seeds = geometric_seeds(robot, fam, target) + seeds
    rng = np.random.default_rng(seed)
    lo, hi = fam.bounds
    base = seeds[0].x
    seeds += [Seed(fam.clip(base + 0.1 * (hi - lo) * rng.standard_normal(fam.size)),
                   f"a perturbed start {k} (seed {seed})") for k in range(2)]
    seeds += global_starts(fam, seed)
    seeds = [Seed(obj.start_vector(s.x), s.source) for s in seeds if _buildable(fam, s.x)]
    # rank by the residual and the broken margins of one batch of simulations
    vals = _penalised(obj, [s.x for s in seeds])
    order = np.argsort([np.linalg.norm(v) for v in vals], kind="stable")
    return [seeds[i] for i in order[:MAX_STARTS]], len(seeds)


def _buildable(fam: Family, x: np.ndarray) -> bool:
    """Whether ``x`` (clipped to the bounds) is a gait: within the legs' reach and angles."""
    try:
        fam.gait(fam.clip(x))
    except ParameterError:
        return False
    return True


def _penalised(obj: Objective, xs: list[np.ndarray]) -> list[np.ndarray]:
    evs = obj.evaluate(xs)
    return [np.concatenate([e.residual, _HINGE * np.minimum(obj.margins(x), 0.0)])
            for e, x in zip(evs, xs, strict=True)]


def fd_points(obj: Objective, x: np.ndarray, step: float = 1e-6
              ) -> tuple[list[np.ndarray], np.ndarray]:
    """The points of a forward-difference Jacobian at ``x``: ``x`` itself, then ``x`` with
    one parameter moved at a time, inwards at an upper bound.

    Parameters
    ----------
    obj : Objective
        Whose bounds apply.
    x : numpy.ndarray
        The search vector.
    step : float, optional
        Relative step (times max(1, |x_j|)) [units of each parameter].

    Returns
    -------
    points : list of numpy.ndarray
        ``x`` and the ``x.size`` moved points.
    h : numpy.ndarray
        The signed step of each.
    """
    lo, hi = obj.bounds
    h = step * np.maximum(1.0, np.abs(x))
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
        pts, h = fd_points(obj, x)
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


def _jacobian(obj: Objective, x: np.ndarray, what: Callable[[np.ndarray], np.ndarray],
              step: float = _FD_STEP) -> np.ndarray:
    pts, h = fd_points(obj, x, step)
    obj.evaluate(pts)  # one batch
    vals = [what(p) for p in pts]
    return np.stack([(v - vals[0]) / hj for v, hj in zip(vals[1:], h, strict=True)], axis=1)


def _descend(obj: Objective, x: np.ndarray, tolerance: float, note, budget: int,
             stage: str) -> np.ndarray:
    """Lower a figure of merit while keeping the target reached: steps along its gradient
    projected onto the null space of the residual's Jacobian (and of the margins that are
    active), each followed by :func:`_reach` back onto the target; a step is kept only if
    the target stays reached and the figure falls. Keeps ``x`` if nothing is better.

    ``stage`` "cost": the chosen cost (an orbit's spectral radius must stay at or below
    STABLE_RADIUS if it is there, or not grow); "stability": an orbit's spectral radius,
    until it is at or below STABLE_RADIUS. Stops after MAX_COST_STEPS steps, when no step
    helps, or once the search has run ``budget`` simulations."""
    lo, hi = obj.bounds
    span = hi - lo
    stable = stage == "stability"
    name = "spectral radius of the cycle map" if stable else f"cost {obj.cost_name}"

    def merit(p: np.ndarray) -> float:
        return obj.stability(p).spectral_radius if stable else obj.cost(p)

    limit = math.inf
    if obj.orbit and not stable:
        limit = max(STABLE_RADIUS, obj.stability(x).spectral_radius)
    fd = _RHO_FD_STEP if stable else _FD_STEP
    before = value = merit(x)
    steps = 0
    alpha = 0.05
    spent = False
    for _ in range(MAX_COST_STEPS * (2 if stable else 1)):
        if stable and value <= STABLE_RADIUS:
            break
        if obj.simulations >= budget:
            spent = True
            break
        J = _jacobian(obj, x, lambda p: obj.evaluate([p])[0].residual)
        g = _jacobian(obj, x, lambda p: np.array([merit(p)]), fd)[0]
        m = obj.margins(x)
        active = m < 0.02
        if active.any():
            J = np.vstack([J, _jacobian(obj, x, obj.margins)[active]])
        # work in scaled coordinates u = x / span so that the step is balanced
        Js, gs = J * span, g * span
        _, sv, vt = np.linalg.svd(Js, full_matrices=True)
        rank = int((sv > 1e-8 * sv.max()).sum()) if sv.size else 0
        null = vt[rank:]
        d = -(null.T @ (null @ gs))
        if np.linalg.norm(d) < 1e-12:
            break
        d /= np.linalg.norm(d)
        improved = False
        while alpha > 1e-3:
            y = _reach(obj, np.clip(x + alpha * d * span, lo, hi), max_nfev=8)
            if _relative_error(obj, y) <= tolerance:
                c = merit(y)
                if c < value and (stable or not obj.orbit
                                  or obj.stability(y).spectral_radius <= limit):
                    x, improved = y, c < value * (1 - 1e-3)
                    value = c
                    steps += 1
                    alpha = min(0.2, 2 * alpha)
                    break
            alpha *= 0.5
        if not improved:
            break
    why = (f"; then stopped: the search has run {obj.simulations} simulations, its budget "
           f"is {budget}" if spent else "")
    if steps:
        note(f"{name}: {before:.4g} -> {value:.4g} in {steps} projected step(s) along the "
             f"gaits that reach the target{why}")
    elif spent:
        note(f"{name}: {before:.4g}, unchanged: the search had run {obj.simulations} "
             f"simulations, its budget is {budget}, before a step could be tried")
    else:
        note(f"{name}: {before:.4g}; no step along the gaits that reach the target "
             "lowers it")
    return x


def _result(obj: Objective, x: np.ndarray, source: str, wall0: float,
            stages: list[str], check: bool = True) -> SynthesisResult:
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
    st = obj.stability(x) if ev.ok and (check or obj.orbit) else None
    settle, last = (_settling(obj, x) if target.from_rest is None and ev.ok and check
                    else (None, None))
    periodicity = (float(np.linalg.norm(ev.residual[obj.periodic_rows])) if target.from_rest is None
                   else math.nan)
    return SynthesisResult(
        gait=gait, target=target, family=fam, x=fam.clip(x[:fam.size]),
        initial_velocity=obj.start_velocity(x, gait) if obj.orbit else None,
        orbit_multiplier=st.spectral_radius if obj.orbit and st is not None else None,
        achieved=achieved, error=err,
        relative_error=(size(err) / target.size) if ev.ok else math.inf,
        periodicity=periodicity, cost_name=obj.cost_name, cost=obj.cost(x),
        peak_servo_speed=m.peak_speed, servo_travel=m.travel, energy=ev.energy,
        simulations=obj.simulations, wall_time=time.perf_counter() - wall0, seed=source,
        stages=tuple(stages), stability=st, settle_cycles=settle, last_cycle=last)


def _settling(obj: Objective, x: np.ndarray) -> tuple[int | None, np.ndarray | None]:
    """A run from rest over SETTLE_CHECK_CYCLES cycles: after how many cycles every later
    one moves by the target within SETTLE_RTOL (None: not by then), and its last cycle."""
    from ..simulation.batch import simulate_many

    run = simulate_many(obj.robot, [obj.gait(x)], workers=1, cycles=SETTLE_CHECK_CYCLES,
                        rate=4.0 / obj.family.period)[0]
    obj.simulations += 1
    if not run.success:
        return None, None
    disp = run.cycle_displacements()
    off = [size(d - obj.target.vector) / obj.target.size > SETTLE_RTOL for d in disp]
    if off[-1]:
        return None, disp[-1]
    bad = [k for k, o in enumerate(off) if o]
    return (bad[-1] + 1 if bad else 0), disp[-1]
