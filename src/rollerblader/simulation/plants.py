"""The plants the hybrid run advances: what differs between the robot's models.

A plant supplies the physics of one model to the one hybrid run of
:mod:`rollerblader.simulation.simulate`; the run itself (windows, cuts, contact changes,
shape-rate jumps, singular instants, samples, cycle boundaries, the result) is shared.
A plant says

* its shape path as the compiled evaluator reads it (``path``: four shape variables for
  the fixed blades, six with the steering angles after them), and the kernel parameters
  ``P`` (the dynamics pick the model's generated kernels by the shape's length, so both
  formulations serve every plant unchanged);
* where its two-blade constraints lose rank (``scan``) and whether a piece may pass there
  (``check_piece``): the one singular scan of that plant, which every caller uses
  (:func:`singular_instants`);
* how a user's start velocity is checked against its blades (``check_velocity``).

:data:`PLANTS` names them; :func:`choose_plant` is the default rule of
:func:`~rollerblader.simulation.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validation import ParameterError
from ..dynamics.steered import steer_params
from ..gaits.gait import Gait
from ..gaits.path import ShapePath
from ..model.kernels import model_body_terms
from ..model.robot import Robot
from . import singular, steering

# Plant names, in the order the default rule considers them.
PLANTS = ("fixed", "steering", "slip")
# Largest sideways slip [m/s] (per unit of the largest velocity component) tolerated in a
# user's initial velocity: what nine typed digits can reach, far below any physical slip.
VELOCITY_TOL = 1e-7


def steered_path(gait: Gait) -> ShapePath:
    """The gait's shape path with the blades' steering angles as two more variables:
    r = (gamma1, d1, gamma2, d2, delta1, delta2), the steering from
    :meth:`~rollerblader.gaits.gait.Gait.steering_segments` (period T; delta = 0 for a
    gait, or a sequence's member, without steering).

    Parameters
    ----------
    gait : Gait
        The gait.
    """
    legs = gait.path
    T = gait.period
    return ShapePath(tuple(legs.periods) + (T, T),
                     tuple(legs.segments) + tuple(gait.steering_segments()))


def _steering_is_zero(gait: Gait) -> bool:
    return all(s.amplitude == 0.0 and s.poly[0] == 0.0
               for segs in gait.steering_segments() for s in segs)


@dataclass(eq=False)
class FixedBlades:
    """The robot of docs/conventions.md: blades fixed across their legs, ideal constraints.

    Parameters
    ----------
    robot : Robot
        The robot.
    gait : Gait
        The gait.
    """

    robot: Robot
    gait: Gait
    name: str = field(default="fixed", init=False)
    # the module whose scan(path, t0, t1, P, window) and check_piece(...) serve the plant,
    # and how its axles are named in messages
    _scanner = singular
    _axle = ""

    def __post_init__(self) -> None:
        self.P = self.robot.params
        self.path = self.gait.path

    def scan(self, t0: float, t1: float, window: float):
        """The singular instants in [t0, t1] [s] and the basis flip (+1 or -1) at each.

        Parameters
        ----------
        t0, t1 : float
            The interval [s].
        window : float
            Half-width [s] of the interpolation window (where the flip is judged).
        """
        return self._scanner.scan(self.path, t0, t1, self.P, window)

    def check_piece(self, ta: float, tb: float, times) -> None:
        """Refuse a two-blade piece [ta, tb] [s] that stays singular or reaches a singular
        configuration with shape rates the constraints cannot accept there.

        Parameters
        ----------
        ta, tb : float
            The piece [s].
        times : numpy.ndarray
            Its singular instants [s].
        """
        self._scanner.check_piece(self.path, ta, tb, times, self.P, self.gait.name)

    def check_velocity(self, sample, contacts, xi) -> None:
        """Refuse a body velocity the blades down cannot roll with.

        Parameters
        ----------
        sample : ShapeSample
            The shape and its rate at the start (this plant's variables).
        contacts : (bool, bool)
            Which blades are down.
        xi : numpy.ndarray
            Body velocity [m/s, m/s, rad/s].
        """
        _check_velocity(self.P, sample, contacts, xi, self._axle)


@dataclass(eq=False)
class SteeredBlades(FixedBlades):
    """The robot with steerable blades (docs/steering.md): each blade turned
    by a prescribed delta_i about the vertical, with rotational inertia Ib.

    Parameters
    ----------
    robot : Robot
        The robot (``Ib`` [kg m^2] used).
    gait : Gait
        The gait (``steering`` None: delta = 0).
    """

    name: str = field(default="steering", init=False)
    _scanner = steering  # its scan: where the steered axle lines coincide
    _axle = " steered"

    def __post_init__(self) -> None:
        self.P = steer_params(self.robot)
        self.path = steered_path(self.gait)


def _check_velocity(P, sample, contacts, xi, what: str) -> None:
    r = np.asarray(sample.r, float)
    n = 3 + len(r)
    Mb, Ab = np.empty((n, n)), np.empty((2, n))
    model_body_terms(r, P, Mb, Ab)
    v = np.concatenate([xi, sample.rdot])
    rows = [b for b in (0, 1) if contacts[b]]
    if not rows:
        return
    A = Ab[rows]
    # nearest velocity the blades accept (least squares), to tell the user
    nearest = xi - np.linalg.pinv(A[:, :3]) @ (A @ v)
    for blade in rows:
        slip = float(Ab[blade] @ v)
        if abs(slip) > VELOCITY_TOL * max(1.0, float(np.abs(v).max())):
            name = ("left", "right")[blade]
            raise ParameterError(
                "initial_velocity", tuple(float(a) for a in xi),
                f"a body velocity the {name} blade can roll with (it would slide "
                f"sideways along its{what} axle at {slip:+.4g} m/s; the constraint is "
                f"{Ab[blade, 0] + 0.0:+.4g} xi_x {Ab[blade, 1] + 0.0:+.4g} xi_y "
                f"{Ab[blade, 2] + 0.0:+.4g} xi_theta + d{blade + 1}dot = 0; the nearest "
                f"velocity it accepts is {','.join(f'{c:.9g}' for c in nearest)}; or "
                "start with start=Start(..., law='touchdown') for the model's touchdown "
                "impulse onto the blades)")


def choose_plant(robot: Robot, gait: Gait) -> str:
    """The plant :func:`~rollerblader.simulation.simulate` runs by default: ``slip`` when
    the robot has finite friction or losses (with steerable blades if the gait steers),
    ``steering`` when the gait steers its blades or they have rotational inertia
    (``robot.Ib > 0``), else ``fixed``.

    Parameters
    ----------
    robot : Robot
        The robot.
    gait : Gait
        The gait.
    """
    if not robot.ideal:
        return "slip"
    if gait.steers or robot.Ib > 0.0:
        return "steering"
    return "fixed"


def make_plant(name: str, robot: Robot, gait: Gait) -> FixedBlades:
    """The plant called ``name`` (one of ``fixed``, ``steering``) for robot and gait.

    Parameters
    ----------
    name : str
        The plant's name.
    robot : Robot
        The robot.
    gait : Gait
        The gait.
    """
    if name == "fixed":
        if gait.steers and not _steering_is_zero(gait):
            raise ParameterError("plant", name, "'steering' for a gait that steers its "
                                 "blades (the fixed plant cannot turn them)")
        if robot.Ib > 0.0:
            raise ParameterError("plant", name, f"'steering' for a robot with blade "
                                 f"inertia Ib = {robot.Ib:g} kg m^2 (the fixed plant "
                                 "has none)")
        return FixedBlades(robot, gait)
    if name == "steering":
        return SteeredBlades(robot, gait)
    raise ParameterError("plant", name, f"one of {list(PLANTS)}")


def singular_instants(robot: Robot, gait: Gait, t0: float, t1: float,
                      window: float = 1e-3) -> np.ndarray:
    """The instants in [t0, t1] [s] where the constraints of the plant that
    :func:`~rollerblader.simulation.simulate` runs for robot and gait lose rank with both
    blades down (their axle lines coincide), whatever the contact schedule: the scan
    every caller shares (simulate, the studio, synthesis limits).

    Parameters
    ----------
    robot : Robot
        The robot.
    gait : Gait
        The gait.
    t0, t1 : float
        The interval [s].
    window : float
        Half-width [s] of the window in which a basis flip is judged.
    """
    name = choose_plant(robot, gait)
    plant = SteeredBlades(robot, gait) if name == "steering" else FixedBlades(robot, gait)
    return plant.scan(t0, t1, window)[0]
