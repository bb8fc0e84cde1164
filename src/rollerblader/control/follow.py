"""Closed-loop path following, one decision per gait cycle.

At each cycle boundary the controller measures the pose, looks ``lookahead`` metres
along the path ahead of the closest point, and asks the gait family for the motion per
cycle that heads there: forward by ``step`` (less near the end of an open path) and
turned so that, from where the cycle ends (its displacement is (dx, 0) in the body frame
at its start), the robot faces the lookahead point — a pure-pursuit law at the scale of
one cycle. The family's gait for that motion (interpolated, refined onto it, cached on a
grid of commands) is the next cycle. Drift from a plant that differs from the model
(masses, a weak leg) is corrected at the next boundary, as the camera would on the
prototype.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from .._progress import progress_bar
from .._validation import ParameterError, finite
from ..gaits import Gait
from ..synthesis.gait_family import GaitFamily
from ..synthesis.target import size
from ..trajectory import Trajectory
from .paths import ReferencePath

COMMAND_STEP = (0.01, 0.02)  # commands are rounded to 1 cm and 0.02 rad per cycle
CORRECT_ABOVE = 1e-6  # m per cycle of drift from left-over momentum that is corrected
BRAKE_ABOVE = 0.5  # m per cycle of drift beyond which the next cycle is a brake
ADAPT = 0.5  # gain of the controller's estimate of the plant's steady mismatch


def family_range(family: GaitFamily) -> tuple[tuple[float, float], tuple[float, float]]:
    """The (dx, dtheta) ranges per cycle a family covers [m, rad].

    Parameters
    ----------
    family : GaitFamily
        The family.
    """
    dx, dth = family.axes["dx"], family.axes["dtheta"]
    return (min(dx), max(dx)), (min(dth), max(dth))


class GaitChooser:
    """The gait for a commanded motion per cycle, from a family, cached on a grid of
    commands (``COMMAND_STEP``) so that a controller asks the synthesis once per command.

    Parameters
    ----------
    family : GaitFamily
        The family (its grid must vary dx and dtheta, dy fixed at 0).
    refine : bool
        Refine interpolated gaits onto the command (see :meth:`GaitFamily.gait`).
    max_turn : float, optional
        Narrow the turns commanded to |dtheta| <= max_turn [rad per cycle] (the
        prototype: the family's sharpest turns swing the legs through parallel, where
        the servos' quantisation is amplified).
    grid : (float, float), optional
        The command grid (dx [m], dtheta [rad]) per cycle (default ``COMMAND_STEP``); a
        coarser one needs fewer gaits (:meth:`warm` makes them before a real-time run).
    """

    def __init__(self, family: GaitFamily, refine: bool = True,
                 max_turn: float | None = None, grid: tuple[float, float] | None = None):
        if len(family.axes["dy"]) != 1 or family.axes["dy"][0] != 0.0:
            raise ParameterError("family", "a grid over dy", "a family over dx and dtheta "
                                 "with dy = 0 (the follower steers by turning)")
        if family.join is None:
            raise ParameterError("family", "a family without a join", "a family whose "
                                 "members share a join (synthesize-family's default), so "
                                 "that one member can follow another")
        self.family = family
        self.period = family.family.period
        self.grid = COMMAND_STEP if grid is None else (
            finite("grid (dx)", grid[0], low=1e-3, high=0.5),
            finite("--turn-step", grid[1], low=1e-3, high=1.0))
        self.range = family_range(family)
        if max_turn is not None:
            m = finite("--max-turn", max_turn, low=0.0, low_open=True, high=math.pi)
            (x0, x1), (t0, t1) = self.range
            self.range = ((x0, x1), (max(t0, -m), min(t1, m)))
        self.refine = refine
        self._gait = lru_cache(maxsize=4096)(self._make)

    def clip(self, dx: float, dtheta: float) -> tuple[float, float]:
        """The command moved into the family's range and rounded to the command grid.

        Parameters
        ----------
        dx, dtheta : float
            The command per cycle [m, rad].
        """
        (x0, x1), (t0, t1) = self.range
        gx, gt = self.grid
        dx = round(round(min(max(dx, x0), x1) / gx) * gx, 9)
        dtheta = round(round(min(max(dtheta, t0), t1) / gt) * gt, 9)
        return min(max(dx, x0), x1), min(max(dtheta, t0), t1)

    def warm(self, dx: float, progress: Callable[[int, int], None] | None = None) -> int:
        """Make, ahead of a real-time run, the gaits of every turn on the grid at forward
        motion ``dx`` (and the brake); returns how many.

        Parameters
        ----------
        dx : float
            Forward motion per cycle [m].
        progress : callable, optional
            Called with (done, total) after each gait.
        """
        (_, _), (t0, t1) = self.range
        gt = self.grid[1]
        turns = sorted({self.clip(dx, k * gt)[1]
                        for k in range(math.floor(t0 / gt), math.ceil(t1 / gt) + 1)})
        for i, th in enumerate(turns):
            self._gait(*self.clip(dx, th))
            if progress is not None:
                progress(i + 1, len(turns))
        return len(turns)

    def _make(self, dx: float, dtheta: float
              ) -> tuple[Gait, np.ndarray, np.ndarray, bool, bool]:
        """The command's gait, its parameters, and the correction matrix K with which
        x + K s is, to first order, the gait that moves by the command from a start
        velocity s n (n the direction the blades allow at the join, legs still) and ends
        at rest: K = -pinv(J_x) J_s, J_x the residual's Jacobian in the parameters and
        J_s its derivative in s, by forward differences (one batch of simulations).
        Then whether the refinement met its target, and whether the gait is the mirror
        image of the one for (dx, -dtheta) (with that one's x and K): when the
        refinement misses a turn and the join is its own mirror image, the mirror image
        of the opposite turn's gait is exact (the robot is symmetric)."""
        from ..synthesis import Limits, Target
        from ..synthesis.objective import Objective
        from ..synthesis.search import fd_points as _fd_points

        fam = self.family
        x = fam.parameters(dx, 0.0, dtheta)
        target = Target(dx, 0.0, dtheta) if abs(dx) + abs(dtheta) >= 1e-4 else None
        exact = not self.refine or target is None
        if self.refine and target is not None:
            from ..synthesis import UnreachableTarget, synthesize
            try:
                x = synthesize(target, fam.family, robot=fam.robot, cost=fam.cost, start=x,
                               choose=False, join=fam.join).x
                exact = True
            except UnreachableTarget:
                if dtheta != 0.0 and self._symmetric_join():
                    other = self._gait(dx, -dtheta)
                    if other[3] and not other[4]:
                        return (replace(other[0].mirrored(),
                                        name=f"cmd-{dx:+.3f}-{dtheta:+.2f}"),
                                other[1], other[2], True, True)
        gait = fam.family.gait(x, f"cmd-{dx:+.3f}-{dtheta:+.2f}")
        obj = Objective(fam.robot, fam.family, target or Target(1e-3, 0.0, 0.0), Limits(),
                        "path-length", join=fam.join)
        pts, h = _fd_points(obj, x)
        evs = obj.evaluate(pts)
        Jx = np.stack([(e.residual - evs[0].residual) / hj for e, hj in zip(evs[1:], h,
                                                                            strict=True)],
                      axis=1)
        eps = 1e-4
        kick = Objective(fam.robot, fam.family, target or Target(1e-3, 0.0, 0.0),
                         Limits(), "path-length", join=fam.join,
                         initial_velocity=eps * self.direction)
        Js = (kick.evaluate([x])[0].residual - evs[0].residual) / eps
        return gait, x, -np.linalg.pinv(Jx, rcond=1e-9) @ Js, exact, False

    def _symmetric_join(self) -> bool:
        g1, d1, g2, d2 = (float(v) for v in self.family.join.shape)
        return abs(g1 + g2) < 1e-9 and abs(d1 - d2) < 1e-9

    @property
    def direction(self) -> np.ndarray:
        """The unit body velocity the blades allow at the join with the legs still."""
        from ..model.kernels import body_terms

        Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
        body_terms(np.asarray(self.family.join.shape, dtype=float), self.family.robot.params,
                   Mb, Ab)
        n = np.linalg.svd(Ab[:, :3])[2][-1]
        return n / np.linalg.norm(n)

    def brake(self) -> Gait:
        """The brake for the family's robot, from and back to the join shape."""
        from ..gaits.braking import brake_for

        return brake_for(self.family.robot, self.family.join.shape)

    def gait(self, dx: float, dtheta: float, velocity: np.ndarray | None = None,
             playable: Callable[[Gait], bool] | None = None
             ) -> tuple[Gait | None, float, float]:
        """The gait for the command (after :meth:`clip`) and the command used.

        With a body velocity left over at the boundary (a plant unlike the model gathers
        momentum that the family's gaits, periodic from rest, would keep), the gait is
        corrected for that start, to first order (see :meth:`_make`): it moves by the
        command and ends the cycle at rest, on the model (a one-cycle deadbeat
        correction). None if the correction leaves the family's ranges (the caller
        brakes).

        Parameters
        ----------
        dx, dtheta : float
            The command per cycle [m, rad].
        velocity : numpy.ndarray, optional
            The measured body velocity at the boundary [m/s, m/s, rad/s].
        playable : callable, optional
            ``playable(gait)`` says whether the plant can play a gait (the prototype's
            reach, joint limits and servo speeds); a corrected gait it cannot play gives
            way to the command's uncorrected one, and that to None (the caller brakes).
        """
        dx, dtheta = self.clip(dx, dtheta)
        base, x, K, _, mirrored = self._gait(dx, dtheta)
        if playable is not None and not playable(base):
            base = None
        if velocity is None or drift(velocity, self.period) < CORRECT_ABOVE:
            return base, dx, dtheta
        v = np.asarray(velocity, dtype=float)
        if mirrored:  # the correction of the mirror image, mirrored back
            v = v * np.array([1.0, -1.0, -1.0])
        s = float(self.direction @ self.admissible(v))
        name = f"cmd-{dx:+.3f}-{dtheta:+.2f}-corrected"
        try:
            corrected = self.family.family.gait(x + K * s, name)
        except ParameterError:
            return None, dx, dtheta
        if mirrored:
            corrected = replace(corrected.mirrored(), name=name)
        if playable is not None and not playable(corrected):
            return base, dx, dtheta
        return corrected, dx, dtheta

    def admissible(self, velocity: np.ndarray) -> np.ndarray:
        """``velocity`` less its part that the model's blades, at the join shape with the
        legs still, do not allow (least squares; a plant of another hip width measures a
        velocity its own blades allow).

        Parameters
        ----------
        velocity : numpy.ndarray
            Body velocity (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]).
        """
        from ..model.kernels import body_terms

        r0 = np.asarray(self.family.join.shape, dtype=float)
        Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
        body_terms(r0, self.family.robot.params, Mb, Ab)
        A = Ab[:, :3]
        v = np.asarray(velocity, dtype=float)
        return v - np.linalg.pinv(A) @ (A @ v)


@dataclass(frozen=True)
class PurePursuit:
    """The per-cycle steering law.

    Parameters
    ----------
    step : float
        Forward motion per cycle asked for [m] (clipped to the family's range).
    lookahead : float
        How far along the path ahead of the closest point to aim [m].
    goal_tolerance : float
        An open path is done once the robot is this close to its end [m].
    """

    step: float = 0.15
    lookahead: float = 0.4
    goal_tolerance: float = 0.03

    def __post_init__(self) -> None:
        finite("step", self.step, low=0.0, low_open=True, high=2.0)
        finite("lookahead", self.lookahead, low=0.0, low_open=True, high=20.0)
        finite("goal_tolerance", self.goal_tolerance, low=0.0, low_open=True)

    def command(self, path: ReferencePath, pose: np.ndarray) -> tuple[float, float, bool]:
        """(dx, dtheta, done) for the next cycle from ``pose``.

        Parameters
        ----------
        path : ReferencePath
            The path.
        pose : numpy.ndarray
            (x, y, theta) [m, m, rad].
        """
        proj = path.project(pose[0], pose[1])
        if not path.closed:
            end, _ = path.at(path.length)
            to_end = float(np.hypot(*(end - pose[:2])))
            if to_end <= self.goal_tolerance or (path.length - proj.s < 1e-9
                                                 and to_end <= 2 * self.goal_tolerance):
                return 0.0, 0.0, True
        target, _ = path.at(proj.s + self.lookahead)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rel = target - pose[:2]
        bx, by = c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]
        dx = self.step
        if not path.closed:
            dx = min(dx, float(np.hypot(bx, by)))
        dtheta = math.atan2(by, bx - dx)
        return dx, dtheta, False


@dataclass(frozen=True, eq=False)
class FollowResult:
    """A run of a controller along a path.

    Attributes
    ----------
    trajectory : Trajectory
        Every sample of the run (world frame), the usual columns.
    cycle_t : numpy.ndarray
        Cycle boundaries [s], shape (K + 1,).
    cycle_pose : numpy.ndarray
        Poses at the boundaries, shape (K + 1, 3) [m, m, rad].
    commands : numpy.ndarray
        (dx [m], dtheta [rad]) commanded per cycle, shape (K, 2); NaN for a brake.
    cross_track : numpy.ndarray
        Signed cross-track error at each boundary [m], shape (K + 1,).
    reached : bool
        Whether an open path's end was reached (True for a closed path run to its
        cycles).
    path : ReferencePath
        The path.
    wall_time : float
        Wall time [s].
    brakes : int
        Cycles spent braking.
    """

    trajectory: Trajectory
    cycle_t: np.ndarray
    cycle_pose: np.ndarray
    commands: np.ndarray
    cross_track: np.ndarray
    reached: bool
    path: ReferencePath
    wall_time: float = 0.0
    brakes: int = 0

    def summary(self) -> dict:
        """A JSON-ready summary: cycles, time, final pose, cross-track error (RMS, max,
        last) [m], whether the goal was reached."""
        ct = np.abs(self.cross_track)
        return {"cycles": len(self.commands), "duration": float(self.cycle_t[-1]),
                "final_pose": dict(zip(("x", "y", "theta"),
                                       map(float, self.cycle_pose[-1]), strict=True)),
                "cross_track_rms": float(np.sqrt(np.mean(self.cross_track ** 2))),
                "cross_track_max": float(ct.max()), "cross_track_last": float(ct[-1]),
                "reached": self.reached, "brakes": self.brakes,
                "wall_time": self.wall_time}

    def to_csv(self, path: str | Path) -> None:
        """Write the trajectory CSV (the usual columns).

        Parameters
        ----------
        path : str or Path
            The file.
        """
        self.trajectory.to_csv(path)

    def plot(self, path: str | Path, robot=None, title: str = "") -> Path:
        """Write the figure: the path, the robot at each cycle's start, the run, and the
        cross-track error per cycle.

        Parameters
        ----------
        path : str or Path
            The figure file (.png, .svg or .pdf).
        robot : Robot, optional
            Drawn at each cycle boundary (the reference robot by default).
        title : str, optional
            A title.
        """
        from .plots import plot_follow

        return plot_follow(self, path, robot, title)


def _concat(parts: list[Trajectory]) -> Trajectory:
    keep = [parts[0]] + [Trajectory(p.t[1:], p.q[1:], p.qdot[1:], p.contacts[1:])
                         for p in parts[1:]]
    return Trajectory(np.concatenate([p.t for p in keep]),
                      np.concatenate([p.q for p in keep]),
                      np.concatenate([p.qdot for p in keep]),
                      np.concatenate([p.contacts for p in keep]))


def drift(velocity: np.ndarray | None, period: float) -> float:
    """How far a body velocity left over at a cycle boundary carries the robot in one
    cycle, ``size(xi) * T`` [m] (a turn weighs LENGTH_SCALE m per rad); 0 if unknown.

    Parameters
    ----------
    velocity : numpy.ndarray or None
        Body velocity (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]).
    period : float
        The cycle's period T [s].
    """
    if velocity is None:
        return 0.0
    return size(np.asarray(velocity)) * period


def follow_path(path: ReferencePath, chooser: GaitChooser, plant, *, cycles: int = 60,
                law: PurePursuit = PurePursuit(), progress: bool | None = False,
                on_cycle: Callable[[int, np.ndarray, float, float], None] | None = None,
                brake_above: float = BRAKE_ABOVE, adapt: float = ADAPT) -> FollowResult:
    """Drive ``plant`` along ``path``, choosing each cycle's gait from the family.

    Parameters
    ----------
    path : ReferencePath
        The path.
    chooser : GaitChooser
        The controller's gaits.
    plant : SimulatedPlant or any object with ``state`` and ``step(gait)``
        What is driven (one with a ``playable(gait)`` method, the prototype, is only
        given gaits it can play: see :meth:`GaitChooser.gait`; one with a ``rest_drift``
        [m per cycle] counts a velocity below it as rest at the end of an open path,
        default ``CORRECT_ABOVE``).
    cycles : int, optional
        Most cycles to run (an open path stops at its end).
    law : PurePursuit, optional
        The steering law.
    progress : bool or None, optional
        Show a progress bar.
    on_cycle : callable, optional
        Called after each cycle with (cycle, pose, dx, dtheta).
    brake_above : float, optional
        The family's gaits are periodic from rest, so they would keep the momentum that
        a plant unlike the model gathers; each cycle is therefore solved from the
        measured velocity to end at rest (:meth:`GaitChooser.gait`). When the velocity
        left at a boundary would carry the robot further than ``brake_above`` in a cycle
        (:func:`drift`) [m], or no gait corrects it, the next cycle is a brake (two
        touchdowns stop the robot). ``inf``: never brake for speed.
    adapt : float, optional
        Gain in [0, 1) of the bias estimate: the difference between the motion per cycle
        measured and the one commanded (dx, dtheta), low-pass filtered, is taken off the
        next command, so a steady mismatch of the plant (a weak leg's turn) is learned
        instead of fought by the pursuit alone. 0: no adaptation.
    """
    if isinstance(cycles, bool) or not isinstance(cycles, int) or not 1 <= cycles <= 10_000:
        raise ParameterError("cycles", cycles, "a whole number 1..10000")
    # at the end of an open path the robot stops once at rest, as well as the plant can
    # tell (a plant with a noisy velocity, the prototype, says how well: ``rest_drift``)
    rest_drift = float(getattr(plant, "rest_drift", CORRECT_ABOVE))
    wall0 = time.perf_counter()
    parts, poses, times, cmds, ct = [], [plant.state.pose.copy()], [plant.state.t], [], []
    ct.append(path.project(*plant.state.pose[:2]).cross_track)
    reached = path.closed
    brakes = 0
    brake = None
    adapt = finite("adapt", adapt, low=0.0, high=0.99)
    bias = np.zeros(2)
    bar = progress_bar(cycles, "follow", "cycle", show=progress)
    try:
        for k in range(cycles):
            v = plant.state.velocity
            gait = None
            if drift(v, chooser.period) <= brake_above:
                dx, dth, done = law.command(path, plant.state.pose)
                if done and drift(v, chooser.period) < rest_drift:
                    reached = True
                    break
                want = np.array([0.0, 0.0]) if done else np.array([dx, dth]) - bias
                gait, dx, dth = chooser.gait(float(want[0]), float(want[1]), v,
                                             getattr(plant, "playable", None))
            if gait is None:  # too fast, or no gait corrects it: brake
                if brake is None:
                    brake = chooser.brake()
                gait, brakes, dx, dth = brake, brakes + 1, math.nan, math.nan
            before = plant.state.pose.copy()
            parts.append(plant.step(gait))
            pose = plant.state.pose.copy()
            if adapt and math.isfinite(dx):  # learn the plant's steady mismatch
                c, s_ = math.cos(before[2]), math.sin(before[2])
                rel = pose[:2] - before[:2]
                got = np.array([c * rel[0] + s_ * rel[1], pose[2] - before[2]])
                bias += adapt * (got - np.array([dx, dth]) - bias)
            poses.append(pose)
            times.append(plant.state.t)
            cmds.append((dx, dth))
            ct.append(path.project(pose[0], pose[1]).cross_track)
            if on_cycle is not None:
                on_cycle(k, pose, dx, dth)
            bar.update(1)
        else:
            if not path.closed:
                reached = law.command(path, plant.state.pose)[2]
    finally:
        bar.close()
    if not parts:
        raise ParameterError("path", "a path the robot already stands at the end of",
                             "a path to follow")
    return FollowResult(_concat(parts), np.array(times), np.array(poses),
                        np.array(cmds, dtype=float).reshape(-1, 2), np.array(ct), reached,
                        path, time.perf_counter() - wall0, brakes)
