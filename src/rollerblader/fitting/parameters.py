"""The parameters :func:`~rollerblader.fitting.fit` can fit, by name.

A fitted parameter changes the *plant*: the robot (:class:`~rollerblader.Robot`) and the
servo model (:class:`~rollerblader.hardware.servo_model.ServoDynamics`) through which the
gait is commanded, ``simulate(robot, follow(gait, servos).gait)``. Each entry of
:data:`PARAMETERS` says how its values enter the plant, their bounds, unit and start
value, and a *span*: the range over which the parameter plausibly varies, used to call a
parameter undetermined when the data leave it uncertain by more than half of that.

The robot's lateral friction ``mu`` and rolling resistance ``rolling`` are one entry each
as soon as :class:`~rollerblader.Robot` has those fields.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace

from .._validation import ParameterError
from ..hardware.servo_model import ServoDynamics
from ..model.robot import Robot


@dataclass(frozen=True)
class Plant:
    """What is simulated: a robot, and the servos through which its gait is commanded.

    Parameters
    ----------
    robot : Robot
        The robot's parameters.
    servos : ServoDynamics
        The servo model (the default is ideal: the commanded gait itself).
    """

    robot: Robot = Robot()
    servos: ServoDynamics = ServoDynamics()


@dataclass(frozen=True)
class FitParameter:
    """One fittable parameter (possibly several values, e.g. one per leg).

    Parameters
    ----------
    name : str
        Its name on the command line and in results (``lag``).
    unit : str
        Unit of its values (``s``, ``kg``, ``1``).
    description : str
        What it is, one line.
    labels : tuple of str
        Names of its values: ``("",)`` for one value, ``("left", "right")`` for two.
    bounds : (float, float)
        Lowest and highest value allowed in the fit [unit].
    span : float
        Plausible range of the parameter [unit]: a value whose standard uncertainty
        exceeds half of it is reported as undetermined.
    get : callable
        ``get(plant) -> tuple of float``: the plant's current values [unit].
    put : callable
        ``put(plant, values) -> Plant``: the plant with these values.
    start : callable
        ``start(plant) -> tuple of float``: where the fit starts [unit] (the plant's own
        values when they are inside the bounds, else a typical value).
    """

    name: str
    unit: str
    description: str
    labels: tuple[str, ...]
    bounds: tuple[float, float]
    span: float
    get: Callable[[Plant], tuple[float, ...]]
    put: Callable[[Plant, Sequence[float]], Plant]
    start: Callable[[Plant], tuple[float, ...]]

    @property
    def size(self) -> int:
        """Number of values."""
        return len(self.labels)

    def value_names(self) -> tuple[str, ...]:
        """The names of its values: ``lag``, or ``leg_gain.left`` and ``leg_gain.right``."""
        return tuple(self.name if not lab else f"{self.name}.{lab}" for lab in self.labels)


def _inside(values: Sequence[float], bounds: tuple[float, float],
            typical: tuple[float, ...]) -> tuple[float, ...]:
    lo, hi = bounds
    if all(math.isfinite(v) and lo <= v <= hi for v in values):
        return tuple(float(v) for v in values)
    return typical


def _lag() -> FitParameter:
    bounds = (0.0, 0.5)

    def get(p: Plant) -> tuple[float, ...]:
        return (float(sum(p.servos.tau)) / 6.0,)

    def put(p: Plant, v: Sequence[float]) -> Plant:
        return replace(p, servos=replace(p.servos, tau=(float(v[0]),) * 6))

    def start(p: Plant) -> tuple[float, ...]:
        value = get(p)
        # no lag is the ideal servo, not a guess: start from a typical hobby servo's
        return value if value[0] > 0 else (0.02,)

    return FitParameter("lag", "s", "servo time constant, the same for all six servos",
                        ("",), bounds, 0.1, get, put,
                        lambda p: _inside(start(p), bounds, (0.02,)))


def _leg_gain() -> FitParameter:
    bounds = (0.2, 2.0)

    def get(p: Plant) -> tuple[float, ...]:
        return tuple(float(g) for g in p.servos.gain)

    def put(p: Plant, v: Sequence[float]) -> Plant:
        return replace(p, servos=replace(p.servos, gain=(float(v[0]), float(v[1]))))

    return FitParameter("leg_gain", "1", "stroke gain of each leg (a weak motor < 1)",
                        ("left", "right"), bounds, 0.5, get, put,
                        lambda p: _inside(get(p), bounds, (1.0, 1.0)))


def _robot_field(name: str, unit: str, description: str, bounds: tuple[float, float],
                 span: float | None, typical: float) -> FitParameter:
    """A field of :class:`Robot`; ``span`` None: the field's own value (a relative span)."""

    def get(p: Plant) -> tuple[float, ...]:
        return (float(getattr(p.robot, name)),)

    def put(p: Plant, v: Sequence[float]) -> Plant:
        return replace(p, robot=replace(p.robot, **{name: float(v[0])}))

    sp = span if span is not None else abs(getattr(Robot(), name)) or typical
    return FitParameter(name, unit, description, ("",), bounds, sp, get, put,
                        lambda p: _inside(get(p), bounds, (typical,)))


