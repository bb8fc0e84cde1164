"""The exact simulator as the synthesis objective: candidates in, residuals and costs out.

A candidate's residual says how far its motion is from the target, in metres (a turn
weighs ``LENGTH_SCALE`` m per rad):

* periodic target, two-blade family: the first cycle from rest minus the target, and the
  change of body velocity over that cycle (times the period). With both blades down from
  rest the motion repeats exactly when the body velocity returns, so a zero residual is a
  gait that is periodic from its first cycle.
* periodic target, families that lift their blades: touchdowns dissipate, so the motion
  settles onto a periodic orbit, often only after tens of cycles. The orbit is solved for
  directly: the search vector gains the body velocity xi0 at the cycle's start (projected
  onto what the blades down at t = 0 allow), one cycle is simulated from it, and the
  residual is that cycle's displacement minus the target with xi(T) - xi0 (times T).
* ``from_rest = N``: the pose after N cycles from rest minus the target repeated N times,
  divided by N.

Every batch of candidates goes to :func:`rollerblader.simulation.batch.simulate_many`
(a Dask cluster, or this process): the optimiser's finite differences are one batch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import ParameterError, finite
from ..gaits import Gait
from ..model.robot import Robot
from ..simulation.batch import simulate_many
from .cycle_map import CycleMap, admissible, cycle_map
from .families import Family
from .limits import SAMPLES, Limits, measure, shape_measures
from .target import LENGTH_SCALE, Target, power, size

COSTS = ("energy", "servo-speed", "path-length", "robust")
ROBUST_STEP = 0.1  # leg gain change of the robust cost
SETTLE_CYCLES = 12   # cycles from rest that give a lifting family's first orbit guess
_XI_BOUND = np.array([3.0, 3.0, 15.0])  # bounds of an orbit's start velocity [m/s, rad/s]
SAMPLES_PER_CYCLE = 128
RTOL = 1e-10         # simulator tolerance inside the loop (smooth in the parameters)
_WEIGHT = np.array([1.0, 1.0, LENGTH_SCALE])
_FAILED = 10.0       # residual [m] of a candidate whose simulation failed


@dataclass(frozen=True)
class Join:
    """Where a gait's cycles begin and end so that gaits can follow one another: the shape
    ``shape`` = (gamma1, d1, gamma2, d2) [rad, m, rad, m] with every shape rate zero.

    With the rates zero at the boundary, a join keeps the blades' constraints whatever gait
    comes next (the sequence rule: the shape continuous, and its rate too while a blade
    stays down), and a two-blade gait periodic from rest has the robot momentarily at rest
    at every boundary.

    Parameters
    ----------
    shape : tuple of 4 float
        The boundary shape.
    """

    shape: tuple[float, float, float, float] = (0.35, 0.345, -0.35, 0.345)

    def __post_init__(self) -> None:
        if len(self.shape) != 4:
            raise ParameterError("join", self.shape, "four values gamma1,d1,gamma2,d2")
        object.__setattr__(self, "shape", tuple(
            finite(f"join.{n}", v) for n, v in zip(("gamma1", "d1", "gamma2", "d2"),
                                                   self.shape, strict=True)))

    def residual(self, gait: Gait) -> np.ndarray:
        """(r(0) - shape) and r'(0) T, weighted like displacements [m] (gamma by
        LENGTH_SCALE): 8 values.

        Parameters
        ----------
        gait : Gait
            The gait.
        """
        s = gait.shape(0.0)
        w = np.array([LENGTH_SCALE, 1.0, LENGTH_SCALE, 1.0])
        return np.concatenate([(np.asarray(s.r) - self.shape) * w,
                               np.asarray(s.rdot) * w * gait.period])


@dataclass(frozen=True)
class Evaluation:
    """One candidate, simulated.

    Attributes
    ----------
    x : numpy.ndarray
        The parameters.
    residual : numpy.ndarray
        Target residual [m] (3 components, plus 3 of periodicity in the periodic mode).
    achieved : numpy.ndarray
        The displacement per cycle it achieved (x [m], y [m], theta [rad]); NaN if failed.
    energy : float
        Work the shape actuators do over the measured cycle, either sign counted [J].
    ok : bool
        Whether the simulation finished.
    message : str
        Why it failed ("" if it did not).
    """

    x: np.ndarray
    residual: np.ndarray
    achieved: np.ndarray
    energy: float
    ok: bool
    message: str = ""


class Objective:
    """Simulates candidates of ``family`` for ``target`` on ``robot`` and remembers them.

    Parameters
    ----------
    robot : Robot
        The robot.
    family : Family
        The gait family.
    target : Target
        What to achieve.
    limits : Limits
        The prototype the gait must be playable on.
    cost : str
        ``energy``, ``servo-speed`` or ``path-length``.
    workers : int or None
        Worker processes (1: this process; None: one per core).
    client : distributed.Client, optional
        A Dask client to run the batches on (it is left open).
    join : Join, optional
        Boundary shape (rates zero) every cycle must begin at: 8 more residuals.
    initial_velocity : numpy.ndarray, optional
        Start the cycle from this body velocity (xi_x [m/s], xi_y [m/s], xi_theta [rad/s])
        instead of from rest, and end it at rest: a periodic target's second residual is
        then the body velocity at the cycle's end (a controller's one-cycle correction).
    """

    def __init__(self, robot: Robot, family: Family, target: Target, limits: Limits,
                 cost: str, workers: int | None = 1, client: Any = None,
                 join: Join | None = None, initial_velocity: np.ndarray | None = None):
        self.robot, self.family, self.target, self.limits = robot, family, target, limits
        self.cost_name = cost
        self.workers, self.client = workers, client
        self.cache: dict[bytes, Evaluation] = {}
        self.maps: dict[bytes, CycleMap] = {}
        self.simulations = 0
        if join is not None and not family.always_down:
            raise ParameterError("join", join.shape, "a two-blade (type2) family: legs that "
                                 "lift have their own boundary shapes")
        self.join = join
        self.cycles = target.from_rest if target.from_rest is not None else 1
        # a lifting family's periodic orbit: the start velocity is searched for too
        self.orbit = target.from_rest is None and not family.always_down
        self.initial_velocity = None
        if initial_velocity is not None:
            if self.orbit or target.from_rest is not None:
                raise ParameterError("initial_velocity", initial_velocity, "a periodic "
                                     "target of a two-blade family (one cycle from that "
                                     "state to rest)")
            self.initial_velocity = np.asarray(initial_velocity, dtype=float)

    @property
    def periodic_rows(self) -> slice:
        """Where the periodicity residuals sit in an evaluation's residual."""
        return slice(3, 3 if self.target.from_rest is not None else 6)

    @property
    def join_rows(self) -> slice:
        """Where the join's residuals sit (empty without a join)."""
        start = self.periodic_rows.stop
        return slice(start, start + (8 if self.join is not None else 0))

    # -- the search vector: the family's parameters, then (orbits) the start velocity ------
    @property
    def size(self) -> int:
        """Length of the search vector."""
        return self.family.size + (3 if self.orbit else 0)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the search vector."""
        lo, hi = self.family.bounds
        if self.orbit:
            lo, hi = np.concatenate([lo, -_XI_BOUND]), np.concatenate([hi, _XI_BOUND])
        return lo, hi

    def clip(self, x: np.ndarray) -> np.ndarray:
        """``x`` moved inside the bounds.

        Parameters
        ----------
        x : numpy.ndarray
            A search vector.
        """
        lo, hi = self.bounds
        return np.clip(np.asarray(x, dtype=float), lo, hi)

    def start_vector(self, gait_x: np.ndarray) -> np.ndarray:
        """A search vector from a family parameter vector: for an orbit, with the body
        velocity that ``SETTLE_CYCLES`` cycles from rest end with as the first guess.

        Parameters
        ----------
        gait_x : numpy.ndarray
            The family's parameters.
        """
        x = self.family.clip(gait_x)
        if not self.orbit:
            return x
        from ..simulation import simulate

        try:
            run = simulate(self.robot, self.family.gait(x), cycles=SETTLE_CYCLES, rate=4.0)
            xi = np.clip(run.cycle_xi[-1], -_XI_BOUND, _XI_BOUND)
        except Exception:  # noqa: BLE001 - a failing gait starts from rest
            xi = np.zeros(3)
        return np.concatenate([x, xi])

    def start_velocity(self, x: np.ndarray, gait: Gait) -> np.ndarray | None:
        """The admissible body velocity at t = 0 (None for runs from rest): an orbit's
        searched xi0, or the given initial velocity, less its component that the blades
        down at t = 0 with the gait's shape rate do not allow (least squares).

        Parameters
        ----------
        x : numpy.ndarray
            The search vector.
        gait : Gait
            Its gait.
        """
        if not self.orbit and self.initial_velocity is None:
            return None
        xi = (np.asarray(x[self.family.size:], dtype=float) if self.orbit
              else self.initial_velocity)
        return admissible(self.robot, gait, xi)[0]

    # -- gait-only figures -----------------------------------------------------------------
    def gait(self, x: np.ndarray, name: str = "synthesized", description: str = "") -> Gait:
        """The family's gait at ``x``.

        Parameters
        ----------
        x : numpy.ndarray
            The parameters.
        name, description : str
            The gait's name and description.
        """
        fx = np.asarray(x, dtype=float)[:self.family.size]
        return self.family.gait(self.family.clip(fx), name, description)

    def margins(self, x: np.ndarray) -> np.ndarray:
        """The hardware margins (>= 0 when met) of the gait at ``x``.

        Parameters
        ----------
        x : numpy.ndarray
            The parameters.
        """
        try:
            gait = self.gait(x)
        except ParameterError:  # out of the gait's own ranges: margins from the raw shape
            r = self.family.raw_shape(self.family.clip(np.asarray(x)[:self.family.size]),
                                      np.arange(SAMPLES) / SAMPLES)
            return shape_measures(r, np.full(6, 10.0), math.inf, self.limits,
                                  self.family.always_down).margins
        return measure(gait, self.limits, self.family.always_down).margins

    # -- simulated figures ---------------------------------------------------------------
    def evaluate(self, xs: list[np.ndarray]) -> list[Evaluation]:
        """Simulate the candidates not seen before (one batch) and return all of them.

        Parameters
        ----------
        xs : list of numpy.ndarray
            The candidates.
        """
        keys = [np.asarray(x, dtype=float).tobytes() for x in xs]
        todo = {k: np.asarray(x, dtype=float) for k, x in zip(keys, xs, strict=True)
                if k not in self.cache}
        if todo:
            gaits, bad = [], {}
            for k, x in todo.items():
                try:
                    g = self.gait(x)
                    gaits.append((k, g, self.start_velocity(x, g)))
                except Exception as exc:  # noqa: BLE001 - out of the family's range
                    bad[k] = str(exc).splitlines()[0]
            runs = []
            # one batch per start velocity given or not (a batch shares its keywords)
            each = self.orbit or self.initial_velocity is not None
            if gaits and not each:
                runs = self._batch([g for _, g, _ in gaits])
            for _, g, xi0 in (gaits if each else []):  # a start velocity per gait
                runs += self._batch([g], initial_velocity=xi0)
            self.simulations += len(gaits)
            for (k, _, xi0), run in zip(gaits, runs, strict=True):
                self.cache[k] = self._read(todo[k], run, xi0)
            for k, msg in bad.items():
                self.cache[k] = self._failed(todo[k], msg)
        return [self.cache[k] for k in keys]

    def _batch(self, gaits: list[Gait], **kwargs) -> list:
        return simulate_many(self.robot, gaits, workers=self.workers, client=self.client,
                             cycles=self.cycles, rate=SAMPLES_PER_CYCLE / self.family.period,
                             rtol=RTOL, atol=RTOL * 1e-2, **kwargs)

    def _failed(self, x, message):
        n = (3 if self.target.from_rest is not None else 6) + (8 if self.join else 0)
        return Evaluation(x, np.full(n, _FAILED), np.full(3, np.nan), math.inf, False, message)

    def _read(self, x, run, xi0) -> Evaluation:
        if not run.success:
            return self._failed(x, run.message)
        T = self.family.period
        disp = run.cycle_displacements()
        target = self.target.vector
        if self.target.from_rest is not None:
            n = self.target.from_rest
            pose = run.cycle_q[-1] - run.cycle_q[0]
            residual = (pose - power(target, n)) * _WEIGHT / n
            achieved = _per_cycle(pose, n)
        else:
            achieved = disp[-1]
            xi = run.cycle_xi
            start = xi[-2] if xi0 is None else xi0  # an orbit must return to its start
            if self.initial_velocity is not None:
                start = np.zeros(3)  # from the given state to rest
            residual = np.concatenate([(achieved - target) * _WEIGHT,
                                       (xi[-1] - start) * _WEIGHT * T])
        if self.join is not None:
            residual = np.concatenate([residual, self.join.residual(run.gait)])
        return Evaluation(x, residual, achieved, _actuator_work(run, self.cycles, T), True)

    def stability(self, x: np.ndarray) -> CycleMap:
        """The cycle map at the start state of the gait at ``x`` (an orbit's searched start
        velocity, the given initial velocity, or the rest start), linearised; remembered.
        A gait that fails to simulate gets one multiplier of infinite modulus.

        Parameters
        ----------
        x : numpy.ndarray
            The search vector.
        """
        key = b"stability" + np.asarray(x, dtype=float).tobytes()
        if key not in self.maps:
            try:
                gait = self.gait(x)
                m = cycle_map(self.robot, gait, self.start_velocity(x, gait), rtol=RTOL)
                self.simulations += m.simulations
            except ParameterError:
                z = np.zeros(3)
                m = CycleMap(z, z, np.eye(3), np.full((1, 1), math.inf),
                             np.array([math.inf + 0j]), z, 0)
            self.maps[key] = m
        return self.maps[key]

    # -- costs ---------------------------------------------------------------------------
    def cost(self, x: np.ndarray) -> float:
        """The chosen cost of the gait at ``x``: energy [J per cycle], peak servo speed
        [fraction of the allowed speed], servo travel [rad per cycle], or (robust) how
        much the motion per cycle changes when one leg's stroke is 10 % short [m per
        unit of leg gain, both legs summed].

        Parameters
        ----------
        x : numpy.ndarray
            The parameters.
        """
        if self.cost_name == "energy":
            return self.evaluate([x])[0].energy
        if self.cost_name == "robust":
            return self._sensitivity(x)
        m = measure(self.gait(x), self.limits, self.family.always_down)
        return m.peak_speed if self.cost_name == "servo-speed" else m.travel


    def _sensitivity(self, x: np.ndarray) -> float:
        """Sum over the legs of size(D(weak leg) - D) / ROBUST_STEP, D the motion per
        cycle (first cycle from rest; from-rest targets: the mean over their cycles)."""
        from ..gaits.scaling import scale_strokes

        key = b"robust" + np.asarray(x, dtype=float).tobytes()
        if key in self.cache:
            return self.cache[key].energy
        base = self.evaluate([x])[0]
        gait = self.gait(x)
        about = np.asarray(gait.shape(0.0).r)
        weak = [scale_strokes(gait, gains, about) for gains in
                ((1.0 - ROBUST_STEP, 1.0), (1.0, 1.0 - ROBUST_STEP))]
        runs = self._batch(weak)
        self.simulations += len(weak)
        total = 0.0
        for run in runs:
            if not run.success:
                total = math.inf
                break
            moved = _per_cycle(run.cycle_q[-1] - run.cycle_q[0], self.cycles)
            total += size(moved - base.achieved) / ROBUST_STEP
        self.cache[key] = Evaluation(np.asarray(x), np.zeros(0), np.zeros(3), total, True)
        return total


def _per_cycle(pose: np.ndarray, n: int) -> np.ndarray:
    """The per-cycle motion g with g^n = pose (same rotation per cycle)."""
    th = pose[2] / n
    if abs(th) < 1e-12:
        return np.array([pose[0] / n, pose[1] / n, th])
    # sum_{k<n} R(k th) g_xy = pose_xy; the sum of rotations is a rotation times a factor
    s = sum(np.exp(1j * k * th) for k in range(n))
    g = complex(pose[0], pose[1]) / s
    return np.array([g.real, g.imag, th])


def _actuator_work(run, cycles: int, period: float) -> float:
    """Total variation of the kinetic energy over the last cycle, between contact changes
    (on level ground the constraints do no work, so off impacts dE/dt is the actuators'
    power) [J]."""
    t = run.t
    e = run.energy
    t0 = (cycles - 1) * period
    keep = t >= t0 - 1e-12
    t, e = t[keep], e[keep]
    jumps = np.array([ev.t for ev in run.event_log if ev.t > t0 - 1e-12], dtype=float)
    de = np.abs(np.diff(e))
    if jumps.size:
        hit = np.searchsorted(t, jumps, side="left")  # interval (t[i-1], t[i]] holds a jump
        de[np.clip(hit - 1, 0, de.size - 1)] = 0.0
    return float(de.sum())
