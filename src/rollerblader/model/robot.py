"""The robot's physical parameters (docs/conventions.md, Reference robot), validated and
immutable."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from .._validation import ParameterError, check_fields, check_keys, finite, in_file, read_toml


@dataclass(frozen=True)
class Robot:
    """Inertial and geometric parameters of the planar ROLLERBLADER.

    Parameters
    ----------
    M : float
        Platform mass, servos and batteries included [kg].
    Ic : float
        Platform rotational inertia about its centre O [kg m^2].
    Ip : float
        Rotational inertia of each (massless) leg link about its pivot [kg m^2].
    m : float
        Mass of each blade assembly, a point mass at the contact point [kg].
    b : float
        Offset of each leg pivot from O along the body y axis [m].
    mu : float
        Lateral (sideways) friction coefficient of the blades [-], >= 0; ``inf`` (the
        default) is the ideal blade that never slides (``docs/slip.md``).
    blade_load : float
        Each blade's share of the robot's weight (M + 2 m) g, g = 9.81 m/s^2, as a
        fraction in [0, 0.5]; the casters carry the rest (1 - 2 blade_load). Default 0.25:
        half the weight on the blades, half on the casters.
    viscous_lateral : float
        Smooth lateral friction of each blade [N s/m], >= 0: when > 0 the blades follow a
        smooth friction law instead of stick and slip (``docs/slip.md``). Default 0.
    rolling : float
        Rolling-resistance coefficient of each blade [-] (force rolling * N_i against its
        rolling velocity), >= 0. Default 0.
    caster_viscous : float
        Viscous friction of the casters on the platform's velocity at O [N s/m], >= 0.
    caster_coulomb : float
        Coulomb friction coefficient of the casters [-] (force caster_coulomb times the
        casters' load against the velocity of O), >= 0.
    Ib : float
        Rotational inertia of each blade about the vertical through its contact point
        [kg m^2], >= 0 (docs/steering.md). Default 0: the model of docs/conventions.md.

    Notes
    -----
    The defaults are the reference robot of the project's model (``docs/conventions.md``);
    the friction and loss parameters default to the ideal, lossless robot, whose runs are
    the exact model's bit for bit.
    """

    M: float = 3.0
    Ic: float = 0.04
    Ip: float = 0.005
    m: float = 0.35
    b: float = 0.12
    mu: float = math.inf
    blade_load: float = 0.25
    viscous_lateral: float = 0.0
    rolling: float = 0.0
    caster_viscous: float = 0.0
    caster_coulomb: float = 0.0
    Ib: float = 0.0

    def __post_init__(self) -> None:
        bounds = {f.name: (0.0, None) for f in fields(self) if f.name not in _FRICTION}
        bounds.update(blade_load=(0.0, 0.5), viscous_lateral=(0.0, None),
                      rolling=(0.0, None), caster_viscous=(0.0, None),
                      caster_coulomb=(0.0, None))
        check_fields(self, "robot", bounds, open_low={"M", "b"})
        mu = self.mu
        if isinstance(mu, bool) or not isinstance(mu, (int, float)) or math.isnan(mu) \
                or mu < 0.0:
            raise ParameterError("robot.mu", mu, "a number >= 0 (inf: blades that never "
                                 "slide)")
        object.__setattr__(self, "mu", float(mu))
        if self.Ic + 2 * self.Ip + 2 * self.m * self.b**2 <= 0.0:
            raise ParameterError("robot.Ic", self.Ic, "Ic > 0 when Ip and m are zero (the "
                                 "platform needs some rotational inertia)")

    @property
    def ideal(self) -> bool:
        """Whether the blades never slide and nothing dissipates (the exact model)."""
        return all(getattr(self, name) == _FRICTION[name] for name in LOSS_PARAMETERS)

    @property
    def weight(self) -> float:
        """The robot's weight (M + 2 m) g [N], g = :data:`GRAVITY`."""
        return (self.M + 2.0 * self.m) * GRAVITY

    @property
    def params(self) -> np.ndarray:
        """The parameters as the array ``[M, Ic, Ip, m, b]`` the generated code takes."""
        return np.array([self.M, self.Ic, self.Ip, self.m, self.b], dtype=np.float64)

    def scaled(self, factor: float) -> Robot:
        """The same robot with every mass and inertia multiplied by ``factor``.

        Parameters
        ----------
        factor : float
            Scale of every mass and inertia, > 0.
        """
        factor = finite("factor", factor, low=0.0, low_open=True)
        return replace(self, M=self.M * factor, Ic=self.Ic * factor,
                       Ip=self.Ip * factor, m=self.m * factor, Ib=self.Ib * factor)

    def to_dict(self) -> dict[str, float]:
        """The parameters by name [kg, kg m^2, m], as a robot file's ``[robot]`` table.

        The friction and loss parameters and the blades' inertia Ib are included only where
        they differ from their defaults, so the table of an ideal robot with fixed blades
        is the one older versions wrote."""
        return {k: v for k, v in asdict(self).items()
                if k not in _OPTIONAL or v != _OPTIONAL[k]}

    @classmethod
    def from_dict(cls, table: dict, where: str = "robot") -> Robot:
        """A robot from a table of parameters (missing ones take their defaults).

        Parameters
        ----------
        table : dict
            Any of ``M``, ``Ic``, ``Ip``, ``m``, ``b`` [kg, kg m^2, m] and the friction
            parameters (see :class:`Robot`).
        where : str
            The table's name in error messages (``robot`` gives ``robot.M``).
        """
        names = {f.name for f in fields(cls)}
        check_keys(where, table, names)
        return cls(**table)

    @classmethod
    def from_toml(cls, path: str | Path) -> Robot:
        """Read a robot from a TOML file.

        The parameters stand either all at the top level or all in a ``[robot]`` table;
        missing ones take their defaults. A ``[servos]`` table (the servo model that
        ``rollerblader fit`` writes beside the robot, read by ``--servo-model``) is not a
        robot parameter and is passed over here. Anything else (an unknown key or table, or
        parameters both at the top level and in ``[robot]``) is refused, naming it, so
        that no setting is silently dropped.

        Parameters
        ----------
        path : str or Path
            The robot file.

        Raises
        ------
        RollerbladerError
            The file cannot be read, is not TOML, or holds an unknown or misplaced key.
        """
        data = read_toml(path, "robot")
        if isinstance(data.get("servos"), dict):
            data = {k: v for k, v in data.items() if k != "servos"}
        names = [f.name for f in fields(cls)]
        with in_file(path, "robot"):
            if "robot" not in data:
                for key, value in data.items():
                    if key not in names:
                        raise ParameterError(key, value, "one of the parameters "
                                             f"{', '.join(names)} or a [robot] table")
                return cls(**data)
            for key, value in data.items():
                if key == "robot":
                    continue
                if key in names:
                    raise ParameterError(key, value, "it inside the [robot] table: this file "
                                         "has one, so top-level parameters would be ignored")
                raise ParameterError(key, value, "only the [robot] table")
            if not isinstance(data["robot"], dict):
                raise ParameterError("robot", data["robot"], "a table of parameters")
            return cls.from_dict(data["robot"], "robot")


GRAVITY = 9.81  # [m/s^2]
# The friction and loss parameters and their defaults (the ideal, lossless robot).
_FRICTION = {"mu": math.inf, "blade_load": 0.25, "viscous_lateral": 0.0, "rolling": 0.0,
             "caster_viscous": 0.0, "caster_coulomb": 0.0}
# The parameters whose defaults make the exact model (the blade load only matters with
# them): any other value runs the slip plant.
LOSS_PARAMETERS = tuple(name for name in _FRICTION if name != "blade_load")
# Parameters written to a robot file only where they differ from these defaults.
_OPTIONAL = {**_FRICTION, "Ib": 0.0}
