"""Parameter paths: how a sweep addresses the numbers of a gait file and a robot file.

A gait parameter's path is its key path in the gait file (``period``,
``left.gamma.amplitude``, ``right.d.phase``, a stroke leg's ``left.d_start``, the blades'
steering ``steering.left.amplitude``, ...), optionally written with ``gait.`` before it
(``gait.steering.left.amplitude``); a robot parameter's path is ``robot.`` and its key
(``robot.M``, ``robot.mu``: every field of :class:`~rollerblader.model.Robot`, the
friction and loss parameters included). Only numbers held in tables are addressable (not
the strings ``name``/``type``, the flag ``down`` or the entries of a stroke leg's
``phases`` list). The steering paths (``offset``, ``amplitude``, ``phase``, ``harmonic`` of
``steering.left`` and ``steering.right``) exist for every gait with legs, steering or not:
a run that sets one gives its gait a steering table (the other values 0, harmonic 1),
which runs it on the steering plant (on the slip plant, steered, when the robot has finite
friction or losses).

The base gait is kept in its file form (:meth:`~rollerblader.gaits.Gait.to_dict`) with
every sinusoid ``period`` equal to the gait's own left out, so that the file reader gives
it the gait's period: varying ``period`` then stretches the whole gait in time, while
``left.gamma.period`` varies one sinusoid's period alone.
"""

from __future__ import annotations

import copy
import math
from typing import Any

from .._validation import ParameterError, RollerbladerError

ROBOT_PREFIX = "robot."
GAIT_PREFIX = "gait."
_SINUSOID_KEYS = ("offset", "amplitude", "period", "phase")
ROBOT_UNITS = {"M": "kg", "Ic": "kg m^2", "Ip": "kg m^2", "m": "kg", "b": "m", "mu": "1",
               "blade_load": "1", "viscous_lateral": "N s/m", "rolling": "1",
               "caster_viscous": "N s/m", "caster_coulomb": "1", "Ib": "kg m^2"}
STEERING_UNITS = {"offset": "rad", "amplitude": "rad", "phase": "rad", "harmonic": "1"}


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_sinusoid(table: Any) -> bool:
    return isinstance(table, dict) and "offset" in table and set(table) <= set(_SINUSOID_KEYS)


def normalise_gait_dict(full: dict) -> dict:
    """The base gait table of a sweep: ``full`` (as ``Gait.to_dict`` writes it) with each
    sinusoid's ``period`` left out where it equals the gait's ``period`` [s].

    Parameters
    ----------
    full : dict
        A gait table with every key written out.
    """
    out = copy.deepcopy(full)
    period = out.get("period", 1.0)
    for side in ("left", "right"):
        leg = out.get(side, {})
        for var in ("gamma", "d"):
            s = leg.get(var)
            if _is_sinusoid(s) and s.get("period") == period:
                del s["period"]
    return out


def gait_paths(full: dict) -> dict[str, str]:
    """Addressable paths of a gait table and the unit of each.

    Parameters
    ----------
    full : dict
        The gait table with every key written out (``Gait.to_dict``).

    Returns
    -------
    dict
        ``{path: unit}``, e.g. ``{"period": "s", "left.gamma.amplitude": "rad", ...}``.
    """
    out: dict[str, str] = {}
    if _is_number(full.get("period")):
        out["period"] = "s"
    for side in ("left", "right"):
        leg = full.get(side)
        if not isinstance(leg, dict):
            continue
        for key, value in leg.items():
            base = "rad" if key == "gamma" else "m"
            if _is_sinusoid(value):
                for k in _SINUSOID_KEYS:
                    unit = base if k in ("offset", "amplitude") else ("s" if k == "period"
                                                                       else "rad")
                    out[f"{side}.{key}.{k}"] = unit
            elif _is_number(value):
                out[f"{side}.{key}"] = ("1 (fraction of the period)" if key == "offset"
                                        else base)
    if isinstance(full.get("left"), dict) and isinstance(full.get("right"), dict):
        for side in ("left", "right"):   # a gait with legs (not a sequence) may steer
            for k, unit in STEERING_UNITS.items():
                out[f"steering.{side}.{k}"] = unit
    return out


