"""From a gait to the six servos: angle and speed series, safe ramps, and the frame plan.

* :func:`gait_series` turns any gait (Type I or II, or a user's) into the servo angles
  and exact servo speeds over time: gamma and d from :meth:`Gait.shape`, the blade height
  from :func:`~rollerblader.hardware.lift.blade_heights`, then the leg's inverse
  kinematics.
* :func:`check_gait` adds the reach/limit checks and the speed report against the
  HS-805BB rating.
* :func:`ramp` moves both legs from one pose to another at a safe servo speed: a leg
  whose (gamma, d) changes steps (lifts its blade, moves, puts it down) so no blade is
  dragged sideways; otherwise it just eases over.
* :func:`plan_playback` builds every frame to send, before anything is sent: hold the safe
  pose, ramp to the gait's start, the gait's cycles, ramp back to the safe pose, hold.
  Every frame is checked (reach, joint and count limits, speed) first; a refusal leaves
  nothing sent.

Steerable blades (docs/steering.md, Hardware): when the calibration declares steering
servos (``left4``/``right4``), every frame also commands them (servo angle = the gait's
delta, 0 outside the gait, turned in during the ramp in and back during the ramp out), in
columns after the six. A gait that steers a blade whose servo is not declared is refused
(:class:`SteeringServoError`), naming the missing servo.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write
from .._validation import ParameterError, RollerbladerError, finite
from ..gaits import Gait
from ..gaits.path import ShapePath
from .calibration import Calibration
from .legs import LEGS, SERVO_NAMES, STEER_SERVO_NAMES, LegGeometry, read_leg_file
from .lift import LiftProfile, blade_heights
from .minissc import check_link
from .poses import SAFE_POSE, Pose, get_pose, poses_from_dict
from .servos import HS805BB, ServoModel, SpeedError, SpeedReport, speed_report
from .streamer import Link, Stop, Streamer, StreamResult

DENSE_RATE = 1000.0      # samples per second of gait time for the speed and reach checks
MAX_DENSE = 200_000      # cap on those samples (long runs: frames are checked as well)
RAMP_SAMPLES = 801       # samples of a ramp's path used to size and check it
MIN_RAMP = 0.5           # shortest ramp [s]


@dataclass(frozen=True, eq=False)
class Rig:
    """The prototype as the playback sees it.

    Parameters
    ----------
    leg : LegGeometry
        Geometry, joint limits and servo zeros (both legs are alike).
    calibration : Calibration
        Servo angle <-> position count, per servo.
    lift : LiftProfile
        How a blade is lifted while it is up.
    poses : mapping of str to Pose
        Named poses; ``safe`` is where playback starts and ends.
    model : ServoModel
        The servos' speed rating.
    """

    leg: LegGeometry = field(default_factory=LegGeometry)
    calibration: Calibration = field(default_factory=Calibration.from_toml)
    lift: LiftProfile = field(default_factory=LiftProfile)
    poses: Mapping[str, Pose] = field(default_factory=dict)
    model: ServoModel = HS805BB

    def __post_init__(self) -> None:
        if not self.poses:
            _, table = read_leg_file(None)
            object.__setattr__(self, "poses", poses_from_dict(table, self.leg))

    @classmethod
    def load(cls, leg_file: str | Path | None = None,
             calibration_file: str | Path | None = None,
             lift: LiftProfile | None = None) -> Rig:
        """A rig from a leg file and a calibration file (the documented defaults if None).

        Parameters
        ----------
        leg_file : str or pathlib.Path, optional
            Leg file (TOML); the shipped ``data/leg.toml`` when None.
        calibration_file : str or pathlib.Path, optional
            Calibration file (TOML); the shipped ``data/calibration.toml`` when None.
        lift : LiftProfile, optional
            How a blade is lifted; the default profile when None.
        """
        leg, table = read_leg_file(leg_file)
        return cls(leg=leg, calibration=Calibration.from_toml(calibration_file),
                   lift=lift or LiftProfile(), poses=poses_from_dict(table, leg))

    def pose(self, name: str) -> Pose:
        """A named pose of the rig (``safe``, ``lifted``, ...), or a ParameterError listing
        the known ones.

        Parameters
        ----------
        name : str
            The pose's name.
        """
        return get_pose(dict(self.poses), name)


@dataclass(frozen=True, eq=False)
class ServoSeries:
    """A motion of both legs, sampled.

    Attributes
    ----------
    t : ndarray (n,)
        Times [s].
    task, task_rate : ndarray (n, 2, 3)
        Per leg (left, right): (gamma, d, height) [rad, m, m] and their rates.
    joints, joint_rates : ndarray (n, 2, 3)
        Per leg: (alpha1, alpha2, alpha3) [rad] and [rad/s].
    servo, servo_rates : ndarray (n, 6)
        The six servo angles [rad] and exact speeds [rad/s], order ``left1 .. right3``.
    down : ndarray of bool (n, 2)
        Whether each blade is on the ground.
    """

    t: np.ndarray
    task: np.ndarray
    task_rate: np.ndarray
    joints: np.ndarray
    joint_rates: np.ndarray
    servo: np.ndarray
    servo_rates: np.ndarray
    down: np.ndarray

    def speeds(self, model: ServoModel = HS805BB, voltage: float = 4.8,
               speed_fraction: float = 1.0, what: str = "the motion") -> SpeedReport:
        """Peak speed of each servo against the rated speed (see
        :func:`~rollerblader.hardware.servos.speed_report`).

        Parameters
        ----------
        model : ServoModel, optional
            The servos' speed rating (default the HS-805BB's).
        voltage : float, optional
            Supply voltage [V], within the model's rated range (default 4.8 V).
        speed_fraction : float, optional
            Fraction (0, 1] of the no-load rating that is allowed (default 1).
        what : str, optional
            Name of the motion in the report's title.
        """
        return speed_report(self.t, self.servo_rates, SERVO_NAMES, voltage, speed_fraction,
                            model, what)


def solve_series(leg: LegGeometry, t: np.ndarray, task: np.ndarray, task_rate: np.ndarray,
                 down: np.ndarray | None = None, when: str = "") -> ServoSeries:
    """Joint and servo angles and speeds of task series (n, 2, 3), reach-checked.

    Parameters
    ----------
    leg : LegGeometry
        The legs' geometry (both alike).
    t : numpy.ndarray, shape (n,)
        Sample times [s].
    task : numpy.ndarray, shape (n, 2, 3)
        (gamma, d, height) of each leg [rad, m, m].
    task_rate : numpy.ndarray, shape (n, 2, 3)
        Their rates [rad/s, m/s, m/s].
    down : numpy.ndarray of bool, shape (n, 2), optional
        Which blades are down at each sample (all when None).
    when : str, optional
        What the series is, for messages.

    Raises
    ------
    ReachError
        Naming the leg, the time and the target of the first sample out of reach.
    """
    t = np.asarray(t, dtype=float)
    joints = np.empty_like(task)
    for i, side in enumerate(LEGS):
        joints[:, i] = leg.solve(side, task[:, i], t, when)
    jrates = leg.joint_rates(joints, task_rate)
    servo = leg.servo_from_joints(joints).reshape(len(t), 6)
    srates = leg.servo_rates(jrates).reshape(len(t), 6)
    if down is None:
        down = task[:, :, 2] <= 0.0
    return ServoSeries(t, task, task_rate, joints, jrates, servo, srates, down)


def gait_task(gait: Gait, t: np.ndarray, lift: LiftProfile
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both legs' (gamma, d, height) and rates at gait times ``t``, and which are down.

    Parameters
    ----------
    gait : Gait
        The gait.
    t : numpy.ndarray, shape (n,)
        Gait times [s].
    lift : LiftProfile
        How a blade is lifted while it is up.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    sample = gait.shape(t)
    r, rd = sample.r.reshape(len(t), 4), sample.rdot.reshape(len(t), 4)
    h, hd, down = blade_heights(gait, t, lift)
    task = np.stack([np.stack([r[:, 0], r[:, 1], h[:, 0]], -1),
                     np.stack([r[:, 2], r[:, 3], h[:, 1]], -1)], axis=1)
    rate = np.stack([np.stack([rd[:, 0], rd[:, 1], hd[:, 0]], -1),
                     np.stack([rd[:, 2], rd[:, 3], hd[:, 1]], -1)], axis=1)
    return task, rate, down


def gait_series(gait: Gait, leg: LegGeometry, lift: LiftProfile, t: np.ndarray
                ) -> ServoSeries:
    """The six servo angles and speeds of ``gait`` at gait times ``t`` [s].

    Parameters
    ----------
    gait : Gait
        Any gait (its shape path and contact schedule are read).
    leg : LegGeometry
        The prototype leg's dimensions and joint limits.
    lift : LiftProfile
        How high a blade is carried while it is up.
    t : ndarray
        Gait times [s].

    Raises
    ------
    ReachError
        If a leg cannot reach the gait's pose at some time (leg, time and target named).
    """
    task, rate, down = gait_task(gait, t, lift)
    return solve_series(leg, t, task, rate, down, f"in gait {gait.name!r}")


def dense_times(duration: float, extra: np.ndarray | None = None) -> np.ndarray:
    """Sample times over [0, duration] for the checks: DENSE_RATE per second (capped).

    Parameters
    ----------
    duration : float
        Length of the span [s].
    extra : numpy.ndarray, optional
        Times [s] to include as well (e.g. contact events).
    """
    n = int(min(MAX_DENSE, max(200, math.ceil(duration * DENSE_RATE)))) + 1
    t = np.linspace(0.0, duration, n)
    if extra is not None and len(extra):
        t = np.union1d(t, extra)
    return t


@dataclass(frozen=True, eq=False)
class GaitCheck:
    """The outcome of checking a gait on the prototype.

    Attributes
    ----------
    gait : Gait
    cycles : int
    series : ServoSeries
        Dense samples over the cycles (reach already checked).
    counts : ndarray (n, 6)
        Position counts of those samples (limits already checked).
    speeds : SpeedReport
        Peak speed of each servo against the rating.
    rig : Rig
        The prototype the gait was checked on.
    """

    gait: Gait
    cycles: int
    series: ServoSeries
    counts: np.ndarray
    speeds: SpeedReport
    rig: Rig

    def reach_table(self) -> str:
        """Range of each joint and servo used, against its limits."""
        leg = self.rig.leg
        j = self.series.joints
        lines = [f"joint ranges of gait {self.gait.name!r} over {self.cycles} cycle(s) "
                 f"(deg; limits in brackets)"]
        limits = (leg.gamma_limits, leg.alpha2_limits, leg.alpha3_limits)
        for i, side in enumerate(LEGS):
            parts = []
            for k, name in enumerate(("alpha1", "alpha2", "alpha3")):
                lo, hi = np.degrees(j[:, i, k].min()), np.degrees(j[:, i, k].max())
                llo, lhi = np.degrees(limits[k])
                parts.append(f"{name} {lo:+6.1f}..{hi:+6.1f} [{llo:+.0f}..{lhi:+.0f}]")
            task = self.series.task[:, i]
            parts.append(f"d {task[:, 1].min():.3f}..{task[:, 1].max():.3f} m, "
                         f"height {task[:, 2].min():.3f}..{task[:, 2].max():.3f} m")
            lines.append(f"  {side:<6}" + "  ".join(parts))
        lines.append("servo positions used (counts; limits in brackets)")
        cal = self.rig.calibration
        for k, s in enumerate(cal.servos):
            c = self.counts[:, k]
            ang = np.degrees(self.series.servo[:, k])
            lines.append(f"  {s.name:<7} channel {s.channel}: {c.min():3d}..{c.max():3d} "
                         f"[{s.min}..{s.max}]  angle {ang.min():+6.1f}..{ang.max():+6.1f} deg")
        return "\n".join(lines)


class SteeringServoError(RollerbladerError):
    """A gait steers a blade the calibration has no steering servo for, or turns one
    faster than its servo can."""


def _steering_path(gait: Gait) -> ShapePath:
    """delta1(t), delta2(t) [rad] of any gait as a two-variable path of period T: a gait's
    own steering, or a sequence's members' laid end to end (0 where a member has none)."""
    return ShapePath((gait.period, gait.period), tuple(gait.steering_segments()))


def _steered_blades(gait: Gait) -> tuple[bool, bool]:
    """Whether the gait turns each blade (any piece of its delta not identically 0)."""
    return tuple(any(s.amplitude != 0.0 or any(c != 0.0 for c in s.poly) for s in segs)
                 for segs in gait.steering_segments())


def steering_columns(gait: Gait, calibration: Calibration, t: np.ndarray) -> np.ndarray:
    """The steering servos' angles (n, k) [rad] at gait times ``t``: delta of the blade
    of each steering servo the calibration declares (0 for a gait without steering), for
    a gait or a gait sequence (its members' steering end to end).

    Parameters
    ----------
    gait : Gait
        The gait or gait sequence.
    calibration : Calibration
        Its ``steering`` servos give the columns, in order.
    t : numpy.ndarray, shape (n,)
        Gait times [s].

    Raises
    ------
    SteeringServoError
        If the gait steers a blade whose servo (``left4``/``right4``) is not declared.
    """
    t = np.asarray(t, dtype=float)
    turned = _steered_blades(gait) if gait.steers else (False, False)
    for blade, side in enumerate(LEGS):
        if turned[blade] and calibration.steering_servo(blade) is None:
            raise SteeringServoError(
                f"gait {gait.name!r} steers the {side} blade, but calibration "
                f"{calibration.source} has no steering servo {STEER_SERVO_NAMES[blade]}: "
                f"declare it in a [servo.{STEER_SERVO_NAMES[blade]}] table "
                "(docs/steering.md), or play a gait with fixed blades")
    cols = np.zeros((len(t), len(calibration.steering)))
    if gait.steers and cols.shape[1] and len(t):
        delta = _steering_path(gait)(t).r.reshape(len(t), 2)
        for k, s in enumerate(calibration.steering):
            cols[:, k] = delta[:, STEER_SERVO_NAMES.index(s.name)]
    return cols


def _check_steering_speed(gait: Gait, rig: Rig, voltage: float,
                          speed_fraction: float) -> None:
    cal = rig.calibration
    if not gait.steers or not cal.steering:
        return
    limit = speed_fraction * rig.model.rated_speed(voltage)
    rates = gait.peak_steering_rates  # a sequence's: its members' largest
    for s in cal.steering:
        need = rates[STEER_SERVO_NAMES.index(s.name)]
        if need > limit:
            raise SteeringServoError(
                f"servo {s.name} (channel {s.channel}) would turn its blade at "
                f"{math.degrees(need):.0f} deg/s in gait {gait.name!r}, faster than "
                f"{math.degrees(limit):.0f} deg/s ({speed_fraction:g} of the rated speed at "
                f"{voltage:g} V): slow the gait down (a longer period)")


def check_gait(gait: Gait, rig: Rig, cycles: int = 1, voltage: float = 4.8,
               speed_fraction: float = 1.0, extra_times: np.ndarray | None = None
               ) -> GaitCheck:
    """Check a gait against the prototype: reach, joint limits, count limits, speeds.

    Parameters
    ----------
    gait : Gait
        Any gait.
    rig : Rig
        The prototype.
    cycles : int
        Number of cycles (gait time 0 .. cycles * period).
    voltage : float
        Servo supply [V], 4.8 .. 6.0.
    speed_fraction : float
        Fraction of the rated no-load speed allowed, (0, 1].
    extra_times : array, optional
        More gait times to check (the frame times of a playback).

    Raises
    ------
    ReachError, LimitError
        For a pose out of reach or past a limit (named: leg or servo, time, target).
    ParameterError
        For a voltage outside 4.8 .. 6.0 V, or bad arguments.

    The speed report is returned, not raised: see :meth:`SpeedReport.refusal`.
    """
    cycles = _cycles(cycles)
    rig.model.rated_speed(voltage)  # refuse a bad voltage before any work
    t = dense_times(cycles * gait.period, extra_times)
    steer = steering_columns(gait, rig.calibration, t)  # refuses a missing steering servo
    _check_steering_speed(gait, rig, voltage, speed_fraction)
    series = gait_series(gait, rig.leg, rig.lift, t)
    counts = rig.calibration.to_counts(series.servo, t, f"in gait {gait.name!r}")
    if steer.shape[1]:
        rig.calibration.to_counts(np.hstack([series.servo, steer]), t,
                                  f"in gait {gait.name!r}")
    report = series.speeds(rig.model, voltage, speed_fraction, f"gait {gait.name!r}")
    return GaitCheck(gait, cycles, series, counts, report, rig)


def _cycles(cycles: int) -> int:
    if isinstance(cycles, bool) or not isinstance(cycles, int) or not 1 <= cycles <= 100_000:
        raise ParameterError("cycles", cycles, "an integer in 1..100000")
    return cycles


# -- ramps --------------------------------------------------------------------------------
def _ease(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u = np.clip(u, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * u)), 0.5 * np.pi * np.sin(np.pi * u)


@dataclass(frozen=True)
class RampPath:
    """A path of both legs from ``start`` to ``end`` (each (2, 3): gamma, d, height),
    parametrised by s in [0, 1].

    A leg whose (gamma, d) changes steps: over the first quarter its blade rises to
    ``max(clearance, start height, end height)``, over the middle half (gamma, d) move,
    over the last quarter the blade comes down to its end height; each piece eases in and
    out ((1 - cos)/2), so the path starts and ends at rest. A leg whose (gamma, d) stays
    put eases its height over the whole ramp.

    Parameters
    ----------
    start : numpy.ndarray, shape (2, 3)
        Start pose of each leg (gamma [rad], d [m], height [m]).
    end : numpy.ndarray, shape (2, 3)
        End pose of each leg, same units.
    clearance : float
        Height a stepping blade rises to at least [m].
    """

    start: np.ndarray
    end: np.ndarray
    clearance: float

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Task (n, 2, 3) and its derivative with respect to s (n, 2, 3)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        task = np.empty((len(s), 2, 3))
        dtask = np.empty((len(s), 2, 3))
        for i in range(2):
            a, b = np.asarray(self.start[i], float), np.asarray(self.end[i], float)
            moving = abs(b[0] - a[0]) > 1e-9 or abs(b[1] - a[1]) > 1e-9
            if not moving or self.clearance <= 0.0:
                e, de = _ease(s)
                task[:, i] = a + np.outer(e, b - a)
                dtask[:, i] = np.outer(de, b - a)
                continue
            top = max(self.clearance, a[2], b[2])
            e1, de1 = _ease(s / 0.25)
            e2, de2 = _ease((s - 0.25) / 0.5)
            e3, de3 = _ease((s - 0.75) / 0.25)
            de1 = np.where((s > 0) & (s < 0.25), de1 / 0.25, 0.0)
            de2 = np.where((s > 0.25) & (s < 0.75), de2 / 0.5, 0.0)
            de3 = np.where((s > 0.75) & (s < 1), de3 / 0.25, 0.0)
            task[:, i, :2] = a[:2] + np.outer(e2, b[:2] - a[:2])
            dtask[:, i, :2] = np.outer(de2, b[:2] - a[:2])
            task[:, i, 2] = np.where(s <= 0.5, a[2] + e1 * (top - a[2]),
                                     top + e3 * (b[2] - top))
            dtask[:, i, 2] = np.where(s <= 0.5, de1 * (top - a[2]), de3 * (b[2] - top))
        return task, dtask


@dataclass(frozen=True, eq=False)
class Ramp:
    """A ramp sized to a safe speed.

    Attributes
    ----------
    path : RampPath
    duration : float
        [s]; 0 when start and end are the same pose.
    series : ServoSeries
        Dense samples over the ramp (reach checked), in ramp time [s].
    """

    path: RampPath
    duration: float
    series: ServoSeries | None

    def frames(self, leg: LegGeometry, rate: float) -> tuple[np.ndarray, np.ndarray]:
        """Task (m, 2, 3) and servo angles (m, 6) at ``rate`` [Hz], from the first frame
        after the start to the end pose inclusive (m = 0 for an empty ramp).

        Parameters
        ----------
        leg : LegGeometry
            The legs' geometry (both alike).
        rate : float
            Frames per second [Hz].
        """
        if self.duration <= 0.0:
            return np.empty((0, 2, 3)), np.empty((0, 6))
        m = max(1, math.ceil(self.duration * rate - 1e-9))
        s = np.arange(1, m + 1) / m
        task, _ = self.path(s)
        joints = np.stack([leg.inverse(task[:, i, 0], task[:, i, 1], task[:, i, 2])
                           for i in range(2)], axis=1)
        return task, leg.servo_from_joints(joints).reshape(m, 6)


def ramp(leg: LegGeometry, start: np.ndarray, end: np.ndarray, safe_speed: float,
         clearance: float, when: str = "ramp", min_duration: float = MIN_RAMP) -> Ramp:
    """A ramp from ``start`` to ``end`` (each (2, 3)) whose fastest servo turns at
    ``safe_speed`` [rad/s] (or slower, for the shortest ramp ``min_duration`` [s]).

    Parameters
    ----------
    leg : LegGeometry
        The leg whose inverse kinematics turns poses into servo angles.
    start, end : ndarray (2, 3)
        Task-space poses (gamma [rad], d [m], blade height [m]) of both legs.
    safe_speed : float
        Speed of the fastest servo [rad/s].
    clearance : float
        Height a blade is lifted to while it travels [m].
    when : str
        Name of the ramp in error messages.
    min_duration : float
        Shortest ramp [s].

    Raises
    ------
    ReachError
        If some pose along the way is out of reach (``when`` names the ramp).
    """
    safe_speed = finite("safe_speed", safe_speed, low=0.0, low_open=True)
    start, end = np.asarray(start, float), np.asarray(end, float)
    path = RampPath(start, end, clearance)
    if np.allclose(start, end, atol=1e-9, rtol=0.0):
        return Ramp(path, 0.0, None)
    s = np.linspace(0.0, 1.0, RAMP_SAMPLES)
    task, dtask = path(s)
    unit = solve_series(leg, s, task, dtask, None, when)  # rates per unit of s
    peak = float(np.abs(unit.servo_rates).max())
    duration = max(min_duration, peak / safe_speed)
    t = s * duration
    series = ServoSeries(t, task, dtask / duration, unit.joints, unit.joint_rates / duration,
                         unit.servo, unit.servo_rates / duration, unit.down)
    return Ramp(path, duration, series)


# -- the frame plan -----------------------------------------------------------------------
@dataclass(frozen=True)
class PlaybackOptions:
    """How a gait is played.

    Parameters
    ----------
    rate : float
        Frames per second [Hz]; each frame commands all six servos.
    cycles : int
        Gait cycles to play.
    voltage : float
        Servo supply [V], 4.8 .. 6.0 (the HS-805BB's rated range).
    speed_fraction : float
        Fraction of the rated no-load speed a gait may use, (0, 1].
    safe_speed : float
        Fastest servo speed during ramps [rad/s].
    safe_pose : str
        Name of the pose playback starts and ends at.
    settle : float
        Time the safe pose is held before the ramp in [s] (servos that were elsewhere at
        power-up move there at their own speed meanwhile).
    hold : float
        Time the safe pose is held at the end [s].
    """

    rate: float = 40.0
    cycles: int = 1
    voltage: float = 4.8
    speed_fraction: float = 1.0
    safe_speed: float = math.radians(60.0)
    safe_pose: str = SAFE_POSE
    settle: float = 1.0
    hold: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate", finite("rate", self.rate, low=1.0, high=200.0))
        _cycles(self.cycles)
        finite("voltage", self.voltage)
        finite("speed_fraction", self.speed_fraction, low=0.0, high=1.0, low_open=True)
        object.__setattr__(self, "safe_speed", finite(
            "safe_speed", self.safe_speed, low=math.radians(5.0), high=math.radians(300.0)))
        object.__setattr__(self, "settle", finite("settle", self.settle, low=0.0, high=60.0))
        object.__setattr__(self, "hold", finite("hold", self.hold, low=0.0, high=60.0))


@dataclass(frozen=True, eq=False)
class Plan:
    """Every frame of a playback, checked, before anything is sent.

    Attributes
    ----------
    rate : float
        Frames per second [Hz]; frame k is due at ``k / rate`` after the stream starts.
    phase : ndarray of str (n,)
        ``settle``, ``ramp-in``, ``gait``, ``ramp-out`` or ``hold``.
    gait_time : ndarray (n,)
        Gait time of each gait frame [s] (NaN elsewhere).
    task : ndarray (n, 2, 3)
        Commanded (gamma, d, height) per leg.
    servo : ndarray (n, 6) or (n, 6 + k)
        Commanded servo angles [rad] (before rounding to counts), then those of the k
        steering servos the calibration declares.
    counts : ndarray of int (n, 6) or (n, 6 + k)
        Position counts sent, in servo order; ``channels`` gives their servo numbers.
    check : GaitCheck
        The gait's check (speed report included).
    ramps : (Ramp, Ramp)
        Ramp in and ramp out.
    rig : Rig
        The prototype the plan is for.
    options : PlaybackOptions
        The options the plan was made with.
    """

    rate: float
    phase: np.ndarray
    gait_time: np.ndarray
    task: np.ndarray
    servo: np.ndarray
    counts: np.ndarray
    check: GaitCheck
    ramps: tuple[Ramp, Ramp]
    rig: Rig
    options: PlaybackOptions

    def __len__(self) -> int:
        return len(self.counts)

    @property
    def t(self) -> np.ndarray:
        """When each frame is due, from the start of the stream [s]."""
        return np.arange(len(self)) / self.rate

    @property
    def duration(self) -> float:
        return (len(self) - 1) / self.rate

    @property
    def channels(self) -> tuple[int, ...]:
        """The MiniSSC II numbers of the servos of each column of ``counts``."""
        return tuple(s.channel for s in self.servos)

    @property
    def servos(self) -> tuple:
        """The calibrations of the servos of each column of ``counts`` (the six, then
        any steering servos)."""
        return self.rig.calibration.all_servos[:self.counts.shape[1]]

    def frame_label(self, k: int) -> str:
        """Where frame ``k`` is, for messages: stream time, phase, gait time.

        Parameters
        ----------
        k : int
            Frame number, from 0.
        """
        s = f"t={k / self.rate:.3f} s ({self.phase[k]}"
        if self.phase[k] == "gait":
            g = self.gait_time[k]
            period = self.check.gait.period
            s += f", gait time {g:.3f} s, cycle {min(int(g // period) + 1, self.options.cycles)}"
        return s + f", frame {k + 1} of {len(self)})"

    def ramp_to_safe(self, k: int) -> np.ndarray:
        """Counts (m, 6 + k) of a ramp from frame ``k``'s pose to the safe pose at the safe
        speed (the abort path); a straight line in servo space if the stepping path is
        out of reach.

        Parameters
        ----------
        k : int
            Frame number, from 0, at which the abort starts.
        """
        rig, opt = self.rig, self.options
        safe = rig.pose(opt.safe_pose).task
        try:
            r = ramp(rig.leg, self.task[k], safe, opt.safe_speed, rig.lift.clearance,
                     "abort ramp")
            _, servo = r.frames(rig.leg, self.rate)
            extra = self.servo.shape[1] - servo.shape[1]
            if extra:  # steering servos turn back to 0 along the same easing
                ease = _ease(np.arange(1, len(servo) + 1) / max(1, len(servo)))[0]
                servo = np.hstack([servo, np.outer(1.0 - ease, self.servo[k, 6:])])
            return rig.calibration.to_counts(servo, when="abort ramp")
        except RollerbladerError:  # fall back to the always-valid straight line
            return servo_line(self.counts[k], self.counts[-1], rig.calibration,
                              opt.safe_speed, self.rate)

    def to_csv(self, path: str | Path) -> Path:
        """The commanded frames as CSV: ``t_s,phase,gait_time_s`` then, per servo, its
        position count and angle in degrees.

        Parameters
        ----------
        path : str or pathlib.Path
            The CSV file to write.
        """
        names = [s.name for s in self.servos]

        def write(fh) -> None:
            w = csv.writer(fh)
            w.writerow(["t_s", "phase", "gait_time_s"] + [f"{n}_count" for n in names]
                       + [f"{n}_deg" for n in names])
            for k in range(len(self)):
                g = "" if math.isnan(self.gait_time[k]) else f"{self.gait_time[k]:.6f}"
                w.writerow([f"{k / self.rate:.6f}", self.phase[k], g]
                           + [int(c) for c in self.counts[k]]
                           + [f"{math.degrees(a):.4f}" for a in self.servo[k]])
        return atomic_write(path, write, "plan CSV", newline="")

    def summary(self) -> dict[str, Any]:
        """The plan's frames by phase, JSON-ready.

        Returns
        -------
        dict
            ``frames`` in all, ``rate_hz`` [Hz], ``duration_s`` (first frame to last) [s],
            ``phase_frames`` (frames of ``settle``, ``ramp-in``, ``gait``, ``ramp-out``
            and ``hold``), ``ramp_in_s`` and ``ramp_out_s`` (the ramps' durations) [s],
            ``cycles`` and ``period_s`` (the gait's cycles and period [s]).
        """
        return {
            "frames": len(self),
            "rate_hz": self.rate,
            "duration_s": self.duration,
            "phase_frames": {p: int((self.phase == p).sum())
                             for p in ("settle", "ramp-in", "gait", "ramp-out", "hold")},
            "ramp_in_s": self.ramps[0].duration,
            "ramp_out_s": self.ramps[1].duration,
            "cycles": self.options.cycles,
            "period_s": self.check.gait.period,
        }

    def report(self) -> str:
        """One line for the terminal (also ``str(plan)``): :meth:`summary` in words."""
        s = self.summary()
        n = s["phase_frames"]
        return (f"{s['frames']} frames at {s['rate_hz']:g} Hz ({s['duration_s']:.2f} s): "
                f"settle {n['settle']}, ramp in {n['ramp-in']} ({s['ramp_in_s']:.2f} s), "
                f"gait {n['gait']} ({s['cycles']} x {s['period_s']:g} s), "
                f"ramp out {n['ramp-out']} ({s['ramp_out_s']:.2f} s), hold {n['hold']}")

    def __str__(self) -> str:
        return self.report()


def servo_line(start: np.ndarray, end: np.ndarray, calibration: Calibration,
               safe_speed: float, rate: float) -> np.ndarray:
    """Counts (m, 6) along a straight line in servo space from counts ``start`` to ``end``
    at ``safe_speed`` [rad/s]; stays within the limits since both ends do.

    Parameters
    ----------
    start : numpy.ndarray, shape (6,)
        Position counts at the start.
    end : numpy.ndarray, shape (6,)
        Position counts at the end.
    calibration : Calibration
        Servo angle <-> count of each servo.
    safe_speed : float
        Servo speed along the line [rad/s].
    rate : float
        Frames per second [Hz].
    """
    a0, a1 = calibration.to_angles(start)[0], calibration.to_angles(end)[0]
    duration = max(MIN_RAMP, float(np.abs(a1 - a0).max()) / safe_speed)
    m = max(1, math.ceil(duration * rate))
    s = np.arange(1, m + 1) / m
    return calibration.to_counts(a0 + np.outer(s, a1 - a0))


def plan_playback(gait: Gait, rig: Rig, options: PlaybackOptions = PlaybackOptions()
                  ) -> Plan:
    """All frames of a playback of ``gait``, every one checked before any is sent.

    Parameters
    ----------
    gait : Gait
        The gait to play.
    rig : Rig
        Leg geometry, calibration, lift profile and named poses of the robot.
    options : PlaybackOptions
        Rate, cycles, supply voltage, speed margin, safe pose.

    Raises
    ------
    SpeedError
        If the gait needs a servo faster than rated (which, when, by how much).
    ReachError, LimitError
        If a pose of the gait or of a ramp is out of reach or past a limit.
    SteeringServoError
        If the gait steers a blade the calibration has no steering servo for, or turns
        one faster than rated.
    ParameterError
        For bad options (voltage outside 4.8 .. 6.0 V, unknown safe pose, ...).
    """
    opt = options
    rate = opt.rate
    safe = rig.pose(opt.safe_pose)
    total = opt.cycles * gait.period
    k_gait = max(1, math.ceil(total * rate - 1e-9))
    g_times = np.minimum(np.arange(0, k_gait + 1) / rate, total)
    check = check_gait(gait, rig, opt.cycles, opt.voltage, opt.speed_fraction, g_times)
    if not check.speeds.ok:
        raise SpeedError(check.speeds)
    g_task, _, _ = gait_task(gait, g_times, rig.lift)
    g_joints = np.stack([rig.leg.inverse(*(g_task[:, i, c] for c in range(3)))
                         for i in range(2)], axis=1)
    g_servo = rig.leg.servo_from_joints(g_joints).reshape(len(g_times), 6)
    start, end = g_task[0], g_task[-1]
    r_in = ramp(rig.leg, safe.task, start, opt.safe_speed, rig.lift.clearance,
                f"ramp from pose {safe.name!r} to the start of gait {gait.name!r}")
    r_out = ramp(rig.leg, end, safe.task, opt.safe_speed, rig.lift.clearance,
                 f"ramp from the end of gait {gait.name!r} to pose {safe.name!r}")
    g_steer = steering_columns(gait, rig.calibration, g_times)
    if g_steer.shape[1]:  # long enough ramps for the blades to turn in and out too
        peak = float(_ease(np.array([0.5]))[1][0])
        r_in, r_out = (Ramp(r.path, max(r.duration, MIN_RAMP if turn.any() else 0.0,
                                        float(np.abs(turn).max()) * peak / opt.safe_speed),
                            r.series)
                       for r, turn in ((r_in, g_steer[0]), (r_out, g_steer[-1])))
    s_task = safe.task[None]
    s_joints = np.stack([rig.leg.solve(side, safe.task[i], when=f"pose {safe.name!r}")
                         for i, side in enumerate(LEGS)], axis=1)
    s_servo = rig.leg.servo_from_joints(s_joints).reshape(1, 6)
    n_settle = max(1, round(opt.settle * rate))
    n_hold = max(1, round(opt.hold * rate))
    in_task, in_servo = r_in.frames(rig.leg, rate)
    out_task, out_servo = r_out.frames(rig.leg, rate)
    parts = [("settle", np.repeat(s_task, n_settle, 0), np.repeat(s_servo, n_settle, 0)),
             ("ramp-in", in_task, in_servo),
             ("gait", g_task[1:], g_servo[1:]),
             ("ramp-out", out_task, out_servo),
             ("hold", np.repeat(s_task, n_hold, 0), np.repeat(s_servo, n_hold, 0))]
    phase = np.concatenate([np.full(len(p[1]), p[0], dtype=object) for p in parts])
    task = np.concatenate([p[1] for p in parts])
    servo = np.concatenate([p[2] for p in parts])
    if g_steer.shape[1]:
        ease_in = _ease(np.arange(1, len(in_servo) + 1) / max(1, len(in_servo)))[0]
        ease_out = _ease(np.arange(1, len(out_servo) + 1) / max(1, len(out_servo)))[0]
        steer = np.concatenate([np.zeros((n_settle, g_steer.shape[1])),
                                np.outer(ease_in, g_steer[0]), g_steer[1:],
                                np.outer(1.0 - ease_out, g_steer[-1]),
                                np.zeros((n_hold, g_steer.shape[1]))])
        servo = np.hstack([servo, steer])
    gait_time = np.full(len(phase), np.nan)
    gait_time[phase == "gait"] = g_times[1:]
    t = np.arange(len(phase)) / rate
    counts = np.empty(servo.shape, dtype=np.int64)
    for name in ("settle", "ramp-in", "gait", "ramp-out", "hold"):
        sel = phase == name
        if sel.any():
            counts[sel] = rig.calibration.to_counts(servo[sel], t[sel], f"{name} frame")
    for r, name in ((r_in, "ramp in"), (r_out, "ramp out")):
        if r.series is not None:
            rig.calibration.to_counts(r.series.servo, r.series.t, name)
    return Plan(rate, phase, gait_time, task, servo, counts, check, (r_in, r_out), rig, opt)


def pose_servo(rig: Rig, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint angles (2, 3), servo angles (6,) [rad] and counts (6,) of a pose, checked.

    Parameters
    ----------
    rig : Rig
        The prototype.
    pose : Pose
        The pose.
    """
    joints = np.stack([rig.leg.solve(side, pose.task[i], when=f"pose {pose.name!r}")[0]
                       for i, side in enumerate(LEGS)])
    servo = rig.leg.servo_from_joints(joints).reshape(6)
    counts = rig.calibration.to_counts(servo[None], when=f"pose {pose.name!r}")[0]
    return joints, servo, counts


def stream_plan(plan: Plan, link: Link, stop: Stop | None = None,
                clock: Callable[[], float] | None = None,
                sleep: Callable[[float], object] | None = None,
                on_frame: Callable[[int, int], None] | None = None,
                record: Callable[[float, float, int, np.ndarray], None] | None = None
                ) -> StreamResult:
    """Stream a plan's frames on ``link`` at its rate; on a stop request, ramp from the
    last pose sent to the safe pose (:meth:`Plan.ramp_to_safe`). The link is closed at
    the end in every case; a dropped link is in :attr:`StreamResult.error`.

    Parameters
    ----------
    plan : Plan
        The checked frames (see :func:`plan_playback`).
    link : Link
        Where the bytes go (a serial port, a socket, or a dry run).
    stop : Stop, optional
        A stop request to watch (Ctrl-C, SIGTERM, a test).
    clock, sleep : callables, optional
        Time source [s] and sleep function (injectable for tests; default: monotonic).
    on_frame : callable, optional
        Called as ``on_frame(i, n)`` after each frame.
    record : callable, optional
        Called as each frame is sent (send time, deadline, plan index or -1, counts); a
        :class:`~rollerblader.hardware.record.SentLog` writes them to a CSV as they go.

    Raises
    ------
    ParameterError
        If the link has a baud rate (a :class:`SerialLink`) too slow for the plan's rate;
        the link is closed untouched.
    """
    baud = getattr(link, "baud", None)
    if baud is not None:
        try:
            check_link(baud, plan.rate, len(plan.channels))
        except ParameterError:
            link.close(flush=False)
            raise
    streamer = Streamer(link, plan.channels, plan.rate, stop, clock, sleep, on_frame, record)
    return streamer.run(plan.counts, plan.ramp_to_safe)
