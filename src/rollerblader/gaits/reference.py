"""The reference gaits of the project's model (docs/conventions.md, "Reference gaits"):
each a function that builds its :class:`Gait`. Looked up by name (``get_gait``) and read
from files in :mod:`rollerblader.gaits.library`; ``coast`` and ``brake`` are in
:mod:`rollerblader.gaits.braking`.
"""

from __future__ import annotations

import math

from .gait import Gait
from .sinusoidal import Sinusoid, SinusoidalLeg
from .steering import BladeSteering, Steering
from .stroke import Phase, StrokeLeg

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
