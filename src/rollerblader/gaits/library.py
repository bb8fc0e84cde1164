"""The reference gaits of the project's model (docs/conventions.md, "Reference gaits")."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

from .._io import dumps_toml, write_text_atomic
from .._validation import ParameterError, check_keys, finite, in_file, read_toml
from .fourier import FourierLeg
from .gait import Gait, Leg
from .sinusoidal import Sinusoid, SinusoidalLeg
from .steering import BladeSteering, Steering
from .stroke import Phase, StrokeLeg

_TWO_PI = 2.0 * math.pi
_D = Sinusoid(offset=0.345, amplitude=0.075, period=1.0, phase=1.5 * math.pi)


def symmetric() -> Gait:
    """Legs mirror each other (gamma2 = -gamma1, d1 = d2): the robot moves along +x.

    The paper prints gamma2c = -gamma1c = +0.3; with outward legs those signs drive the
    robot backwards, so the reference flips them (docs/errata.md).
    """
    return Gait("symmetric", SinusoidalLeg(Sinusoid(0.0, +0.3), _D),
                SinusoidalLeg(Sinusoid(0.0, -0.3), _D), 1.0,
                "Type II, gamma2 = -gamma1, d1 = d2: straight ahead along body x",
                family="type2")


def symmetric_paper_signs() -> Gait:
    """The symmetric gait with the paper's printed signs (gamma2c = -gamma1c = +0.3)."""
    return Gait("symmetric-paper", SinusoidalLeg(Sinusoid(0.0, -0.3), _D),
                SinusoidalLeg(Sinusoid(0.0, +0.3), _D), 1.0,
                "the paper's printed symmetric gait: moves backwards (-x), see errata",
                family="type2")


def antisymmetric() -> Gait:
    """Legs move in phase (gamma1 = gamma2, d1 = d2): the robot turns in place."""
    return Gait("antisymmetric", SinusoidalLeg(Sinusoid(0.0, 0.3), _D),
                SinusoidalLeg(Sinusoid(0.0, 0.3), _D), 1.0,
                "Type II, gamma1 = gamma2, d1 = d2: turns in place about O",
                family="type2")


def asymmetric() -> Gait:
    """No symmetry and no singular configuration; its path depends on the masses."""
    return Gait("asymmetric",
                SinusoidalLeg(Sinusoid(0.35, 0.25), Sinusoid(0.345, 0.075, 1.0, 1.5 * math.pi)),
                SinusoidalLeg(Sinusoid(-0.35, 0.15, 1.0, math.pi / 3),
                              Sinusoid(0.345, 0.05, 1.0, math.pi)),
                1.0, "Type II with no symmetry: a curved path that depends on the masses",
                family="type2")


def _type1(name: str, phases: tuple[Phase, ...], description: str) -> Gait:
    """Legs swept back (gamma1 = +0.4, gamma2 = -0.4), leg 2 half a cycle behind leg 1."""
    return Gait(name, StrokeLeg(+0.4, phases, 0.27, 0.42, offset=0.0),
                StrokeLeg(-0.4, phases, 0.27, 0.42, offset=0.5), 1.0, description,
                family="type1")


def gait1() -> Gait:
    """The paper's GAIT 1: PUSH 0.25 T, COAST 0.5 T, RETURN 0.25 T (duty factor 0.75)."""
    return _type1("gait1", (Phase("PUSH", 0.25), Phase("COAST", 0.5), Phase("RETURN", 0.25)),
                  "Type I: PUSH 1/4, COAST 1/2, RETURN 1/4, legs half a cycle apart")


def gait2() -> Gait:
    """The paper's GAIT 2: PUSH 0.5 T, RETURN 0.5 T, no COAST (duty factor 0.5)."""
    return _type1("gait2", (Phase("PUSH", 0.5), Phase("RETURN", 0.5)),
                  "Type I: PUSH 1/2, RETURN 1/2, blades down alternately")


def skate_and_stride() -> Gait:
    """A mixed gait: the left leg skates sinusoidally with its blade always down while the
    right leg pushes, lifts and returns (see docs/gaits.md)."""
    left = SinusoidalLeg(Sinusoid(0.35, 0.25), Sinusoid(0.345, 0.075, 1.0, 1.5 * math.pi))
    right = StrokeLeg(-0.4, (Phase("PUSH", 0.5), Phase("RETURN", 0.5)), 0.27, 0.42,
                      offset=0.0)
    return Gait("skate-and-stride", left, right, 1.0,
                "mixed: left leg skates (Type II), right leg pushes and returns (Type I)",
                family="mixed")


