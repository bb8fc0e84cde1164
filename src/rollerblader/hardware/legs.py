"""Kinematics of one prototype leg: (gamma, d, blade height) <-> joint angles <-> servo angles.

Each leg of the prototype (docs/hardware.md, section 1) has three joints:

* ``alpha1`` about a vertical axis through the leg's pivot c_i: it *is* the planar leg
  angle gamma_i (same sign convention: counter-clockwise seen from above);
* ``alpha2`` about a horizontal axis (the hip), the angle of link 1 (the thigh) with the
  horizontal, positive when the thigh points upwards;
* ``alpha3`` about a horizontal axis (the knee), the angle of link 2 (the shank) relative
  to link 1, so that ``beta3 = alpha2 + alpha3`` is the shank's angle with the horizontal.

Servo 1 turns joint 1 directly and servo 2 joint 2. Servo 3 drives joint 3 through a 2:1
gear and a belt running over the hip axis, which couples the joints:
``alpha2' = u2`` and ``alpha3' = u3 / 2 - u2`` (u_k the servo speeds), so servo 3 sets
``beta3 = alpha2 + alpha3`` at half its own angle, whatever servo 2 does. A second belt
keeps link 3 (the blade bracket) horizontal, so the blade stays level at every pose.

Geometry in the leg's vertical plane (horizontal coordinate measured outwards from the
vertical axis of joint 1, vertical coordinate upwards from the ground)::

    hip joint   at (hip_offset, hip_height)
    knee        = hip   + thigh * (cos alpha2, sin alpha2)
    ankle       = knee  + shank * (cos beta3,  sin beta3)
    wheel axle  = ankle + (bracket_length, -bracket_drop)
    contact     = axle  + (0, -wheel_radius)            # the blade's lowest point

so the planar reach is ``d = hip_offset + thigh cos alpha2 + shank cos beta3 +
bracket_length`` and the blade height (its lowest point above the ground) is
``height = hip_height + thigh sin alpha2 + shank sin beta3 - bracket_drop -
wheel_radius``. The inverse takes the knee-up branch (the knee above the line from the
hip to the ankle, ``alpha3 < 0``), which is how the prototype is built.

Angles are in radians and lengths in metres throughout the code; the TOML file
(``data/leg.toml``) gives angles in degrees (keys ending in ``_deg``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import (
    ParameterError,
    RollerbladerError,
    check_fields,
    check_keys,
    finite,
    read_toml,
)

LEGS = ("left", "right")  # leg 1 (pivot at body y = +b) and leg 2 (y = -b)
SERVO_NAMES = tuple(f"{leg}{k}" for leg in LEGS for k in (1, 2, 3))
# Optional fourth servo of each leg: it turns the blade bracket about the vertical by the
# steering angle delta (direct drive: servo angle = delta; docs/steering.md, Hardware).
STEER_SERVO_NAMES = tuple(f"{leg}4" for leg in LEGS)
GEAR = 2.0  # servo 3 turns GEAR times as far as beta3 (the 2:1 gear, docs/hardware.md section 1)
_DEFAULT_FILE = Path(__file__).resolve().parent.parent / "data" / "leg.toml"


class ReachError(RollerbladerError):
    """A target pose the leg cannot take: out of reach of its links or past a joint limit.

    The message names the leg, the time and the target (gamma, d, height).

    Parameters
    ----------
    leg : str
        The leg's name (``"left"`` or ``"right"``).
    when : str
        When the pose is wanted (a time or a phase), as printed.
    target : (float, float, float)
        The target (gamma [rad], d [m], height [m]).
    reason : str
        Why it cannot be reached (out of reach, which joint limit).
    more : str, optional
        A hint appended to the message.
    """

    def __init__(self, leg: str, when: str, target: tuple[float, float, float], reason: str,
                 more: str = ""):
        self.leg, self.when, self.target, self.reason = leg, when, target, reason
        g, d, h = target
        super().__init__(f"{leg} leg {when}: target gamma={math.degrees(g):.2f} deg, "
                         f"d={d:.4f} m, height={h:.4f} m is out of reach: {reason}{more}")


def _deg_pair(v: tuple[float, float]) -> str:
    return f"{math.degrees(v[0]):.1f}..{math.degrees(v[1]):.1f} deg"


@dataclass(frozen=True)
class LegGeometry:
    """Dimensions, joint limits and servo zeros of one leg (both legs are alike).

    Parameters
    ----------
    hip_offset : float
        Horizontal distance from joint 1's vertical axis to the hip axis (joint 2) [m].
    hip_height : float
        Height of the hip axis above the ground, with the platform standing level on its
        casters [m].
    thigh : float
        Length of link 1, hip axis to knee axis [m].
    shank : float
        Length of link 2, knee axis to ankle axis (where the bracket hangs) [m].
    bracket_length : float
        Horizontal offset, along the leg, from the ankle axis to the wheel axle [m].
    bracket_drop : float
        Vertical offset from the ankle axis down to the wheel axle [m].
    wheel_radius : float
        Radius of the blade's wheels; the contact point is this far below the axle [m].
    gamma_limits : (float, float)
        Range of joint 1, alpha1 = gamma [rad].
    alpha2_limits : (float, float)
        Range of joint 2 (thigh elevation) [rad].
    alpha3_limits : (float, float)
        Range of joint 3 (knee, shank relative to thigh; negative = bent down) [rad]; it
        must stay away from 0 and -pi, where the leg is singular.
    alpha1_zero, alpha2_zero, beta3_zero : float
        Joint angles at which servos 1, 2 and 3 sit at their zero angle (horn mounting)
        [rad]; servo 3's zero is given as the shank angle beta3 it produces.
    thigh_mass, shank_mass : float
        Masses of link 1 and link 2 [kg], each a uniform bar along its link (used for
        the servo loads, :mod:`~rollerblader.hardware.loads`); defaults 0.05 and 0.06 kg
        (aluminium bars of the default lengths with their bearings and belt pulleys).
    blade_mass : float
        Mass of link 3 with the blade (bracket, wheel frame, wheels) [kg], a point at the
        wheel axle; default 0.35 kg, the planar model's blade mass m
        (docs/conventions.md, Reference robot).

    Notes
    -----
    The defaults (see ``docs/hardware.md``) reach d = 0.27 .. 0.42 m with the blade on the
    ground and lift it 0.05 m for RETURN over that whole range, and are proportioned so
    that the reference gaits stay within the HS-805BB's rated speed: servo 3 turns twice
    as fast as the shank (the 2:1 gear), so the shank is the longer link and works near
    horizontal, leaving most of the reach change to the thigh.
    """

    hip_offset: float = 0.04
    hip_height: float = 0.10
    thigh: float = 0.20
    shank: float = 0.27
    bracket_length: float = 0.03
    bracket_drop: float = 0.024
    wheel_radius: float = 0.036
    gamma_limits: tuple[float, float] = (math.radians(-60.0), math.radians(60.0))
    alpha2_limits: tuple[float, float] = (math.radians(-10.0), math.radians(90.0))
    alpha3_limits: tuple[float, float] = (math.radians(-160.0), math.radians(-20.0))
    alpha1_zero: float = 0.0
    alpha2_zero: float = math.radians(60.0)
    beta3_zero: float = math.radians(-50.0)
    thigh_mass: float = 0.05
    shank_mass: float = 0.06
    blade_mass: float = 0.35

    def __post_init__(self) -> None:
        positive = ("hip_height", "thigh", "shank", "wheel_radius")
        check_fields(self, "leg", {
            **dict.fromkeys(("thigh_mass", "shank_mass", "blade_mass"), (0.0, 10.0)),
            **dict.fromkeys(positive, (0.0, None)),
            **dict.fromkeys(("hip_offset", "bracket_length", "bracket_drop"), (0.0, None)),
            **dict.fromkeys(("alpha1_zero", "alpha2_zero", "beta3_zero"),
                            (-math.pi, math.pi))}, open_low=set(positive))
        bounds = {"gamma_limits": (-math.pi / 2, math.pi / 2),
                  "alpha2_limits": (-math.pi / 2, math.pi / 2),
                  "alpha3_limits": (-math.pi, 0.0)}
        for name, (lo, hi) in bounds.items():
            value = getattr(self, name)
            if not (isinstance(value, (tuple, list)) and len(value) == 2):
                raise ParameterError(f"leg.{name}", value, "a pair (low, high) [rad]")
            a = finite(f"leg.{name}[0]", value[0], low=lo, high=hi)
            b = finite(f"leg.{name}[1]", value[1], low=lo, high=hi)
            if not a < b:
                raise ParameterError(f"leg.{name}", value, "low < high")
            object.__setattr__(self, name, (a, b))
        if self.alpha3_limits[0] <= -math.pi + 1e-3 or self.alpha3_limits[1] >= -1e-3:
            raise ParameterError("leg.alpha3_limits", self.alpha3_limits,
                                 "strictly inside (-180, 0) deg: the leg is singular with "
                                 "the knee straight or folded flat")

    # -- derived ------------------------------------------------------------------------
    @property
    def ankle_height(self) -> float:
        """Height of the ankle axis above the blade's contact point [m]."""
        return self.bracket_drop + self.wheel_radius

    def reach_range(self, height: float = 0.0) -> tuple[float, float]:
        """Smallest and largest reach d [m] at blade height ``height`` [m] within the
        links and the limits of joints 2 and 3 (to 0.1 mm; NaN if none).

        Parameters
        ----------
        height : float, optional
            Height of the blade's lowest point above the ground [m]; 0 (on the ground) by
            default.
        """
        d = np.arange(0.0, self.hip_offset + self.bracket_length + self.thigh + self.shank
                      + 1e-3, 1e-4)
        j = self.inverse(np.zeros_like(d), d, np.full_like(d, height))
        with np.errstate(invalid="ignore"):
            ok = ((j[:, 1] >= self.alpha2_limits[0]) & (j[:, 1] <= self.alpha2_limits[1])
                  & (j[:, 2] >= self.alpha3_limits[0]) & (j[:, 2] <= self.alpha3_limits[1]))
        if not ok.any():
            return math.nan, math.nan
        return float(d[ok].min()), float(d[ok].max())

    # -- kinematics ---------------------------------------------------------------------
    def inverse(self, gamma: Any, d: Any, height: Any) -> np.ndarray:
        """Joint angles (alpha1, alpha2, alpha3) [rad] of a blade at (gamma, d, height).

        Parameters
        ----------
        gamma : float or array
            Planar leg angle [rad].
        d : float or array
            Reach from the pivot to the blade's contact point, horizontally [m].
        height : float or array
            Height of the blade's lowest point above the ground [m]; 0 = on the ground.

        Returns
        -------
        ndarray, shape (..., 3)
            The joint angles; NaN where the target is beyond the links' reach. Joint
            limits are not checked here (see :meth:`check`).
        """
        g, d_, h = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (gamma, d, height)))
        x = d_ - self.hip_offset - self.bracket_length
        z = h + self.ankle_height - self.hip_height
        dist = np.hypot(x, z)
        l1, l2 = self.thigh, self.shank
        with np.errstate(invalid="ignore", divide="ignore"):
            c = (l1**2 + dist**2 - l2**2) / (2.0 * l1 * dist)
            a2 = np.arctan2(z, x) + np.arccos(np.where(np.abs(c) <= 1.0, c, np.nan))
        b3 = np.arctan2(z - l1 * np.sin(a2), x - l1 * np.cos(a2))
        a3 = _wrap(b3 - a2)
        return np.stack([g, a2, a3], axis=-1)

    def forward(self, joints: Any) -> np.ndarray:
        """(gamma, d, height) [rad, m, m] of joint angles (..., 3) [rad]; inverse of
        :meth:`inverse` on the knee-up branch.

        Parameters
        ----------
        joints : array_like, shape (..., 3)
            Joint angles (alpha1, alpha2, alpha3) [rad].
        """
        j = np.asarray(joints, dtype=float)
        a1, a2, a3 = j[..., 0], j[..., 1], j[..., 2]
        b3 = a2 + a3
        d = (self.hip_offset + self.thigh * np.cos(a2) + self.shank * np.cos(b3)
             + self.bracket_length)
        h = (self.hip_height + self.thigh * np.sin(a2) + self.shank * np.sin(b3)
             - self.ankle_height)
        return np.stack([a1, d, h], axis=-1)

    def points(self, joints: Any) -> dict[str, np.ndarray]:
        """The leg's joints in its vertical plane as (..., 2) arrays (reach, height) [m]:
        ``pivot`` (joint 1's axis at hip height), ``hip``, ``knee``, ``ankle``, ``axle``,
        ``contact``.

        Parameters
        ----------
        joints : array_like, shape (..., 3)
            Joint angles (alpha1, alpha2, alpha3) [rad].
        """
        j = np.asarray(joints, dtype=float)
        a2, b3 = j[..., 1], j[..., 1] + j[..., 2]
        shape = a2.shape
        pivot = np.stack([np.zeros(shape), np.full(shape, self.hip_height)], -1)
        hip = np.stack([np.full(shape, self.hip_offset), np.full(shape, self.hip_height)], -1)
        knee = hip + self.thigh * np.stack([np.cos(a2), np.sin(a2)], -1)
        ankle = knee + self.shank * np.stack([np.cos(b3), np.sin(b3)], -1)
        axle = ankle + np.array([self.bracket_length, -self.bracket_drop])
        contact = axle + np.array([0.0, -self.wheel_radius])
        return {"pivot": pivot, "hip": hip, "knee": knee, "ankle": ankle, "axle": axle,
                "contact": contact}

    def joint_rates(self, joints: Any, task_rates: Any) -> np.ndarray:
        """Joint speeds (alpha1', alpha2', alpha3') [rad/s] that move the blade at
        (gamma', d', height') [rad/s, m/s, m/s]; both arrays (..., 3).

        Exact (the inverse of the leg's Jacobian), singular only with the knee straight
        or folded flat, which the joint limits exclude.

        Parameters
        ----------
        joints : array_like, shape (..., 3)
            Joint angles (alpha1, alpha2, alpha3) [rad] at which the rates are taken.
        task_rates : array_like, shape (..., 3)
            Blade rates (gamma', d', height') [rad/s, m/s, m/s].
        """
        j = np.asarray(joints, dtype=float)
        r = np.asarray(task_rates, dtype=float)
        a2, b3 = j[..., 1], j[..., 1] + j[..., 2]
        xd, zd = r[..., 1], r[..., 2]
        det = self.thigh * self.shank * np.sin(b3 - a2)
        a2d = self.shank * (np.cos(b3) * xd + np.sin(b3) * zd) / det
        b3d = -self.thigh * (np.cos(a2) * xd + np.sin(a2) * zd) / det
        return np.stack([r[..., 0], a2d, b3d - a2d], axis=-1)

    def task_rates(self, joints: Any, joint_rates: Any) -> np.ndarray:
        """(gamma', d', height') of joint speeds (..., 3): the leg's Jacobian.

        Parameters
        ----------
        joints : array_like, shape (..., 3)
            Joint angles (alpha1, alpha2, alpha3) [rad] at which the rates are taken.
        joint_rates : array_like, shape (..., 3)
            Joint speeds (alpha1', alpha2', alpha3') [rad/s].
        """
        j = np.asarray(joints, dtype=float)
        w = np.asarray(joint_rates, dtype=float)
        a2, b3 = j[..., 1], j[..., 1] + j[..., 2]
        a2d, b3d = w[..., 1], w[..., 1] + w[..., 2]
        xd = -self.thigh * np.sin(a2) * a2d - self.shank * np.sin(b3) * b3d
        zd = self.thigh * np.cos(a2) * a2d + self.shank * np.cos(b3) * b3d
        return np.stack([w[..., 0], xd, zd], axis=-1)

    # -- servos ---------------------------------------------------------------------------
    def servo_from_joints(self, joints: Any) -> np.ndarray:
        """Servo angles (s1, s2, s3) [rad] of joint angles (..., 3) [rad].

        s1 = alpha1 - alpha1_zero, s2 = alpha2 - alpha2_zero and, through the 2:1 gear,
        s3 = 2 (beta3 - beta3_zero) with beta3 = alpha2 + alpha3. Each is measured in the
        joint's positive sense; the calibration's ``direction`` maps it to the horn.

        Parameters
        ----------
        joints : array_like, shape (..., 3)
            Joint angles (alpha1, alpha2, alpha3) [rad].
        """
        j = np.asarray(joints, dtype=float)
        return np.stack([j[..., 0] - self.alpha1_zero, j[..., 1] - self.alpha2_zero,
                         GEAR * (j[..., 1] + j[..., 2] - self.beta3_zero)], axis=-1)

    def joints_from_servo(self, servo: Any) -> np.ndarray:
        """Joint angles (alpha1, alpha2, alpha3) [rad] of servo angles (..., 3) [rad].

        Parameters
        ----------
        servo : array_like, shape (..., 3)
            Servo angles (s1, s2, s3) [rad].
        """
        s = np.asarray(servo, dtype=float)
        a2 = s[..., 1] + self.alpha2_zero
        b3 = s[..., 2] / GEAR + self.beta3_zero
        return np.stack([s[..., 0] + self.alpha1_zero, a2, b3 - a2], axis=-1)

    @staticmethod
    def servo_rates(joint_rates: Any) -> np.ndarray:
        """Servo speeds (u1, u2, u3) [rad/s] of joint speeds (..., 3): u1 = alpha1',
        u2 = alpha2', u3 = 2 (alpha2' + alpha3') (the belt: alpha3' = u3/2 - u2).

        Parameters
        ----------
        joint_rates : array_like, shape (..., 3)
            Joint speeds (alpha1', alpha2', alpha3') [rad/s].
        """
        w = np.asarray(joint_rates, dtype=float)
        return np.stack([w[..., 0], w[..., 1], GEAR * (w[..., 1] + w[..., 2])], axis=-1)

    @staticmethod
    def joint_rates_from_servo(servo_rates: Any) -> np.ndarray:
        """Joint speeds of servo speeds (..., 3): alpha2' = u2, alpha3' = u3/2 - u2.

        Parameters
        ----------
        servo_rates : array_like, shape (..., 3)
            Servo speeds (u1, u2, u3) [rad/s].
        """
        u = np.asarray(servo_rates, dtype=float)
        return np.stack([u[..., 0], u[..., 1], u[..., 2] / GEAR - u[..., 1]], axis=-1)

    def servo_angles(self, gamma: Any, d: Any, height: Any) -> np.ndarray:
        """Servo angles (s1, s2, s3) [rad], shape (..., 3), of a blade at (gamma, d,
        height): :meth:`inverse` then :meth:`servo_from_joints` (limits not checked).

        Parameters
        ----------
        gamma : array_like
            Leg angle [rad].
        d : array_like
            Reach, pivot to blade contact point, horizontally [m].
        height : array_like
            Height of the blade's lowest point above the ground [m].
        """
        return self.servo_from_joints(self.inverse(gamma, d, height))

    def blade_pose(self, servo: Any) -> np.ndarray:
        """(gamma, d, height), shape (..., 3), of servo angles (..., 3) [rad].

        Parameters
        ----------
        servo : array_like, shape (..., 3)
            Servo angles (s1, s2, s3) [rad].
        """
        return self.forward(self.joints_from_servo(servo))

    # -- checks ---------------------------------------------------------------------------
    def solve(self, leg: str, task: Any, t: Any = None, when: str = "") -> np.ndarray:
        """Joint angles (N, 3) of task poses (N, 3) = (gamma, d, height), checked.

        Parameters
        ----------
        leg : str
            The leg's name (``"left"`` or ``"right"``), for messages.
        task : array_like, shape (N, 3)
            Blade poses (gamma, d, height) [rad, m, m].
        t : array_like, shape (N,), optional
            Time of each pose [s], for messages.
        when : str, optional
            What the poses are (e.g. ``"ramp to safe"``), for messages without ``t``.

        Raises
        ------
        ReachError
            At the first sample (in order) that is out of reach or past a joint limit,
            naming ``leg``, the time ``t[i]`` [s] (or ``when``) and the target.
        """
        task = np.atleast_2d(np.asarray(task, dtype=float))
        joints = self.inverse(task[:, 0], task[:, 1], task[:, 2])
        self.check(leg, task, joints, t, when)
        return joints

    def check(self, leg: str, task: np.ndarray, joints: np.ndarray, t: Any = None,
              when: str = "") -> None:
        """Raise :class:`ReachError` for the first sample out of reach or limits.

        Parameters
        ----------
        leg : str
            The leg's name (``"left"`` or ``"right"``), for messages.
        task : numpy.ndarray, shape (N, 3)
            Target blade poses (gamma, d, height) [rad, m, m].
        joints : numpy.ndarray, shape (N, 3)
            Joint angles solved for them [rad] (NaN where out of reach).
        t : array_like, shape (N,), optional
            Time of each pose [s], for messages.
        when : str, optional
            What the poses are, for messages without ``t``.
        """
        task = np.atleast_2d(task)
        joints = np.atleast_2d(joints)
        reasons: list[tuple[np.ndarray, Any]] = []
        x = task[:, 1] - self.hip_offset - self.bracket_length
        z = task[:, 2] + self.ankle_height - self.hip_height
        dist = np.hypot(x, z)
        nan = np.isnan(joints).any(axis=1)
        reasons.append((nan, lambda i: (
            f"the ankle would be {dist[i]:.4f} m from the hip axis; the links reach "
            f"{abs(self.thigh - self.shank):.4f}..{self.thigh + self.shank:.4f} m")))
        limits = (("alpha1 (gamma)", 0, self.gamma_limits),
                  ("alpha2 (hip)", 1, self.alpha2_limits),
                  ("alpha3 (knee)", 2, self.alpha3_limits))
        for name, k, (lo, hi) in limits:
            with np.errstate(invalid="ignore"):
                bad = ~nan & ((joints[:, k] < lo - 1e-12) | (joints[:, k] > hi + 1e-12))
            reasons.append((bad, lambda i, name=name, k=k, lo=lo, hi=hi: (
                f"joint {name} would be {math.degrees(joints[i, k]):.2f} deg, its limits "
                f"are {_deg_pair((lo, hi))}")))
        any_bad = np.zeros(len(task), dtype=bool)
        for bad, _ in reasons:
            any_bad |= bad
        if not any_bad.any():
            return
        idx = np.flatnonzero(any_bad)
        i = int(idx[0])
        tt = None if t is None else np.atleast_1d(np.asarray(t, dtype=float))
        label = f"at t={tt[i]:.4f} s" if tt is not None else f"at sample {i}"
        if when:
            label = f"{when} {label}"
        more = ""
        if len(idx) > 1:
            span = (f" from t={tt[idx[0]]:.3f} to {tt[idx[-1]]:.3f} s" if tt is not None
                    else "")
            more = f" ({len(idx)} samples out of reach{span})"
        for bad, message in reasons:
            if bad[i]:
                raise ReachError(leg, label, tuple(float(v) for v in task[i]), message(i),
                                 more)

    # -- files ----------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A TOML-ready table (angles in degrees, keys ending in ``_deg``)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name.endswith("_limits"):
                out[f.name + "_deg"] = [math.degrees(v[0]), math.degrees(v[1])]
            elif f.name.endswith("_zero"):
                out[f.name + "_deg"] = math.degrees(v)
            else:
                out[f.name] = v
        return out

    @classmethod
    def from_dict(cls, table: dict[str, Any], where: str = "leg") -> LegGeometry:
        """Read the ``[leg]`` table of a leg file (angles in degrees); missing fields take
        their defaults.

        Parameters
        ----------
        table : dict
            The ``[leg]`` table: field names as in :class:`LegGeometry`, angles in degrees
            (keys ending in ``_deg``), lengths [m], masses [kg].
        where : str, optional
            Name of the table in messages (default ``"leg"``).
        """
        names = {}
        for f in fields(cls):
            key = f.name + "_deg" if f.name.endswith(("_limits", "_zero")) else f.name
            names[key] = f.name
        check_keys(where, table, set(names))
        kwargs: dict[str, Any] = {}
        for key, value in table.items():
            name = names[key]
            if name.endswith("_limits"):
                if not (isinstance(value, list) and len(value) == 2):
                    raise ParameterError(f"{where}.{key}", value, "a pair [low, high] [deg]")
                kwargs[name] = tuple(math.radians(finite(f"{where}.{key}[{i}]", v))
                                     for i, v in enumerate(value))
            elif name.endswith("_zero"):
                kwargs[name] = math.radians(finite(f"{where}.{key}", value))
            else:
                kwargs[name] = finite(f"{where}.{key}", value)
        return cls(**kwargs)


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def default_leg_file() -> Path:
    """The documented default leg file shipped with the package (``data/leg.toml``)."""
    return _DEFAULT_FILE


def read_leg_file(path: str | Path | None = None) -> tuple[LegGeometry, dict[str, Any]]:
    """Read a leg file: the geometry (``[leg]`` table) and the raw ``[poses]`` table.

    Without ``path``, the documented default (``data/leg.toml``).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The leg file (TOML); ``None`` for the shipped ``data/leg.toml``.
    """
    p = default_leg_file() if path is None else Path(path)
    data = read_toml(p, "leg")
    check_keys(f"leg file {str(p)!r}", data, {"leg", "poses"})
    leg = LegGeometry.from_dict(data.get("leg", {}), "leg")
    poses = data.get("poses", {})
    if not isinstance(poses, dict):
        raise ParameterError("poses", poses, "a table of named poses")
    return leg, poses
