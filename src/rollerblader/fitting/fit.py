"""Fit the plant's parameters to a tracked experiment by least squares.

The plant is ``simulate(robot, follow(gait, servos).gait)``: the robot and the servo
model through which the gait is commanded (:class:`~.parameters.Plant`). The chosen
parameters (:data:`~.parameters.PARAMETERS`) are varied so that the simulated path and
heading come as close as possible to the experiment's, aligned as ``compare`` aligns them
(:func:`~rollerblader.tracking.compare.compare`, called for every trial plant):

1. The plant as given is simulated and compared with the experiment; that comparison
   estimates the time offset and the 90-degree heading branch, which are then held
   fixed (they are properties of the recording, not of the plant).
2. For each trial plant the experiment is aligned to the simulation (``align="best"``
   by default: the rigid motion that brings the whole run closest; ``"start"``: the
   start only, as ``compare``'s default) and the residuals are, at every experiment
   sample in the simulated time, the position gap (x, y) [m] and the heading gap times
   ``length_scale`` [m] (the same weighting the alignment uses).
3. :func:`scipy.optimize.least_squares` (trust-region reflective, within each
   parameter's bounds) minimises their sum of squares; the Jacobian is a forward
   difference with steps of 1e-4 of each parameter's span (central at the optimum).
   These runs take the servos' response re-splined on a few knots per cycle
   (:func:`_coarse`: a knot is a piece, and a piece of the slip plant costs a SciPy
   start-up); the final run at the optimum is at the full representation again.

Friction. A run in which no holding blade slides does not depend on ``mu``. So ``mu``
starts just below the friction the start plant needs (when the robot as given has none
in bounds), the optimiser varies 1/mu, a fit that stops where no holding blade slides
tries mu below (:func:`_restart_below`), and if it still stops there the data bound mu
from below only: :func:`_lower_bound` (docs/fitting.md, Friction and rolling
resistance).

Uncertainties and identifiability
---------------------------------
At the optimum, with J the Jacobian and W the residuals' variances (one for the position
residuals, one for the heading residuals, each estimated from the residuals themselves,
sum r^2 / (n - p) of its kind: a tracker measures positions and headings with different
accuracy), the covariance is the sandwich (J^T J)^-1 J^T W J (J^T J)^-1 (which is
s^2 (J^T J)^-1 when the two variances are equal). It is computed from the singular value
decomposition of J with its columns scaled by each parameter's span: a direction along which the standard
uncertainty exceeds half a span (or whose singular value is below 1e-7 of the largest,
numerically zero) is *undetermined*; the parameters with weight in it are reported as
undetermined (their values are where the optimiser stopped, not estimates, and they get
no uncertainty), and the direction is reported as the combination the data cannot fix
(e.g. every mass scaled together: the motion depends only on mass ratios). The standard
uncertainties assume residuals independent from sample to sample (a tracking error that
is white from frame to frame); a model that cannot reproduce the experiment makes them too
small, which a large RMS gap after the fit shows.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite
from ..gaits import Gait, load_gait
from ..hardware.servo_model import ServoDynamics, follow
from ..model.robot import Robot
from ..tracking.compare import CompareOptions, Comparison, compare
from ..tracking.experiment import Experiment, read_experiment
from .parameters import Plant, get_parameters

UNDETERMINED = 0.5     # standard uncertainty above this fraction of a span: undetermined
RCOND = 1e-7           # singular values below this fraction of the largest: zero
WEIGHT = 0.05          # a parameter with more weight than this in an undetermined direction
STEP = 1e-4            # finite-difference step, as a fraction of the parameter's span
TOLERANCE = 1e-6       # optimiser's ftol and xtol: far below the values' uncertainties
CORRELATED = 0.95      # |correlation| above this is reported
MU_START = 0.9         # mu starts at this fraction of the friction the start plant needs
BOUND_SIGMAS = 3.0     # a one-sided bound: where chi^2 has risen by this squared
RESTART_FRACTIONS = (0.9, 0.7, 0.5, 0.35, 0.25)   # of the friction needed, tried below
MU_MIN = 1e-3          # the optimiser's mu stays above this (it varies 1/mu)
OFFSET_MARGIN = 0.2    # the fitted time offset stays within this many periods of compare's
#                        estimate (a periodic gait's motion repeats every period, a symmetric
#                        one's every half period: the fit must not wander to the next copy)
OFFSET_SPAN = 0.1      # plausible range of the time offset's correction [s]


@dataclass(frozen=True, eq=False)
class FitResult:
    """What :func:`fit` found. Lengths in m, angles in rad, times in s.

    Attributes
    ----------
    names : tuple of str
        The fitted values' names (``lag``, ``leg_gain.left``, ``leg_gain.right``).
    units : tuple of str
        Their units.
    values : numpy.ndarray
        The fitted values [units].
    start : numpy.ndarray
        Where the fit started [units].
    given : numpy.ndarray
        The values of the plant as given, before fitting [units].
    uncertainty : tuple of (float or None)
        Standard uncertainty of each value [units]; None where undetermined.
    determined : tuple of bool
        Whether the data determine each value.
    undetermined : tuple of str
        Each combination of parameters the data cannot determine, in words.
    correlation : numpy.ndarray
        (p, p) correlation matrix of the determined values (NaN for undetermined ones).
    singular_values : numpy.ndarray
        Of the Jacobian with its columns scaled by the parameters' spans [m].
    rms_before, rms_after : (float, float)
        RMS position gap [m] and RMS heading gap [rad] over the samples compared, with the
        plant as given and as fitted.
    residual_sigma : float
        s, the residuals' standard deviation at the optimum [m].
    samples : int
        Experiment samples compared (3 residuals each).
    time_offset : float
        The experiment's time offset (experiment time + offset = simulation time) [s].
    branch_offset : float
        Added to the experiment's heading (the square marker's 90-degree symmetry) [rad].
    cycles : float
        Gait cycles simulated per run (``simulate --cycles``).
    rate : float
        Output rate of each run [Hz].
    simulations : int
        Simulations run.
    wall_time : float
        Wall time of the whole fit [s].
    success : bool
        Whether the optimiser reports convergence.
    message : str
        The optimiser's message.
    gait : str
        The commanded gait's name.
    plant, given_plant : Plant
        The fitted plant and the plant as given.
    notes : tuple of str
        What the first comparison found worth saying (an ambiguous time offset, gaps in
        the experiment, ...).
    representation_gap : float
        Largest change of a residual [m] when the fitted plant's servo response is
        represented as ``simulate --servo-model`` does instead of re-splined as in the
        optimiser's runs (0 when the servos need no spline).
    lower_bounds : mapping of str to float
        A lower bound [its unit] for a value the data bound from one side only: ``mu``
        when no holding blade slips in the fitted run (3 standard deviations,
        :func:`_lower_bound`).
    mu_needed : float or None
        When ``mu`` is fitted and no blade that holds slips in the fitted run: the largest
        ratio of a holding blade's lateral force to its normal load over the run, the
        least mu at which no holding blade slides (a larger mu changes the path only
        through the brief slide, about 1/mu long, of a landing blade; not at all on a
        gait without touchdowns); else None.
    before, after : Comparison
        The comparisons of the experiment with the plant as given and as fitted.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray
    start: np.ndarray
    given: np.ndarray
    uncertainty: tuple[float | None, ...]
    determined: tuple[bool, ...]
    undetermined: tuple[str, ...]
    correlation: np.ndarray
    singular_values: np.ndarray
    rms_before: tuple[float, float]
    rms_after: tuple[float, float]
    residual_sigma: float
    samples: int
    time_offset: float
    branch_offset: float
    cycles: float
    rate: float
    simulations: int
    wall_time: float
    success: bool
    message: str
    gait: str
    plant: Plant = field(repr=False)
    given_plant: Plant = field(repr=False)
    notes: tuple[str, ...] = ()
    representation_gap: float = 0.0
    lower_bounds: Mapping[str, float] = field(default_factory=dict)
    mu_needed: float | None = None
    before: Comparison | None = field(default=None, repr=False)
    after: Comparison | None = field(default=None, repr=False)

    @property
    def robot(self) -> Robot:
        """The fitted robot."""
        return self.plant.robot

    @property
    def servos(self) -> ServoDynamics:
        """The fitted servo model."""
        return self.plant.servos

    def value(self, name: str) -> float:
        """One fitted value by name (``lag``, ``leg_gain.left``) [its unit].

        Parameters
        ----------
        name : str
            The value's name, one of :attr:`names`.
        """
        if name not in self.names:
            raise ParameterError("name", name, f"one of {list(self.names)}")
        return float(self.values[self.names.index(name)])

    def to_dict(self) -> dict[str, Any]:
        """Every figure, JSON-ready (what ``fit --json`` writes; units in the key names:
        ``_m`` [m], ``_rad`` [rad], ``_s`` [s]; each parameter's own unit under
        ``unit``). Strict JSON: an infinite value (a servo without a rate limit) is
        ``None``."""
        corr = [[None if not math.isfinite(c) else float(c) for c in row]
                for row in self.correlation]
        return _strict({
            "gait": self.gait,
            "parameters": {
                n: {"value": float(v), "uncertainty": u, "determined": d, "unit": un,
                    "start": float(s), "given": float(g)}
                for n, v, u, d, un, s, g in zip(self.names, self.values, self.uncertainty,
                                                self.determined, self.units, self.start,
                                                self.given, strict=True)},
            "undetermined": list(self.undetermined),
            "correlation": corr,
            "singular_values_m": [float(s) for s in self.singular_values],
            "rms_position_before_m": self.rms_before[0],
            "rms_heading_before_rad": self.rms_before[1],
            "rms_position_after_m": self.rms_after[0],
            "rms_heading_after_rad": self.rms_after[1],
            "residual_sigma_m": self.residual_sigma,
            "samples": self.samples,
            "time_offset_s": self.time_offset,
            "branch_offset_rad": self.branch_offset,
            "cycles": self.cycles,
            "rate_hz": self.rate,
            "simulations": self.simulations,
            "wall_time_s": self.wall_time,
            "success": self.success,
            "message": self.message,
            "notes": list(self.notes),
            "representation_gap_m": self.representation_gap,
            "lower_bounds": dict(self.lower_bounds),
            "mu_needed": self.mu_needed,
            "robot": self.plant.robot.to_dict(),
            "servos": self.plant.servos.to_dict(),
        })

    def report(self) -> str:
        """A table for the terminal (also ``str(result)``)."""
        w = max(len(n) for n in self.names)
        lines = [f"fit of gait {self.gait!r}: {len(self.names)} value(s) to {self.samples} "
                 f"samples, {self.simulations} simulations, {self.wall_time:.1f} s"
                 + ("" if self.success else f" (NOT CONVERGED: {self.message})")]
        for n, v, u, un, g in zip(self.names, self.values, self.uncertainty, self.units,
                                  self.given, strict=True):
            unit = "" if un == "1" else f" {un}"
            if u is None:
                lines.append(f"  {n:<{w}}  undetermined by the data (optimiser stopped at "
                             f"{v:.4g}{unit})")
            else:
                was = "compare's estimate" if n == "time_offset" else "given"
                lines.append(f"  {n:<{w}}  {v:.4g} +- {u:.2g}{unit}  ({was} {g:.4g})")
        for text in self.undetermined:
            lines.append(f"  undetermined: {text}")
        if "mu" in self.lower_bounds:
            b = self.lower_bounds["mu"]
            lines.append(f"  mu >= {b:.3g} (3 sigma; the other values refitted to first "
                         "order): no holding blade slips in the fitted run" + (
                             "" if self.mu_needed is None else
                             f", which needs mu >= {self.mu_needed:.3g}; a larger mu "
                             "changes only the brief slides of landing blades"))
        p = len(self.names)
        for i in range(p):
            for j in range(i + 1, p):
                c = self.correlation[i, j]
                if math.isfinite(c) and abs(c) > CORRELATED:
                    lines.append(f"  {self.names[i]} and {self.names[j]} correlated "
                                 f"({c:+.3f}): the data fix mainly a combination")
        b, a = self.rms_before, self.rms_after
        lines += [f"RMS gap before   {100 * b[0]:.2f} cm, heading {math.degrees(b[1]):.2f} deg",
                  f"RMS gap after    {100 * a[0]:.2f} cm, heading {math.degrees(a[1]):.2f} deg",
                  f"time offset      {self.time_offset:+.3f} s ("
                  + ("fitted, from compare's estimate" if "time_offset" in self.names
                     else "given") + f"); {self.cycles:.6g} cycles per run at "
                  f"{self.rate:g} Hz"]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def file_tables(self) -> dict[str, Any]:
        """The fitted robot and servo model as the tables of one TOML file: ``[robot]``
        (read by ``simulate --robot``) and ``[servos]`` (read by ``simulate
        --servo-model``)."""
        return {"robot": self.plant.robot.to_dict(), "servos": self.plant.servos.to_dict()}

    def write_toml(self, path: str | Path) -> Path:
        """Write :meth:`file_tables` to ``path``, whole or not at all.

        Parameters
        ----------
        path : str or pathlib.Path
            The robot file to write (``.toml``).
        """
        from .._io import write_toml

        return write_toml(path, self.file_tables(), "fitted robot file")