def _registry() -> dict[str, FitParameter]:
    entries = [
        _lag(),
        _leg_gain(),
        _robot_field("M", "kg", "platform mass", (0.05, 100.0), None, 3.0),
        _robot_field("m", "kg", "mass of each blade assembly", (0.0, 20.0), None, 0.35),
        _robot_field("Ic", "kg m^2", "platform inertia about O", (1e-5, 10.0), None, 0.04),
        _robot_field("Ip", "kg m^2", "inertia of each leg about its pivot", (0.0, 1.0), None,
                     0.005),
    ]
    robot_fields = {f.name for f in fields(Robot)}
    # helper work in progress adds these robot fields; each is one entry once it exists
    if "mu" in robot_fields:
        entries.append(_robot_field("mu", "1", "lateral friction coefficient of the blades",
                                    (0.0, 100.0), 1.0, 1.0))
    if "rolling" in robot_fields:
        rolling = _robot_field("rolling", "1", "rolling resistance of the blades",
                               (0.0, 10.0), 0.1, 0.01)
        # none is the ideal blade, not a guess, and a poor start: without a loss along
        # the rolling direction a run keeps its start's momentum (docs/slip.md), so the
        # fit starts from a typical skate wheel's instead
        entries.append(replace(rolling, start=lambda p: (
            (0.01,) if rolling.get(p)[0] == 0.0 else rolling.start(p))))
    return {e.name: e for e in entries}


#: Every fittable parameter by name.
PARAMETERS: dict[str, FitParameter] = _registry()


def get_parameters(names: Sequence[str] | str, where: str = "params"
                   ) -> tuple[FitParameter, ...]:
    """The registry entries for ``names`` (a sequence, or one comma-separated string).

    Parameters
    ----------
    names : sequence of str or str
        Parameter names, e.g. ``("lag", "leg_gain")`` or ``"lag,leg_gain"``.
    where : str
        The field named in errors (``--params`` on the command line).

    Raises
    ------
    ParameterError
        An unknown or repeated name, or none at all (listing the known ones).
    """
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",")]
    names = list(names)
    known = ", ".join(PARAMETERS)
    if not names or any(not isinstance(n, str) or not n for n in names):
        raise ParameterError(where, ",".join(map(str, names)),
                             f"a comma-separated list of parameters from: {known}")
    out = []
    for n in names:
        if n not in PARAMETERS:
            raise ParameterError(where, n, f"one of the parameters {known}")
        if any(e.name == n for e in out):
            raise ParameterError(where, ",".join(names), "each parameter once")
        out.append(PARAMETERS[n])
    return tuple(out)
