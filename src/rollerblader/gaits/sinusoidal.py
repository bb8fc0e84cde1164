"""Type II legs: sinusoidal gamma and d, the paper's Eq. 18 in full.

    d_i = d_io + d_ic sin(2 pi t / T_di + phi_di),
    gamma_i = gamma_io + gamma_ic sin(2 pi t / T_gammai + phi_gammai).

A leg's blade is down all the time (``down = True``, the paper's Type II) or up all the
time; an amplitude of zero holds that variable fixed, so a file can freeze the shape and
choose which blades touch the ground (a robot coasting on one blade, say).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validation import ParameterError, check_keys, finite
from .gait import Leg
from .limits import check_ranges
from .path import Segment


@dataclass(frozen=True)
class Sinusoid:
    """``offset + amplitude * sin(2 pi t / period + phase)``.

    Parameters
    ----------
    offset : float
        Mean value [rad or m].
    amplitude : float
        Amplitude [rad or m]; 0 holds the variable at ``offset``.
    period : float
        Period [s].
    phase : float
        Phase at t = 0 [rad].
    """

    offset: float
    amplitude: float = 0.0
    period: float = 1.0
    phase: float = 0.0

    def check(self, where: str) -> None:
        """Raise a ParameterError for a field that is not finite or out of range.

        Parameters
        ----------
        where : str
            The sinusoid's name in messages (e.g. ``"gait.left.gamma"``).
        """
        finite(where + ".offset", self.offset)
        finite(where + ".amplitude", self.amplitude)
        finite(where + ".period", self.period, low=0.0, low_open=True)
        finite(where + ".phase", self.phase)

    def segments(self) -> tuple[Segment, ...]:
        return (Segment(0.0, self.period, 0.0, (self.offset, 0.0, 0.0, 0.0), self.amplitude,
                        2.0 * math.pi / self.period, self.phase),)

    @property
    def range(self) -> tuple[float, float]:
        a = abs(self.amplitude)
        return self.offset - a, self.offset + a

    def negated(self) -> Sinusoid:
        return Sinusoid(-self.offset, -self.amplitude, self.period, self.phase)

    def to_dict(self) -> dict:
        return {"offset": self.offset, "amplitude": self.amplitude, "period": self.period,
                "phase": self.phase}

    @classmethod
    def from_dict(cls, table, where: str, period: float = 1.0) -> Sinusoid:
        """Read a sinusoid from a number (held fixed) or a table; a table without a
        ``period`` takes ``period`` (the gait's) [s].

        Parameters
        ----------
        table : float or dict
            A number (held fixed) or a table of ``offset``, ``amplitude``, ``period`` [s]
            and ``phase`` [rad].
        where : str
            The table's name in messages.
        period : float, optional
            The gait's period [s], the default of the sinusoid's.
        """
        if isinstance(table, (int, float)) and not isinstance(table, bool):
            return cls(offset=finite(where, table), period=period)  # held fixed
        if not isinstance(table, dict):
            raise ParameterError(where, table, "a number or a table with offset, amplitude,"
                                 " period, phase")
        check_keys(where, table, {"offset", "amplitude", "period", "phase"}, {"offset"})
        s = cls(**{"period": period, **table})
        s.check(where)
        return s


@dataclass(frozen=True)
class SinusoidalLeg(Leg):
    """A leg whose gamma and d are sinusoids and whose blade stays down (or up).

    Parameters
    ----------
    gamma : Sinusoid
        Leg angle relative to the platform [rad]; for leg 1 positive sweeps it backwards.
    d : Sinusoid
        Leg extension from the pivot to the blade's contact point [m].
    down : bool
        Whether the blade is on the ground for the whole gait.
    """

    gamma: Sinusoid
    d: Sinusoid
    down: bool = True

    def gamma_segments(self, period):
        """The sinusoid of gamma [rad] as one piece.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s] (unused: the sinusoid has its own).
        """
        return self.gamma.segments()

    def d_segments(self, period):
        """The sinusoid of d [m] as one piece.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s] (unused: the sinusoid has its own).
        """
        return self.d.segments()

    def variable_periods(self, period):
        """The periods of the gamma and d sinusoids [s].

        Parameters
        ----------
        period : float
            The gait's cycle period T [s] (unused).
        """
        return self.gamma.period, self.d.period

    def switches(self, period):
        """The blade is down (or up) all the time: ``(down, ())``.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s] (unused).
        """
        return bool(self.down), ()

    def check(self, where, period):
        """Raise a ParameterError for a sinusoid out of range (d must stay within the leg's
        reach, gamma strictly within -pi/2..pi/2).

        Parameters
        ----------
        where : str
            The leg's name in messages (e.g. ``"gait.left"``).
        period : float
            The gait's cycle period T [s].
        """
        for name, s in (("gamma", self.gamma), ("d", self.d)):
            if not isinstance(s, Sinusoid):
                raise ParameterError(f"{where}.{name}", s, "a Sinusoid")
            s.check(f"{where}.{name}")
        check_ranges(where, self.d.range, self.gamma.range, self.down)

    def mirrored(self) -> SinusoidalLeg:
        return SinusoidalLeg(self.gamma.negated(), self.d, self.down)

    def to_dict(self):
        return {"type": "sinusoidal", "down": self.down, "gamma": self.gamma.to_dict(),
                "d": self.d.to_dict()}

    @classmethod
    def from_dict(cls, table: dict, where: str, period: float = 1.0) -> SinusoidalLeg:
        """A sinusoidal leg from a gait file's leg table (``type = "sinusoidal"``).

        Parameters
        ----------
        table : dict
            The table: ``gamma`` and ``d`` (sinusoids, see :meth:`Sinusoid.from_dict`),
            optionally ``down`` (bool, default true).
        where : str
            The table's name in messages (e.g. ``"gait.left"``).
        period : float, optional
            The gait's period [s], the default of the sinusoids'.
        """
        check_keys(where, table, {"type", "down", "gamma", "d"}, {"gamma", "d"})
        down = table.get("down", True)
        if not isinstance(down, bool):
            raise ParameterError(f"{where}.down", down, "true or false")
        return cls(Sinusoid.from_dict(table["gamma"], where + ".gamma", period),
                   Sinusoid.from_dict(table["d"], where + ".d", period), down)