def _strict(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (strict JSON)."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _as_experiment(experiment: Experiment | str | Path) -> Experiment:
    if isinstance(experiment, Experiment):
        return experiment
    if isinstance(experiment, (str, Path)):
        return read_experiment(experiment)
    raise ParameterError("experiment", type(experiment).__name__,
                         "an Experiment or the path of an experiment CSV")


def _as_gait(gait: Gait | str | Path) -> Gait:
    if isinstance(gait, Gait):
        return gait
    if isinstance(gait, (str, Path)):
        return load_gait(gait)
    raise ParameterError("gait", type(gait).__name__, "a Gait, a gait name or a gait file")


#: The parameters that need the slip plant (finite friction, rolling resistance).
#: The parameters that need the servo model (which follows a single steering gait only).
SERVO_PARAMETERS = ("lag", "leg_gain")


def _refuse_steered_sequence_servos(entries: Sequence[Any], gait: Gait) -> None:
    """Refuse fitting ``lag`` or ``leg_gain`` to a gait sequence whose members steer: the
    servo model follows a single steering gait only (``hardware.servo_model.follow``
    refuses the sequence). (``mu`` and ``rolling`` run the slip plant, which steers.)"""
    servo = [e.name for e in entries if e.name in SERVO_PARAMETERS]
    if servo and gait.steers and gait.steering is None:
        raise ParameterError(
            "params", servo[0], f"parameters other than {' and '.join(SERVO_PARAMETERS)} "
            f"for the sequence {gait.name!r}, whose members steer their blades: the servo "
            "model follows a single steering gait only (fit the masses, or each member)")


FOLLOW_TOL = 1e-7       # servo response represented to this [rad, m] in the fit's runs
FOLLOW_KNOTS = 1024     # at most this many spline knots per cycle (follow's max_knots)
COARSE_TOL = 1e-6       # ... and, in the optimiser's runs, re-splined to this [rad, m]
COARSE_KNOTS = (16, 32, 64, 128)   # knots per period tried for that, fewest first


def _coarse(gait: Gait, tol: float = COARSE_TOL) -> tuple[Gait, float]:
    """``gait`` (a servo-followed one) with each spline variable re-splined on the fewest
    uniform knots per period (:data:`COARSE_KNOTS`) that keep it within ``tol`` [rad, m]
    of the original at 8 points per original piece, and the largest deviation.

    A servo-followed gait is a periodic cubic spline on at least 256 knots per cycle;
    each knot is a piece that the slip plant integrates with a SciPy start-up of its
    own, so the pieces, not the tolerance, set a run's cost. The servos' response is
    smooth (a Type II gait's is within 1e-6 rad on 16 to 32 knots); what the
    difference does to the residuals is measured at the optimum
    (``FitResult.representation_gap``: 5 to 13 um on the benchmark's runs, a twentieth
    of their tracking error). Variables that are not splines (exact sinusoids,
    constants: at most 16 pieces) are kept."""
    from dataclasses import replace

    from scipy.interpolate import CubicSpline

    from ..gaits.path import Segment
    from ..hardware.servo_model import FollowedLeg

    if not (isinstance(gait.left, FollowedLeg) and isinstance(gait.right, FollowedLeg)):
        return gait, 0.0    # not a servo response (ideal or gain-only servos): as it is
    path = gait.path
    new: list[tuple[Segment, ...]] = list(path.segments)
    worst = 0.0
    for k, (period, segs) in enumerate(zip(path.periods, path.segments, strict=True)):
        if len(segs) <= COARSE_KNOTS[0] or not math.isfinite(period):
            continue
        t = np.linspace(0.0, period, 8 * len(segs) + 1)
        ref = path(t).r[:, k]
        for n in COARSE_KNOTS:
            if n >= len(segs):
                break
            tk = np.linspace(0.0, period, n + 1)
            vals = path(tk).r[:, k]
            vals[-1] = vals[0]
            cs = CubicSpline(tk, vals, bc_type="periodic")
            err = float(np.max(np.abs(cs(t) - ref)))
            if err <= tol:
                new[k] = tuple(Segment(float(cs.x[j]), float(cs.x[j + 1]), float(cs.x[j]),
                                       (float(cs.c[3, j]), float(cs.c[2, j]),
                                        float(cs.c[1, j]), float(cs.c[0, j])))
                               for j in range(n))
                worst = max(worst, err)
                break
    if new == list(path.segments):
        return gait, 0.0
    legs = [replace(leg, gamma=new[2 * i], d=new[2 * i + 1])
            for i, leg in enumerate((gait.left, gait.right))]
    return replace(gait, left=legs[0], right=legs[1]), worst


class _Runner:
    """Simulates trial plants and counts the runs; the followed gait of each servo model
    is computed once (the masses' trials share it). ``coarse`` runs use the re-splined
    followed gait (:func:`_coarse`): the optimiser's and the Jacobians' runs."""

    def __init__(self, gait: Gait, rate: float, bar: Any) -> None:
        self.gait, self.rate, self.bar = gait, rate, bar
        self.count = 0
        self._followed: dict[tuple[ServoDynamics, bool], Gait] = {}

    def followed(self, servos: ServoDynamics, coarse: bool) -> Gait:
        """The gait as ``servos`` follow it (re-splined if ``coarse``)."""
        key = (servos, coarse)
        out = self._followed.get(key)
        if out is None:
            if len(self._followed) > 32:
                self._followed.clear()
            out = (_coarse(self.followed(servos, False))[0] if coarse else
                   follow(self.gait, servos, tol=FOLLOW_TOL, max_knots=FOLLOW_KNOTS).gait)
            self._followed[key] = out
        return out

    def friction(self, plant: Plant, cycles: float, what: str) -> tuple[int, float]:
        """(slips, mu needed) of the plant's run at 1000 Hz: the number of times a blade
        that holds starts to slide (a landing blade's slide, which any finite mu has for
        about 1/mu, does not count), and the largest |lateral force| / normal load of
        the blades over the samples in which no blade slides (the friction coefficient
        the run needs)."""
        from ..simulation import simulate

        try:
            res = simulate(plant.robot, self.followed(plant.servos, True), cycles=cycles,
                           rate=1000.0)
        except RollerbladerError as exc:
            raise RollerbladerError(f"fit: {what} cannot be simulated: {exc}") from None
        self.count += 1
        self.bar.update(1)
        loads = np.array([res.friction["N1"], res.friction["N2"]])
        with np.errstate(divide="ignore", invalid="ignore"):
            # not while a blade slides: a landing blade's friction, about mu N over about
            # m v / (mu N), is met by the other blade with a force that grows with mu
            holding = (loads > 0) & ~np.any(res.slip, axis=1)[:, None]
            need = np.where(holding, np.abs(res.lateral_force) / loads, 0.0)
        landings = {(e.t, e.blade) for e in res.event_log if e.kind == "touchdown"}
        slips = sum(1 for e in res.event_log
                    if e.kind == "slip" and (e.t, e.blade) not in landings)
        return slips, float(np.max(need, initial=0.0))

    def run(self, plant: Plant, cycles: float, what: str, coarse: bool = True
            ) -> Experiment:
        from ..simulation import simulate

        try:
            followed = self.followed(plant.servos, coarse)
            res = simulate(plant.robot, followed, cycles=cycles, rate=self.rate)
        except RollerbladerError as exc:
            raise RollerbladerError(f"fit: {what} cannot be simulated: {exc}") from None
        self.count += 1
        self.bar.update(1)
        return Experiment.from_trajectory(res.trajectory,
                                          {"period": repr(self.gait.period),
                                           "gait": self.gait.name})


def _lower_bound(residuals_at: Any, r0: np.ndarray, J_other: np.ndarray, var: np.ndarray,
                 top: float, floor: float) -> float:
    """The value below which the data rule a parameter out, for a parameter they bound
    from one side only (mu above the friction the run needs changes nothing).

    chi^2(v) = min over the other values of sum (r - J_other d)^2 / var: the residuals
    at the trial value ``v`` with the other values refitted to first order (their
    Jacobian ``J_other`` at the optimum); the bound is where chi^2 exceeds its value at
    the optimum (residuals ``r0``) by BOUND_SIGMAS^2, found by bisection in log v on
    [top / 1000, top] (``floor``, no bound, if chi^2 stays within that down to top / 1000).

    Parameters
    ----------
    residuals_at : callable
        ``residuals_at(v) -> r``: the residuals [m] with the parameter at ``v``.
    r0 : numpy.ndarray
        The residuals at the optimum [m].
    J_other : numpy.ndarray
        (n, p - 1) Jacobian of the residuals in the other values.
    var : numpy.ndarray
        (n,) variance of each residual [m^2].
    top : float
        The value above which the data do not depend on the parameter.
    floor : float
        The parameter's lower bound.
    """
    def chi2(r: np.ndarray) -> float:
        return _refitted_chi2(r, J_other, var)[0]

    base = chi2(r0)
    rise = BOUND_SIGMAS**2
    a, b = math.log(max(top * 1e-3, floor, 1e-12)), math.log(top)
    if chi2(residuals_at(math.exp(a))) - base < rise:
        return floor          # not bounded above top / 1000: only the parameter's own
    for _ in range(8):      # to about 3 % in v
        m = 0.5 * (a + b)
        if chi2(residuals_at(math.exp(m))) - base >= rise:
            a = m
        else:
            b = m
    return math.exp(0.5 * (a + b))


def _refitted_chi2(r: np.ndarray, J_other: np.ndarray, var: np.ndarray
                   ) -> tuple[float, np.ndarray]:
    """(chi^2, d): sum (r - J_other d)^2 / var at its least d, the change of the other
    values [their units] that best takes up the residuals ``r`` [m] to first order."""
    w = 1.0 / np.sqrt(var)
    Jw = J_other * w[:, None]
    rw = r * w
    d = np.linalg.lstsq(Jw, rw, rcond=None)[0] if Jw.shape[1] else np.zeros(0)
    e = rw - Jw @ d
    return float(e @ e), d


def _restart_below(residuals_at: Any, r0: np.ndarray, J: np.ndarray, k: int,
                   x: np.ndarray, need: float, lo: np.ndarray, hi: np.ndarray
                   ) -> np.ndarray | None:
    """Where to start the fit again when it stopped at a ``mu`` above the friction the
    run needs (``need``), where the residuals do not depend on mu: the trial mu of
    ``need`` x RESTART_FRACTIONS whose residuals, with the other values refitted to first
    order through the Jacobian ``J`` (n, p), fit best, with those values, if the
    residuals simulated there fit better than ``r0`` by more than BOUND_SIGMAS^2 in
    chi^2 (the first-order refit alone can promise too much); None otherwise.

    Parameters
    ----------
    residuals_at : callable
        ``residuals_at(values) -> r``: the residuals [m] at a vector of values.
    r0 : numpy.ndarray
        The residuals where the fit stopped [m].
    J : numpy.ndarray
        (n, p) Jacobian there.
    k : int
        Index of mu among the p values.
    x : numpy.ndarray
        The values where the fit stopped.
    need : float
        The friction the run needs [1].
    lo, hi : numpy.ndarray
        The values' bounds.
    """
    r3 = r0.reshape(-1, 3)
    var = np.empty(r0.size)
    var.reshape(-1, 3)[:, :2] = max(float(np.mean(r3[:, :2] ** 2)), 1e-300)
    var.reshape(-1, 3)[:, 2] = max(float(np.mean(r3[:, 2] ** 2)), 1e-300)
    J_other = np.delete(J, k, axis=1)
    base = _refitted_chi2(r0, J_other, var)[0]
    best, best_chi2 = None, base - BOUND_SIGMAS**2
    for f in RESTART_FRACTIONS:
        m = f * need
        if m <= lo[k]:
            continue
        c, d = _refitted_chi2(residuals_at(np.where(np.arange(x.size) == k, m, x)),
                              J_other, var)
        if c < best_chi2:
            best_chi2 = c
            best = np.clip(np.insert(np.delete(x, k) - d, k, m), lo, hi)
    if best is None:
        return None
    r = residuals_at(best)
    return best if float(np.sum(r * r / var)) < base - BOUND_SIGMAS**2 else None


def _describe(values: np.ndarray, names: Sequence[str]) -> str:
    return ", ".join(f"{n} = {v:.4g}" for n, v in zip(names, values, strict=True))


def _combination(v: np.ndarray, names: Sequence[str], values: np.ndarray,
                 spans: np.ndarray, units: Sequence[str]) -> str:
    """An undetermined direction ``v`` (in span units) in words: ``M, m, Ic, Ip scaled
    together`` when it changes them by the same fraction, else the proportions of the
    changes in the values' own units (``dIc : dIp = -2.00 : +1.00``)."""
    dv = v * spans
    idx = [k for k in range(len(v)) if abs(v[k]) > WEIGHT]
    if len(idx) == 1:
        return f"{names[idx[0]]} (the path does not depend on it here)"
    what = ", ".join(names[k] for k in idx)
    if all(values[k] != 0 for k in idx):
        rel = np.array([dv[k] / values[k] for k in idx])
        if np.all(np.abs(rel / rel[np.argmax(np.abs(rel))] - 1.0) < 0.05):
            return (f"{what} scaled together: only their ratios are determined")
    ref = min(abs(dv[k]) for k in idx)
    props = " : ".join(f"{dv[k] / ref:+.2f}" for k in idx)
    diffs = " : ".join(f"d{names[k]}" for k in idx)
    units_text = ", ".join(sorted({units[k] for k in idx}))
    return (f"{what} changed together as {diffs} = {props} [{units_text}]: only a "
            "combination of them is determined")


def fit(experiment: Experiment | str | Path, gait: Gait | str | Path,
        robot: Robot | None = None, params: Sequence[str] | str = ("lag", "leg_gain"), *,
        servos: ServoDynamics | None = None, start: Mapping[str, Any] | None = None,
        cycles: float | None = None, rate: float = 100.0, align: str = "best",
        time_offset: float | None = None, branch: bool = True, length_scale: float = 0.12,
        max_iterations: int = 50, progress: bool | None = False) -> FitResult:
    """Fit the chosen parameters of the plant to a tracked experiment.

    Parameters
    ----------
    experiment : Experiment or str or path
        The tracked run (an :class:`~rollerblader.tracking.experiment.Experiment`, or an
        experiment CSV read by :func:`~rollerblader.tracking.experiment.read_experiment`).
    gait : Gait or str or path
        The commanded gait (a gait, a built-in name or a gait file).
    robot : Robot, optional
        The robot as known (default: the reference robot); fitted fields start from it.
    params : sequence of str or str
        The parameters to fit, by name (:data:`~.parameters.PARAMETERS`: ``lag`` [s],
        ``leg_gain`` (left, right), ``M``, ``m`` [kg], ``Ic``, ``Ip`` [kg m^2], and
        ``mu``, ``rolling`` when the robot has them), or one comma-separated string.
    servos : ServoDynamics, optional
        The servo model as known (rate limits, space; default ideal); ``lag`` and
        ``leg_gain`` replace its ``tau`` and ``gain``.
    start : mapping, optional
        Start values by parameter name (a number, or a sequence for ``leg_gain``)
        instead of the registry's [their units].
    cycles : float, optional
        Gait cycles per simulation (default: enough to cover the experiment).
    rate : float
        Output rate of each simulation [Hz], in [10, 10000].
    align : {"best", "start"}
        How the experiment's pose is aligned for each trial (as ``compare --align``).
    time_offset : float, optional
        The experiment's time offset [s] (experiment time + offset = simulation time);
        default: estimated by the first comparison.
    branch : bool
        Let the first comparison choose the experiment's 90-degree heading branch (a
        square marker's symmetry; as ``compare``); False keeps the file's headings.
    length_scale : float
        Weight of the heading residual, as a length [m] (> 0).
    max_iterations : int
        Most evaluations of the residuals by the optimiser (1 .. 1000); the Jacobians
        take one simulation per value each on top.
    progress : bool or None
        A progress bar of the simulations on stderr (None: only on a terminal).

    Returns
    -------
    FitResult

    Raises
    ------
    ParameterError
        An unknown parameter (the message lists the known ones) or bad option; ``mu``
        or ``leg_gain`` for a steered gait sequence (:func:`_refuse_steered_sequence_servos`).
    RollerbladerError
        A trial plant cannot be simulated, or the experiment and the simulation do not
        overlap.
    """
    from scipy.optimize import least_squares

    from .._progress import progress_bar

    t_wall = time.perf_counter()
    exp = _as_experiment(experiment)
    gait = _as_gait(gait)
    robot = Robot() if robot is None else robot
    if not isinstance(robot, Robot):
        raise ParameterError("robot", type(robot).__name__, "a rollerblader.Robot")
    servos = ServoDynamics() if servos is None else servos
    if not isinstance(servos, ServoDynamics):
        raise ParameterError("servos", type(servos).__name__, "a ServoDynamics")
    entries = get_parameters(params)
    _refuse_steered_sequence_servos(entries, gait)
    if align not in ("best", "start"):
        raise ParameterError("align", align, "'best' or 'start'")
    rate = finite("rate", rate, low=10.0, high=10000.0)
    length_scale = finite("length_scale", length_scale, low=0.0, low_open=True)
    if not (isinstance(max_iterations, int) and 1 <= max_iterations <= 1000):
        raise ParameterError("max_iterations", max_iterations, "a whole number in 1 .. 1000")
    if cycles is not None:
        cycles = finite("cycles", cycles, low=0.0, high=1e4, low_open=True)
    if time_offset is not None:
        time_offset = finite("time_offset", time_offset)
    given_plant = Plant(robot, servos)
    names = tuple(n for e in entries for n in e.value_names())
    units = tuple(e.unit for e in entries for _ in e.labels)
    spans = np.array([e.span for e in entries for _ in e.labels], dtype=float)
    lo = np.array([e.bounds[0] for e in entries for _ in e.labels], dtype=float)
    hi = np.array([e.bounds[1] for e in entries for _ in e.labels], dtype=float)
    given = np.array([v for e in entries for v in e.get(given_plant)], dtype=float)
    x0 = np.array([v for e in entries for v in e.start(given_plant)], dtype=float)
    for name, value in (start or {}).items():
        entry = get_parameters([name], "start")[0]
        k = sum(e.size for e in entries[:entries.index(entry)]) if entry in entries else -1
        if k < 0:
            raise ParameterError("start", name, f"one of the fitted parameters "
                                 f"{', '.join(e.name for e in entries)}")
        vals = (value,) if entry.size == 1 and not isinstance(value, (list, tuple)) \
            else tuple(value)
        if len(vals) != entry.size:
            raise ParameterError(f"start.{name}", value, f"{entry.size} number(s)")
        for j, (lab, v) in enumerate(zip(entry.value_names(), vals, strict=True)):
            x0[k + j] = finite(f"start.{lab}", v, low=entry.bounds[0], high=entry.bounds[1])

    def plant_of(x: np.ndarray) -> Plant:
        p, k = given_plant, 0
        for e in entries:
            p = e.put(p, x[k:k + e.size])
            k += e.size
        return p

    period = float(gait.period)
    bar = progress_bar(None, "fit", "sim", show=progress)
    runner = _Runner(gait, rate, bar)
    try:
        # 1. the plant as given: the time offset and the heading branch
        n0 = cycles if cycles is not None else max(
            exp.t[-1] + (time_offset or 0.0), exp.duration, 0.1 * period) / period
        sim0 = runner.run(given_plant, n0, "the plant as given")
        options = CompareOptions(time_offset=time_offset, align=align, period=period,
                                 length_scale=length_scale, branch=bool(branch))
        first = compare(sim0, exp, options)
        tau0, branch = first.time_offset, first.branch_offset
        k_mu = names.index("mu") if "mu" in names else -1
        if k_mu >= 0 and "mu" not in (start or {}) and not given[k_mu] <= hi[k_mu]:
            # mu from the start plant's friction demand: a run that never slips does not
            # depend on mu, so a start above the demand would leave the fit no gradient
            slips, need = runner.friction(plant_of(x0), n0, "the start plant")
            if not slips and need > 0:
                x0[k_mu] = min(max(MU_START * need, lo[k_mu]), hi[k_mu])
        end = max(exp.t[-1] + tau0, 0.1 * period)
        # the runs go a little past the last sample, so that a fitted time offset keeps
        # every sample inside the simulated time
        margin = OFFSET_MARGIN * period
        n_fit = cycles if cycles is not None else (end + margin) / period
        exp_b = (exp if not branch else
                 Experiment(exp.t, exp.x, exp.y, exp.theta + branch, exp.meta, exp.extra,
                            exp.dropped, exp.source))
        slack = 1e-9 + 0.01 * exp.sample_interval
        t_sim = exp_b.t + tau0
        mask = (t_sim >= -slack) & (t_sim <= min(end, n_fit * period) + slack)
        if mask.sum() < 3:
            raise RollerbladerError(f"fit: fewer than 3 experiment samples in the simulated "
                                    f"time 0 .. {end:.2f} s (time offset {tau0:+.3f} s)")
        n_res = 3 * int(mask.sum())
        free_offset = time_offset is None
        if free_offset:   # a nuisance parameter, fitted with the others
            names += ("time_offset",)
            units += ("s",)
            spans = np.append(spans, OFFSET_SPAN)
            lo = np.append(lo, tau0 - margin)
            hi = np.append(hi, tau0 + margin)
            given = np.append(given, tau0)
            x0 = np.append(x0, tau0)
        if n_res <= len(x0):
            raise RollerbladerError(f"fit: {n_res} residuals cannot fit {len(x0)} values")

        def residuals(x: np.ndarray, what: str, coarse: bool = True
                      ) -> tuple[np.ndarray, Comparison]:
            sim = runner.run(plant_of(x), n_fit, what, coarse)
            tau = float(x[-1]) if free_offset else tau0
            cmp = compare(sim, exp_b, CompareOptions(time_offset=tau, align=align,
                                                     period=period, branch=False,
                                                     length_scale=length_scale))
            a = cmp.aligned
            te = np.clip(a.t[mask], sim.t[0], sim.t[-1])  # at rest before the start
            ps = sim.at(te)
            r = np.column_stack([a.x[mask] - ps[:, 0], a.y[mask] - ps[:, 1],
                                 length_scale * (a.theta[mask] - ps[:, 2])])
            return r.ravel(), cmp

        cache: dict[bytes, np.ndarray] = {}

        def fun(x: np.ndarray) -> np.ndarray:
            key = np.asarray(x, dtype=float).tobytes()
            if key not in cache:
                cache.clear()
                cache[key] = residuals(x, f"the plant with {_describe(x, names)}")[0]
            return cache[key]

        def shifted(x: np.ndarray, k: int, h: float) -> np.ndarray:
            xk = x.copy()
            xk[k] += h
            return residuals(xk, f"the plant with {_describe(xk, names)}")[0]

        def central_jac(x: np.ndarray) -> np.ndarray:
            """Central differences where the bounds allow (error O(h^2): an exactly
            undetermined combination then shows as a numerically zero singular value)."""
            f0 = fun(x)
            J = np.empty((f0.size, x.size))
            for k in range(x.size):
                h = STEP * spans[k]
                if x[k] - h >= lo[k] and x[k] + h <= hi[k]:
                    J[:, k] = (shifted(x, k, h) - shifted(x, k, -h)) / (2 * h)
                else:
                    h = -h if x[k] + h > hi[k] else h
                    J[:, k] = (shifted(x, k, h) - f0) / h
            return J

        r_before, cmp_before = residuals(given, "the plant as given", coarse=False)
        # the optimiser varies 1/mu rather than mu: above the friction a run needs, mu
        # acts only through the landing blades' slides, about 1/mu long, so in 1/mu the
        # fit walks straight to the bound instead of creeping up an almost flat slope
        z_lo, z_hi = lo.copy(), hi.copy()
        if k_mu >= 0:
            z_lo[k_mu], z_hi[k_mu] = 1.0 / hi[k_mu], 1.0 / max(lo[k_mu], MU_MIN)

        def x_of(z: np.ndarray) -> np.ndarray:
            xz = np.array(z, dtype=float)
            if k_mu >= 0:
                xz[k_mu] = 1.0 / z[k_mu]
            return xz

        def zfun(z: np.ndarray) -> np.ndarray:
            return fun(x_of(z))

        def solve(start_x: np.ndarray) -> Any:
            z0 = np.clip(start_x, lo, hi)
            z_spans = spans.copy()
            if k_mu >= 0:
                z0[k_mu] = 1.0 / max(z0[k_mu], MU_MIN)
                z_spans[k_mu] = spans[k_mu] * z0[k_mu] ** 2   # d(1/mu) = dmu / mu^2

            def zjac(z: np.ndarray) -> np.ndarray:
                """Forward differences (one run per value), inward at an upper bound."""
                f0 = zfun(z)
                J = np.empty((f0.size, z.size))
                for k in range(z.size):
                    h = STEP * z_spans[k] * (-1.0 if z[k] + STEP * z_spans[k] > z_hi[k]
                                             else 1.0)
                    zk = z.copy()
                    zk[k] += h
                    xk = x_of(zk)
                    J[:, k] = (residuals(xk, f"the plant with {_describe(xk, names)}")[0]
                               - f0) / h
                return J

            sol = least_squares(zfun, z0, jac=zjac, bounds=(z_lo, z_hi), x_scale=z_spans,
                                method="trf", max_nfev=max_iterations, ftol=TOLERANCE,
                                xtol=TOLERANCE)
            sol.x = x_of(sol.x)
            return sol

        sol = solve(x0)
        x = np.asarray(sol.x, dtype=float)
        slips = need = None
        if k_mu >= 0:
            slips, need = runner.friction(plant_of(x), n_fit, "the fitted plant")
            if not slips and need > 0:
                # stopped where no holding blade slides, so the fit saw no gradient in
                # mu there: look below, and start again where the data fit much better
                again = _restart_below(
                    lambda xt: residuals(xt, f"the plant with {_describe(xt, names)}")[0],
                    np.asarray(sol.fun), np.asarray(sol.jac), k_mu, x, need, lo, hi)
                if again is not None:
                    sol2 = solve(again)
                    if sol2.cost < sol.cost:
                        sol, x = sol2, np.asarray(sol2.x, dtype=float)
                        slips, need = runner.friction(plant_of(x), n_fit,
                                                      "the fitted plant")
        servos_x = plant_of(x).servos
        if runner.followed(servos_x, True) is runner.followed(servos_x, False):
            r_after, cmp_after = residuals(x, "the fitted plant")
            representation = 0.0
        else:   # the final check: the fitted plant with the servos represented as given
            r_coarse = fun(x)
            r_after, cmp_after = residuals(x, "the fitted plant", coarse=False)
            representation = float(np.max(np.abs(r_after - r_coarse)))
        J = central_jac(x)
        n, p = r_after.size, x.size
        # the variance of each kind of residual (positions, headings) on its own: a
        # tracker measures one far better than the other, and the covariance must not
        # pretend not
        r3 = r_after.reshape(-1, 3)
        dof = (n - p) / n
        var = np.empty(n)
        var.reshape(-1, 3)[:, :2] = float(np.mean(r3[:, :2] ** 2)) / dof
        var.reshape(-1, 3)[:, 2] = float(np.mean(r3[:, 2] ** 2)) / dof
        lower: dict[str, float] = {}
        mu_needed = None
        if k_mu >= 0 and need is not None:
            if not slips and need > 0:   # no holding blade slips: mu has a floor only
                mu_needed = need
                lower["mu"] = _lower_bound(
                    lambda m: residuals(np.where(np.arange(p) == k_mu, m, x),
                                        f"the fitted plant with mu = {m:.4g}")[0],
                    fun(x), np.delete(J, k_mu, axis=1), var, need, float(lo[k_mu]))
    finally:
        bar.close()
    # uncertainties and identifiability (module docstring)
    s = math.sqrt(float(r_after @ r_after) / (n - p))
    U, S, Vt = np.linalg.svd(J * spans[None, :], full_matrices=False)
    zero = S <= RCOND * (S[0] if S.size else 0.0)
    M = (U.T * var) @ U                    # U^T W U: the residuals' covariance in U's frame
    with np.errstate(divide="ignore", invalid="ignore"):
        along = np.where(zero, math.inf, np.sqrt(np.diag(M)) / np.where(zero, 1.0, S))
    bad_dir = zero | (along > UNDETERMINED)   # standard uncertainty along it, span units
    undetermined_par = np.zeros(p, dtype=bool)
    for i in np.flatnonzero(bad_dir):
        undetermined_par |= np.abs(Vt[i]) > WEIGHT
    good = np.flatnonzero(~bad_dir)
    # sandwich covariance (J^T J)^-1 J^T W J (J^T J)^-1 over the determined directions
    core = M[np.ix_(good, good)] / np.outer(S[good], S[good])
    cov = Vt[good].T @ core @ Vt[good] * np.outer(spans, spans)
    sig = np.sqrt(np.diag(cov))
    undetermined_par |= sig > UNDETERMINED * spans
    unc = tuple(None if undetermined_par[k] else float(sig[k]) for k in range(p))
    corr = np.full((p, p), np.nan)
    ok = np.flatnonzero(~undetermined_par)
    for i in ok:
        for j in ok:
            corr[i, j] = cov[i, j] / (sig[i] * sig[j]) if sig[i] > 0 and sig[j] > 0 else \
                float(i == j)
    words = [_combination(Vt[i], names, x, spans, units) for i in np.flatnonzero(bad_dir)]
    for k in np.flatnonzero(undetermined_par):
        if not any(names[k] in w for w in words):
            words.append(f"{names[k]} (its uncertainty exceeds half its span of "
                         f"{spans[k]:g} {units[k]})")

    notes = list(first.notes)
    if representation > 0.1 * s:
        notes.append(f"the optimiser's re-splined servo response moves the residuals by up "
                     f"to {representation:.2g} m, more than a tenth of their spread "
                     f"({s:.2g} m): the values may be off by that much")

    def rms(r: np.ndarray) -> tuple[float, float]:
        r3 = r.reshape(-1, 3)
        return (float(np.sqrt(np.mean(r3[:, 0] ** 2 + r3[:, 1] ** 2))),
                float(np.sqrt(np.mean(r3[:, 2] ** 2))) / length_scale)

    return FitResult(
        names=names, units=units, values=x, start=x0, given=given, uncertainty=unc,
        determined=tuple(bool(not b) for b in undetermined_par), undetermined=tuple(words),
        correlation=corr, singular_values=S, rms_before=rms(r_before),
        rms_after=rms(r_after), residual_sigma=s, samples=n // 3,
        time_offset=float(x[-1]) if free_offset else float(tau0),
        branch_offset=float(branch), cycles=float(n_fit), rate=float(rate),
        simulations=runner.count, wall_time=time.perf_counter() - t_wall,
        success=bool(sol.success), message=str(sol.message), gait=gait.name,
        plant=plant_of(x), given_plant=given_plant, before=cmp_before, after=cmp_after,
        notes=tuple(notes), representation_gap=representation, lower_bounds=lower,
        mu_needed=mu_needed)