def _gait_key(path: str) -> str:
    """A gait path without its optional ``gait.`` prefix."""
    return path[len(GAIT_PREFIX):] if path.startswith(GAIT_PREFIX) else path


def robot_paths(robot: dict) -> dict[str, str]:
    """Addressable paths (``robot.M``, ...) of a robot table and their units.

    Parameters
    ----------
    robot : dict
        The robot table.
    """
    from dataclasses import fields

    from ..model.robot import Robot

    keys = list(robot) + [f.name for f in fields(Robot) if f.name not in robot]
    return {ROBOT_PREFIX + k: ROBOT_UNITS.get(k, "") for k in keys}


def unit_of(path: str, gait_full: dict, robot: dict) -> str:
    """The unit of a parameter path ("" when it has none).

    Parameters
    ----------
    path : str
        The parameter path.
    gait_full : dict
        The gait table with every default filled in.
    robot : dict
        The robot table.
    """
    if path.startswith(ROBOT_PREFIX):
        return robot_paths(robot).get(path, "")
    return gait_paths(gait_full).get(_gait_key(path), "")


def check_path(path: str, gait_full: dict, robot: dict, where: str) -> None:
    """Refuse a path that addresses no number of the gait or robot table.

    Parameters
    ----------
    path : str
        The parameter path (e.g. ``robot.M``, ``gait.left.gamma.amplitude``).
    gait_full : dict
        The gait table with every default filled in.
    robot : dict
        The robot table.
    where : str
        The spec's field, for messages.

    Raises
    ------
    ParameterError
        Naming ``where.path`` and listing the known paths.
    """
    known = {**gait_paths(gait_full), **robot_paths(robot)}
    if _gait_key(path) not in known:
        listing = ", ".join(sorted(known))
        raise ParameterError(f"{where}.{path}", "an unknown parameter path",
                             f"one of: {listing}")


def apply(gait: dict, robot: dict, values: dict[str, float]) -> tuple[dict, dict]:
    """Copies of the base tables with ``values`` (``{path: number}``) put in.

    Parameters
    ----------
    gait, robot : dict
        The base gait table (normalised) and robot table.
    values : dict
        The run's parameter values by path (paths checked by :func:`check_path`).
    """
    g = copy.deepcopy(gait)
    r = dict(robot)
    for path, v in values.items():
        if path.startswith(ROBOT_PREFIX):
            r[path[len(ROBOT_PREFIX):]] = float(v)
            continue
        parts = _gait_key(path).split(".")
        table = g
        for p in parts[:-1]:
            table = table.setdefault(p, {})   # a steering table the base gait lacks
        value = float(v)
        # a whole harmonic stays a whole number (the validator names any other value)
        table[parts[-1]] = int(value) if parts[-1] == "harmonic" and value.is_integer() \
            else value
    return g, r


def build(gait: dict, robot: dict):
    """The :class:`~rollerblader.gaits.Gait` and :class:`~rollerblader.model.Robot` of
    the tables, through the package's validators.

    Parameters
    ----------
    gait : dict
        The gait table (as a gait file holds it).
    robot : dict
        The robot table (``M``, ``Ic``, ``Ip``, ``m``, ``b``).

    Raises
    ------
    RollerbladerError
        If a value is out of range (naming the field).
    """
    from ..gaits.library import gait_from_dict
    from ..model.robot import Robot

    try:
        g, r = gait_from_dict(gait, "gait"), Robot.from_dict(robot)
    except TypeError as exc:  # wrong value types reaching a dataclass
        raise RollerbladerError(f"gait: {exc}") from None
    return g, r



def format_values(values: dict[str, float]) -> str:
    """``path = value, ...`` for messages.

    Parameters
    ----------
    values : dict of str to float
        Values by parameter path.
    """
    return ", ".join(f"{k} = {v:.6g}" if math.isfinite(v) else f"{k} = {v}"
                     for k, v in values.items())
