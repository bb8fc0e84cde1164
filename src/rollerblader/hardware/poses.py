"""Named poses of the two legs (the safe pose, a lifted pose, ...), read from the leg file.

A pose gives each leg's (gamma, d, height): planar angle [rad, written in degrees in the
file], reach [m] and blade height [m]. The leg file's ``[poses.NAME]`` tables define
them::

    [poses.safe]
    description = "both blades resting on the ground at mid reach, legs sideways"
    left = { gamma_deg = 0.0, d = 0.345, height = 0.0 }
    right = { gamma_deg = 0.0, d = 0.345, height = 0.0 }

``neutral`` (every servo at its zero angle) always exists; it is computed from the leg
geometry's servo zeros unless the file defines it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import ParameterError, check_keys, finite
from .legs import LEGS, LegGeometry

SAFE_POSE = "safe"


@dataclass(frozen=True)
class Pose:
    """Both legs' (gamma, d, height) [rad, m, m].

    Parameters
    ----------
    name : str
        The pose's name.
    left, right : (float, float, float)
        (gamma [rad], d [m], height [m]) of leg 1 and leg 2.
    description : str
        One line for listings.
    """

    name: str
    left: tuple[float, float, float]
    right: tuple[float, float, float]
    description: str = ""

    def __post_init__(self) -> None:
        for side in LEGS:
            v = getattr(self, side)
            w = f"poses.{self.name}.{side}"
            if not (isinstance(v, (tuple, list)) and len(v) == 3):
                raise ParameterError(w, v, "(gamma, d, height)")
            g = finite(w + ".gamma", v[0], low=-math.pi / 2, high=math.pi / 2)
            d = finite(w + ".d", v[1], low=0.0, low_open=True)
            h = finite(w + ".height", v[2], low=0.0)
            object.__setattr__(self, side, (g, d, h))

    @property
    def task(self) -> np.ndarray:
        """Shape (2, 3): rows left, right; columns gamma, d, height."""
        return np.array([self.left, self.right], dtype=float)


def neutral_pose(leg: LegGeometry) -> Pose:
    """Every servo at its zero angle (horn centred): forward kinematics of the zeros.

    Parameters
    ----------
    leg : LegGeometry
        The legs' geometry (both alike).
    """
    task = leg.forward(leg.joints_from_servo(np.zeros(3)))
    t = tuple(float(v) for v in task)
    return Pose("neutral", t, t, "every servo at its zero angle (calibration neutral)")


def poses_from_dict(table: dict[str, Any], leg: LegGeometry) -> dict[str, Pose]:
    """Read the ``[poses]`` table of a leg file; adds ``neutral`` if absent.

    Parameters
    ----------
    table : dict
        The ``[poses]`` table (angles in degrees, lengths [m]).
    leg : LegGeometry
        The legs' geometry, for the neutral pose.
    """
    out: dict[str, Pose] = {}
    for name, entry in table.items():
        w = f"poses.{name}"
        if not isinstance(entry, dict):
            raise ParameterError(w, entry, "a table with left, right and description")
        check_keys(w, entry, {"left", "right", "description"}, {"left", "right"})
        sides = []
        for side in LEGS:
            v = entry[side]
            if not isinstance(v, dict):
                raise ParameterError(f"{w}.{side}", v, "a table {gamma_deg, d, height}")
            check_keys(f"{w}.{side}", v, {"gamma_deg", "d", "height"}, {"d"})
            g = math.radians(finite(f"{w}.{side}.gamma_deg", v.get("gamma_deg", 0.0)))
            sides.append((g, finite(f"{w}.{side}.d", v["d"]),
                          finite(f"{w}.{side}.height", v.get("height", 0.0))))
        out[name] = Pose(name, sides[0], sides[1], str(entry.get("description", "")))
    out.setdefault("neutral", neutral_pose(leg))
    return out


def get_pose(poses: dict[str, Pose], name: str) -> Pose:
    """A pose by name, or a :class:`ParameterError` listing the known ones.

    Parameters
    ----------
    poses : dict of str to Pose
        The known poses.
    name : str
        The pose wanted.
    """
    try:
        return poses[name]
    except KeyError:
        raise ParameterError("pose", name, f"one of {sorted(poses)}") from None
