"""Coasting and braking gaits (docs/control.md, "Coasting and braking").

* :func:`coast`: both blades lifted, the shape held. The robot rolls on its casters and
  keeps its momentum: with no blade down nothing acts on it in the plane, so its linear
  momentum and its angular momentum are conserved and, with the shape held, so is its
  kinetic energy. The centre of mass moves in a straight line at constant speed while
  the platform turns at a constant rate about it (point O then runs round a circle about
  the centre of mass, or in a straight line if the robot does not turn).
* :func:`brake_for` / :func:`brake`: bring a moving robot to rest with two touchdowns.
  In the ideal model only touchdowns dissipate: each projects the velocity, in the
  kinetic-energy metric, onto the motions the new contacts allow. The brake

  1. lifts both blades and, in the air, swings leg 2 until it is parallel to leg 1
     (shape A: gamma2 = gamma1, both reaches 0.345 m; from a shape with gamma1 near 0,
     leg 1 swings instead). Both blades then touch down (at t = 0.35 T). With the axles
     parallel the only motion left is a translation along the rolling direction (angle
     gamma1 in the body frame): the touchdown removes every rotation and the momentum
     across that direction;
  2. lifts both blades again and swings leg 2 to gamma2 = c in the air. With no blade
     down the centre of mass keeps its velocity and, since the angular momentum about it
     is zero after step 1, the platform turns by a purely geometric angle (it depends on
     the path in shape space only, not on the speed);
  3. puts both blades down at shape B (t = 0.72 T). There the only motion allowed is a
     rotation about the point where the two axle lines meet; its momentum is the linear
     momentum's moment about that point. ``c`` is chosen so that the line of the
     momentum passes through it: the moment is zero and the touchdown removes the rest.
     The robot is at rest;
  4. lifts the blades and brings leg 2 back to the start shape in the air (the robot
     stays at rest, only turning a little in place), so the gait ends where it began.

  Because step 1 leaves a translation whatever the velocity before it, and steps 2-3 do
  not depend on its speed or direction, the same gait stops the robot from every
  velocity: the kinetic energy after step 3 is zero up to the integrator's error. ``c``
  depends on the masses (the centre of mass and the geometric turn), so a brake is
  designed for a robot; :func:`brake` is the one for the reference robot.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import ParameterError, finite
from .gait import Gait
from .limits import GAMMA_LIMIT, LEG_REACH
from .sequence import Adaptive, SequenceGait, compile_sequence
from .sinusoidal import Sinusoid, SinusoidalLeg

# The shape coast and brake hold when they stand alone: legs swept back as in the Type I
# gaits (gamma1 = +0.4, gamma2 = -0.4 rad) at the Type II gaits' mean reach (0.345 m).
REFERENCE_SHAPE = (0.4, 0.345, -0.4, 0.345)
# Brake timing, fractions of its period: touchdown A, liftoff, touchdown B, liftoff.
BRAKE_TIMES = (0.35, 0.42, 0.72, 0.78)
# Default period of the brake [s] (inside the prototype's servo speeds at 4.8 V).
BRAKE_PERIOD = 1.0
# Reach of both legs [m] at the two touchdowns (the Type II gaits' mean reach).
BRAKE_REACH = 0.345
# Range of gamma searched for the second touchdown [rad]: the prototype's joint limits
# (+-60 deg, data/leg.toml) less a margin.
BRAKE_GAMMA_RANGE = (-1.0, 1.0)
# Smallest |gamma| of the parallel legs at the first touchdown [rad]: at gamma1 = gamma2 =
# 0 the axle lines coincide and the two-blade mode is undefined.
MIN_PARALLEL_GAMMA = 0.1


def _check_shape(shape, where: str) -> tuple[float, float, float, float]:
    if not hasattr(shape, "__len__") or len(shape) != 4:
        raise ParameterError(where, shape, "four numbers gamma1, d1, gamma2, d2")
    out = []
    for name, v in zip(("gamma1", "d1", "gamma2", "d2"), shape, strict=True):
        if name.startswith("gamma"):
            out.append(finite(f"{where}.{name}", v, low=-GAMMA_LIMIT, high=GAMMA_LIMIT,
                              low_open=True, high_open=True))
        else:
            out.append(finite(f"{where}.{name}", v, low=LEG_REACH[0], high=LEG_REACH[1]))
    return tuple(out)


def _held(value: float, period: float) -> Sinusoid:
    return Sinusoid(value, 0.0, period)


def _eased(v0: float, v1: float, duration: float) -> Sinusoid:
    """From v0 to v1 over ``duration`` along (1 - cos)/2: half a sinusoid of period
    2 x duration, with zero rate at both ends."""
    if v0 == v1:
        return _held(v0, 2.0 * duration)
    return Sinusoid(0.5 * (v0 + v1), 0.5 * (v1 - v0), 2.0 * duration, -0.5 * math.pi)


def move(name: str, start, end, duration: float, down: bool) -> Gait:
    """A gait of one stroke: the shape eased from ``start`` to ``end``, blades held down
    (``down``) or up.

    Parameters
    ----------
    name : str
        The gait's name.
    start, end : sequence of 4 floats
        Shapes (gamma1 [rad], d1 [m], gamma2 [rad], d2 [m]).
    duration : float
        The stroke's duration = the gait's period [s].
    down : bool
        Whether both blades are on the ground.
    """
    s, e = start, end
    legs = [SinusoidalLeg(_eased(s[k], e[k], duration), _eased(s[k + 1], e[k + 1], duration),
                          down) for k in (0, 2)]
    return Gait(name, legs[0], legs[1], duration, f"{name}: one stroke", family="move")


def coast(shape=REFERENCE_SHAPE, period: float = 1.0) -> Gait:
    """Both blades lifted and the shape held: the robot rolls on and keeps its momentum.

    Parameters
    ----------
    shape : sequence of 4 floats
        The shape held (gamma1 [rad], d1 [m], gamma2 [rad], d2 [m]); default
        ``REFERENCE_SHAPE``. In a sequence, the shape where the segment before ends.
    period : float
        Cycle period [s].
    """
    g1, d1, g2, d2 = _check_shape(shape, "coast.shape")
    period = finite("coast.period", period, low=0.0, low_open=True)
    return Gait("coast", SinusoidalLeg(_held(g1, period), _held(d1, period), False),
                SinusoidalLeg(_held(g2, period), _held(d2, period), False), period,
                "both blades up, shape held: rolls on with its momentum (casters only)",
                family="coast")


# -- the brake's design ----------------------------------------------------------------------
def _terms(r, P) -> tuple[np.ndarray, np.ndarray]:
    from ..model.kernels import body_terms

    Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
    body_terms(np.asarray(r, dtype=float), P, Mb, Ab)
    return Mb, Ab


def air_turn(P, start, end, moving: int, nodes: int = 48) -> float:
    """The platform's turn [rad] while leg ``moving`` (0 or 1) swings its gamma from
    ``start`` to ``end`` (other variables held) with no blade down and zero angular
    momentum about the centre of mass: the integral of theta' = -(M_gg^-1 M_gr r')_theta
    along the path (Gauss-Legendre).

    Parameters
    ----------
    P : numpy.ndarray, shape (5,)
        Robot parameters ``[M, Ic, Ip, m, b]``.
    start, end : sequence of 4 floats
        The shapes at either end (they differ only in the moving leg's gamma).
    moving : int
        0: gamma1 moves; 1: gamma2 moves.
    nodes : int
        Quadrature nodes.
    """
    k = 2 * moving
    x, w = np.polynomial.legendre.leggauss(nodes)
    g0, g1 = start[k], end[k]
    half = 0.5 * (g1 - g0)
    e = np.zeros(4)
    e[k] = 1.0
    total = 0.0
    for xi, wi in zip(x, w, strict=True):
        r = np.array(start, dtype=float)
        r[k] = g0 + half * (xi + 1.0)
        Mb, _ = _terms(r, P)
        total += wi * float(-np.linalg.solve(Mb[:3, :3], Mb[:3, 3:] @ e)[2])
    return total * half


def _residual(P, shape_a, c: float, moving: int) -> float:
    """The momentum along the two-blade motion at shape B (the moving leg at ``c``) of
    the unit translation left by the touchdown at shape A, after the turn in the air."""
    k = 2 * moving
    gA = shape_a[k]
    shape_b = list(shape_a)
    shape_b[k] = c
    dth = air_turn(P, shape_a, shape_b, moving)
    ang = gA - dth  # the translation's direction in the body frame at B
    v = np.array([math.cos(ang), math.sin(ang), 0.0])
    Mb, Ab = _terms(shape_b, P)
    z = np.linalg.svd(Ab[:, :3])[2][-1]  # the motion both blades allow (shape held)
    return float(z @ Mb[:3, :3] @ v)


def _second_touchdown(P, shape_a, moving: int, near: float) -> float | None:
    """The gamma of the moving leg at which the second touchdown stops the robot, the
    root nearest ``near``; None if there is none in ``BRAKE_GAMMA_RANGE``."""
    from scipy.optimize import brentq  # late: importing the package stays light

    k = 2 * moving
    grid = np.linspace(*BRAKE_GAMMA_RANGE, 81)
    # keep away from the parallel (translation) shape itself and from gamma1 = gamma2 = 0
    other = shape_a[2 - k]
    vals = []
    for c in grid:
        vals.append(np.nan if abs(c - other) < 0.05 else _residual(P, shape_a, c, moving))
    roots = []
    for c0, c1, f0, f1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if np.isfinite(f0) and np.isfinite(f1) and f0 * f1 < 0:
            roots.append(brentq(lambda c: _residual(P, shape_a, c, moving), c0, c1,
                                xtol=1e-14, rtol=1e-14))
    if not roots:
        return None
    return min(roots, key=lambda c: abs(c - near))


def brake_for(robot=None, shape=REFERENCE_SHAPE, period: float = BRAKE_PERIOD
              ) -> SequenceGait:
    """A brake designed for ``robot``, starting and ending at ``shape``.

    Parameters
    ----------
    robot : Robot, optional
        The robot whose masses set the second touchdown's leg angle; default the
        reference robot.
    shape : sequence of 4 floats
        Where the brake starts and ends (gamma1 [rad], d1 [m], gamma2 [rad], d2 [m]):
        in a sequence, where the segment before ends.
    period : float
        The brake's period [s]; the robot is at rest from 0.72 x period on.

    Returns
    -------
    SequenceGait
        Five strokes (see the module's docstring), blades up at its start, so a robot
        may start it with any body velocity.

    Raises
    ------
    ParameterError
        If no second touchdown within the leg's range stops this robot from this shape.
    """
    from ..model.robot import Robot

    robot = Robot() if robot is None else robot
    if not isinstance(robot, Robot):
        raise ParameterError("robot", robot, "a rollerblader.Robot")
    r0 = _check_shape(shape, "brake.shape")
    period = finite("brake.period", period, low=0.0, low_open=True)
    P = robot.params
    # which leg swings: the one whose partner is far enough from gamma = 0 to be copied
    order = (1, 0) if abs(r0[0]) >= abs(r0[2]) else (0, 1)
    for moving in order:
        k = 2 * moving
        keep = r0[2 - k]
        if abs(keep) < MIN_PARALLEL_GAMMA:
            continue
        a = list(r0)
        a[k] = keep
        a[1] = a[3] = BRAKE_REACH  # both reaches to mid range: less inertia to swing
        c = _second_touchdown(P, a, moving, r0[k])
        if c is not None:
            break
    else:
        shown = ", ".join(f"{n} = {v:.4g}" for n, v in zip(("gamma1", "d1", "gamma2", "d2"),
                                                           r0, strict=True))
        raise ParameterError(
            "brake.shape", shown, "a shape with a leg at |gamma| >= "
            f"{MIN_PARALLEL_GAMMA} rad from which two touchdowns stop the robot (legs "
            "parallel, then an axle crossing the line of the momentum)")
    b = list(a)
    b[k] = c
    t_a, t_l, t_b, t_r = BRAKE_TIMES
    T = period
    strokes = [
        (move("brake-align", r0, a, t_a * T, False), 1),
        (move("brake-stop-1", a, a, (t_l - t_a) * T, True), 1),
        (move("brake-swing", a, b, (t_b - t_l) * T, False), 1),
        (move("brake-stop-2", b, b, (t_r - t_b) * T, True), 1),
        (move("brake-return", b, r0, (1.0 - t_r) * T, False), 1),
    ]
    return compile_sequence(strokes, name="brake",
                         description="two touchdowns (legs parallel, then an axle across "
                                     "the momentum's line) stop the robot from any velocity")


def brake() -> SequenceGait:
    """The brake for the reference robot from ``REFERENCE_SHAPE`` (:func:`brake_for`)."""
    return brake_for(None, REFERENCE_SHAPE)


# Gaits that take their shape from their place in a sequence, by name.
ADAPTIVE: dict[str, Adaptive] = {
    "coast": Adaptive(lambda shape: coast(shape), REFERENCE_SHAPE),
    "brake": Adaptive(lambda shape: brake_for(None, shape), REFERENCE_SHAPE),
}

__all__ = ["ADAPTIVE", "BRAKE_TIMES", "REFERENCE_SHAPE", "air_turn", "brake", "brake_for",
           "coast", "move"]
