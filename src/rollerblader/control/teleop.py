"""Teleoperation: a velocity command (forward speed, turn rate) turned into gaits of a
family, blended at cycle boundaries.

At each cycle boundary the latest command is read: ``drive`` with (v [m/s], omega
[rad/s]) asks the family for the motion (v T, 0, omega T) per cycle (clipped to its
grid; corrected from the measured velocity to end the cycle at rest, as the path
follower does); ``coast`` lifts the blades and holds the join shape (the robot rolls on
with its momentum); ``brake`` stops it (two touchdowns). A released dead-man key is
``coast``. Commands come from a script (CSV ``t,v,omega`` with an optional ``key``
column) or from the keyboard (:mod:`rollerblader.cli.control`).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from .._validation import ParameterError, RollerbladerError, read_text
from ..gaits.braking import coast
from ..trajectory import Trajectory
from .follow import GaitChooser, _concat

KEYS = ("drive", "coast", "brake")


@dataclass(frozen=True)
class Command:
    """One command, in force from its time on.

    Parameters
    ----------
    t : float
        When it starts [s].
    v : float
        Forward speed [m/s] (``drive``).
    omega : float
        Turn rate [rad/s] (``drive``).
    key : {"drive", "coast", "brake"}
        What to do.
    """

    t: float
    v: float = 0.0
    omega: float = 0.0
    key: str = "drive"


def read_script(path: str) -> list[Command]:
    """Commands from a CSV with a header ``t,v,omega`` (and optionally ``key``: drive,
    coast or brake; an empty v and omega also means coast, the dead-man released).

    Parameters
    ----------
    path : str
        The file.
    """
    text = read_text(path, "command script", "CSV text with a header line t,v,omega")
    rows = list(csv.reader(io.StringIO(text)))
    head = [c.strip() for c in rows[0]] if rows else []
    if head[:3] != ["t", "v", "omega"]:
        raise RollerbladerError(f"command script {path!r}: the first line must be the "
                                f"header t,v,omega[,key] (got {','.join(head) or 'nothing'})")
    has_key = len(head) > 3 and head[3] == "key"
    out: list[Command] = []
    for i, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        cells = [c.strip() for c in row] + [""] * 4
        try:
            t = float(cells[0])
            key = cells[3].lower() if has_key and cells[3] else "drive"
            if key not in KEYS:
                raise ValueError
            if key == "drive" and cells[1] == "" and cells[2] == "":
                key = "coast"
            v = float(cells[1]) if cells[1] else 0.0
            w = float(cells[2]) if cells[2] else 0.0
        except ValueError:
            raise RollerbladerError(
                f"command script {path!r}, line {i}: expected t,v,omega numbers [s, m/s, "
                f"rad/s] and a key in {', '.join(KEYS)}, got {','.join(row)!r}") from None
        if not all(math.isfinite(x) for x in (t, v, w)):
            raise RollerbladerError(f"command script {path!r}, line {i}: numbers must be "
                                    "finite")
        if out and t < out[-1].t:
            raise RollerbladerError(f"command script {path!r}, line {i}: times must not "
                                    f"decrease ({t:g} s after {out[-1].t:g} s)")
        out.append(Command(t, v, w, key))
    if not out:
        raise RollerbladerError(f"command script {path!r}: no commands")
    return out


def command_at(commands: list[Command], t: float) -> Command:
    """The command in force at time ``t`` (the last one at or before it; before the
    first: ``coast``).

    Parameters
    ----------
    commands : list of Command
        The script, in time order.
    t : float
        Time [s].
    """
    now = Command(t, 0.0, 0.0, "coast")
    for c in commands:
        if c.t <= t + 1e-9:
            now = c
        else:
            break
    return now


@dataclass(frozen=True, eq=False)
class TeleopResult:
    """A teleoperated run.

    Attributes
    ----------
    trajectory : Trajectory
        Every sample (world frame), the usual columns.
    cycle_t : numpy.ndarray
        Cycle boundaries [s].
    cycle_pose : numpy.ndarray
        Poses at the boundaries [m, m, rad].
    commanded : numpy.ndarray
        Per cycle (v [m/s], omega [rad/s]) asked for (after clipping to the family), NaN
        for coast and brake cycles.
    achieved : numpy.ndarray
        Per cycle the mean velocity achieved: forward displacement over T [m/s] (in the
        body frame at the cycle's start) and turn over T [rad/s].
    keys : tuple of str
        What each cycle was (drive, coast, brake).
    gaits : tuple of Gait
        The gait of each cycle, in order (to play the same run on the servos).
    """

    trajectory: Trajectory
    cycle_t: np.ndarray
    cycle_pose: np.ndarray
    commanded: np.ndarray
    achieved: np.ndarray
    keys: tuple[str, ...]
    gaits: tuple = ()

    def sequence(self):
        """The run's gaits as one gait sequence (consecutive repeats merged), for
        ``servo play``'s machinery."""
        from ..gaits import gait_sequence

        merged: list[list] = []
        for g in self.gaits:
            if merged and merged[-1][0] is g:
                merged[-1][1] += 1
            else:
                merged.append([g, 1])
        return gait_sequence([(g, n) for g, n in merged], name="teleop",
                             description=f"teleoperated run of {len(self.gaits)} cycles")

    def summary(self) -> dict:
        """A JSON-ready summary."""
        return {"cycles": len(self.keys), "duration": float(self.cycle_t[-1]),
                "final_pose": dict(zip(("x", "y", "theta"), map(float, self.cycle_pose[-1]),
                                       strict=True)),
                "per_cycle": [{"t": float(t), "key": k,
                               "v_cmd": None if math.isnan(c[0]) else float(c[0]),
                               "omega_cmd": None if math.isnan(c[1]) else float(c[1]),
                               "v": float(a[0]), "omega": float(a[1])}
                              for t, k, c, a in zip(self.cycle_t[:-1], self.keys,
                                                    self.commanded, self.achieved,
                                                    strict=True)]}


def teleoperate(commands: Callable[[float], Command] | Iterable[Command],
                chooser: GaitChooser, plant, *, duration: float,
                on_cycle: Callable[..., None] | None = None,
                stop: type[BaseException] | None = None) -> TeleopResult:
    """Run the plant under a command stream for ``duration`` seconds (whole cycles).

    Parameters
    ----------
    commands : callable or list of Command
        ``commands(t)`` -> the command at boundary time t [s], or a script.
    chooser : GaitChooser
        The family's gaits (a joined family).
    plant : SimulatedPlant or any object with ``state`` and ``step(gait)``
        What is driven.
    duration : float
        How long [s] (rounded up to whole cycles, at most 10,000 cycles).
    on_cycle : callable, optional
        Called after each cycle with (cycle, pose, command, achieved (v, omega), the
        cycle's trajectory).
    stop : exception type, optional
        If ``commands`` raises it, the run ends there (the keyboard's quit).
    """
    if not callable(commands):
        script = list(commands)

        def commands(t):
            return command_at(script, t)
    T = chooser.period
    n = math.ceil(duration / T - 1e-9)
    if not 1 <= n <= 10_000:
        raise ParameterError("duration", duration, f"1 to 10000 cycles of {T:g} s")
    held = coast(chooser.family.join.shape, period=T)
    brake = None
    parts, poses, times = [], [plant.state.pose.copy()], [plant.state.t]
    cmds, got, keys, played = [], [], [], []
    for k in range(n):
        try:
            c = commands(plant.state.t)
        except BaseException as exc:
            if stop is not None and isinstance(exc, stop):
                break
            raise
        v = plant.state.velocity
        gait = None
        asked = (math.nan, math.nan)
        if c.key == "drive":
            gait, dx, dth = chooser.gait(c.v * T, c.omega * T, v,
                                         getattr(plant, "playable", None))
            asked = (dx / T, dth / T)
        key = c.key if gait is not None or c.key != "drive" else "brake"
        if key == "coast":
            gait = held
        elif key == "brake":
            if brake is None:
                brake = chooser.brake()
            gait = brake
        before = plant.state.pose.copy()
        traj = plant.step(gait)
        parts.append(traj)
        played.append(gait)
        pose = plant.state.pose.copy()
        cs, sn = math.cos(before[2]), math.sin(before[2])
        rel = pose[:2] - before[:2]
        ach = np.array([(cs * rel[0] + sn * rel[1]) / T, (pose[2] - before[2]) / T])
        poses.append(pose)
        times.append(plant.state.t)
        cmds.append(asked)
        got.append(ach)
        keys.append(key)
        if on_cycle is not None:
            on_cycle(k, pose, c, ach, traj)
    if not parts:  # stopped before the first cycle: the robot where it stood
        q = np.concatenate([plant.state.pose, chooser.family.join.shape])[None, :]
        parts = [Trajectory(np.array([plant.state.t]), q, np.zeros((1, 7)),
                            np.ones((1, 2), dtype=bool))]
    return TeleopResult(_concat(parts), np.array(times), np.array(poses),
                        np.array(cmds, dtype=float).reshape(-1, 2),
                        np.array(got).reshape(-1, 2), tuple(keys), tuple(played))