def steer_sideways() -> Gait:
    """Sideways by steering the blades (docs/steering.md): the legs stay along the body y
    axis (gamma = 0) and reach in and out together, d = 0.345 + 0.075 sin(2 pi t / 1 s);
    each blade is turned a quarter turn and back, delta1 = (pi/2) sin(pi t / 1 s),
    delta2 = -(pi/2) cos(pi t / 1 s), so that the blade of the leg that reaches out grips
    sideways (delta = 0: it cannot slide along the leg) while the other one, turned across
    (delta = +-pi/2), rolls along its leg. Period 2 s (two strokes, the blades turning
    one way in the first and back in the second)."""
    d = Sinusoid(0.345, 0.075, 1.0, 0.0)
    steer = Steering(BladeSteering(0.0, 0.5 * math.pi, 0.0),
                     BladeSteering(0.0, 0.5 * math.pi, -0.5 * math.pi))
    return Gait("steer-sideways", SinusoidalLeg(Sinusoid(0.0), d), SinusoidalLeg(Sinusoid(0.0), d),
                2.0, "steerable blades: legs along body y, blades turned in turn: moves "
                "sideways (to the right, -y)", family="steer", steering=steer)


BUILTIN: dict[str, Callable[[], Gait]] = {
    "gait1": gait1,
    "gait2": gait2,
    "skate-and-stride": skate_and_stride,
    "symmetric": symmetric,
    "antisymmetric": antisymmetric,
    "asymmetric": asymmetric,
    "symmetric-paper": symmetric_paper_signs,
    "coast": lambda: _braking().coast(),
    "brake": lambda: _braking().brake(),
    "steer-sideways": steer_sideways,
}


def _braking():
    """The coasting and braking gaits' module (imported late: it builds on sequences)."""
    from . import braking

    return braking

# Leg readers by the ``type`` key of a gait file's [left]/[right] table.
LEG_READERS: dict[str, Callable[[dict, str, float], Leg]] = {
    "sinusoidal": SinusoidalLeg.from_dict,
    "stroke": StrokeLeg.from_dict,
    "fourier": FourierLeg.from_dict,
}


def gait_names() -> list[str]:
    """Names of the built-in gaits."""
    return list(BUILTIN)


def get_gait(name: str) -> Gait:
    """A built-in gait by ``name`` (see :func:`gait_names`).

    Parameters
    ----------
    name : str
        The gait's name, e.g. ``"symmetric"`` or ``"gait2"``.
    """
    try:
        return BUILTIN[name]()
    except KeyError:
        raise ParameterError("gait", name, f"one of {', '.join(gait_names())} or a .toml gait file") from None


def gait_from_dict(data: dict, where: str = "gait") -> Gait:
    """Build a gait from a parsed TOML table (see docs/gaits.md).

    Parameters
    ----------
    data : dict
        The table: ``name``, ``description``, ``period`` [s], the ``left`` and
        ``right`` leg tables (each with a ``type``: "sinusoidal" or "stroke") and an
        optional ``steering`` table (docs/steering.md).
    where : str
        Prefix of field names in error messages.
    """
    check_keys(where, data, {"name", "description", "period", "left", "right", "steering"},
               {"left", "right"})
    period = finite(where + ".period", data.get("period", 1.0), low=0.0, low_open=True)
    legs = []
    for side in ("left", "right"):
        table = data[side]
        w = f"{where}.{side}"
        if not isinstance(table, dict):
            raise ParameterError(w, table, "a table")
        kind = table.get("type", "sinusoidal")
        if kind not in LEG_READERS:
            raise ParameterError(w + ".type", kind, f"one of {', '.join(sorted(LEG_READERS))}")
        legs.append(LEG_READERS[kind](table, w, period))
    name = data.get("name", "custom")
    if not isinstance(name, str) or not name:
        raise ParameterError(where + ".name", name, "a non-empty string")
    desc = data.get("description", "")
    steering = (Steering.from_dict(data["steering"], where + ".steering")
                if "steering" in data else None)
    return Gait(name, legs[0], legs[1], period, str(desc), family="file", steering=steering)


def save_gait(gait: Gait, path: str | Path) -> None:
    """Write ``gait`` as a TOML gait file that :func:`load_gait` reads back.

    Parameters
    ----------
    gait : Gait
        Any gait whose legs can be written (sinusoidal and stroke legs).
    path : str or Path
        The ``.toml`` file to write (whole or not at all).
    """
    write_text_atomic(path, dumps_toml(gait.to_dict()), "gait file")


def load_gait(name_or_path: str | Path) -> Gait:
    """A built-in gait by name, or a gait read from a TOML file.

    Parameters
    ----------
    name_or_path : str or Path
        A name from :func:`gait_names`, or the path of a ``.toml`` gait file.
    """
    s = str(name_or_path)
    if s in BUILTIN:
        return get_gait(s)
    if s.endswith(".toml") or Path(s).exists():
        data = read_toml(s, "gait")
        with in_file(s, "gait"):
            from .sequence import is_sequence_table, sequence_from_dict

            if is_sequence_table(data):  # [[segment]] entries: a gait sequence
                return sequence_from_dict(data, base=Path(s).parent)
            return gait_from_dict(data)
    return get_gait(s)
