"""Type II legs written as Fourier series: the paper's Eq. 18 taken to higher order.

    gamma_i(t) = o + sum_k [ a_k cos(2 pi k t / T) + b_k sin(2 pi k t / T) ],  k = 1..K

and d_i likewise, T the gait's period. Order K = 1 is Eq. 18 with both variables at the
gait's period. The blade is down all the time (or up all the time). Each harmonic compiles
to one layer of the shape path (pieces over the same time add up), so the simulator
evaluates the series exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import ParameterError, check_keys, finite
from .gait import Leg
from .limits import check_ranges
from .path import Segment

MAX_ORDER = 12
_RANGE_SAMPLES = 1024  # samples per period for the range checks


@dataclass(frozen=True)
class FourierSeries:
    """``offset + sum_k cos[k-1] cos(2 pi k t / T) + sin[k-1] sin(2 pi k t / T)``.

    Parameters
    ----------
    offset : float
        Mean value [rad or m].
    cos, sin : tuple of float
        Coefficients of the harmonics k = 1..K [rad or m]; both of length K.
    """

    offset: float
    cos: tuple[float, ...] = ()
    sin: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "cos", tuple(float(c) for c in self.cos))
        object.__setattr__(self, "sin", tuple(float(c) for c in self.sin))

    @property
    def order(self) -> int:
        """K, the highest harmonic."""
        return len(self.cos)

    def check(self, where: str) -> None:
        """Raise a ParameterError for a coefficient that is not finite, or for cosine and
        sine lists of different lengths or longer than ``MAX_ORDER``.

        Parameters
        ----------
        where : str
            The series' name in messages (e.g. ``"gait.left.gamma"``).
        """
        finite(where + ".offset", self.offset)
        if len(self.cos) != len(self.sin):
            raise ParameterError(where + ".sin", f"{len(self.sin)} coefficients",
                                 f"as many as {where}.cos ({len(self.cos)})")
        if len(self.cos) > MAX_ORDER:
            raise ParameterError(where + ".cos", f"{len(self.cos)} coefficients",
                                 f"at most {MAX_ORDER} harmonics")
        for name, cs in (("cos", self.cos), ("sin", self.sin)):
            for k, c in enumerate(cs):
                finite(f"{where}.{name}[{k}]", c)

    def segments(self, period: float) -> tuple[Segment, ...]:
        """The offset and one layer per non-zero harmonic, each over the whole period.

        Parameters
        ----------
        period : float
            The gait's period T [s].
        """
        w = 2.0 * math.pi / period
        out = [Segment(0.0, period, 0.0, (self.offset, 0.0, 0.0, 0.0))]
        for k, (a, b) in enumerate(zip(self.cos, self.sin, strict=True), start=1):
            if a != 0.0 or b != 0.0:  # a cos + b sin = hypot(a, b) sin(w k t + atan2(a, b))
                out.append(Segment(0.0, period, 0.0, amplitude=math.hypot(a, b),
                                   omega=k * w, phase=math.atan2(a, b)))
        return tuple(out)

    def values(self, u: np.ndarray) -> np.ndarray:
        """The series at phases ``u`` = t / T (cycles).

        Parameters
        ----------
        u : numpy.ndarray
            Time as a fraction of the period.
        """
        out = np.full(np.shape(u), self.offset, dtype=float)
        for k, (a, b) in enumerate(zip(self.cos, self.sin, strict=True), start=1):
            out += a * np.cos(2 * math.pi * k * u) + b * np.sin(2 * math.pi * k * u)
        return out

    @property
    def range(self) -> tuple[float, float]:
        """Smallest and largest value over a period (sampled at 1024 points)."""
        v = self.values(np.arange(_RANGE_SAMPLES) / _RANGE_SAMPLES)
        return float(v.min()), float(v.max())

    def negated(self) -> FourierSeries:
        return FourierSeries(-self.offset, tuple(-c for c in self.cos),
                             tuple(-c for c in self.sin))

    def to_dict(self) -> dict:
        return {"offset": self.offset, "cos": list(self.cos), "sin": list(self.sin)}

    @classmethod
    def from_dict(cls, table, where: str) -> FourierSeries:
        """A series from a number (held fixed) or a table of ``offset``, ``cos``, ``sin``.

        Parameters
        ----------
        table : float or dict
            The value or the table.
        where : str
            The table's name in messages.
        """
        if isinstance(table, (int, float)) and not isinstance(table, bool):
            return cls(finite(where, table))
        if not isinstance(table, dict):
            raise ParameterError(where, table, "a number or a table with offset, cos, sin")
        check_keys(where, table, {"offset", "cos", "sin"}, {"offset"})
        lists = {}
        for name in ("cos", "sin"):
            v = table.get(name, [])
            if not isinstance(v, list):
                raise ParameterError(f"{where}.{name}", v, "a list of numbers")
            lists[name] = v
        n = max(len(lists["cos"]), len(lists["sin"]))
        for name in ("cos", "sin"):  # a missing list means zeros
            if name not in table:
                lists[name] = [0.0] * n
        for name, v in lists.items():
            for k, c in enumerate(v):
                finite(f"{where}.{name}[{k}]", c)
        s = cls(finite(where + ".offset", table["offset"]), tuple(lists["cos"]),
                tuple(lists["sin"]))
        s.check(where)
        return s


@dataclass(frozen=True)
class FourierLeg(Leg):
    """A leg whose gamma and d are Fourier series in the gait's period, blade down (or up).

    Parameters
    ----------
    gamma : FourierSeries
        Leg angle relative to the platform [rad]; for leg 1 positive sweeps it backwards.
    d : FourierSeries
        Leg extension from the pivot to the blade's contact point [m].
    down : bool
        Whether the blade is on the ground for the whole gait.
    """

    gamma: FourierSeries
    d: FourierSeries
    down: bool = True

    def gamma_segments(self, period):
        """The offset and harmonics of gamma [rad], one layer each.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """
        return self.gamma.segments(period)

    def d_segments(self, period):
        """The offset and harmonics of d [m], one layer each.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """
        return self.d.segments(period)

    def switches(self, period):
        """The blade is down (or up) all the time: ``(down, ())``.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s] (unused).
        """
        return bool(self.down), ()

    def check(self, where, period):
        """Raise a ParameterError for a series out of range (d within the leg's reach,
        gamma strictly within -pi/2..pi/2, over the whole period).

        Parameters
        ----------
        where : str
            The leg's name in messages (e.g. ``"gait.left"``).
        period : float
            The gait's cycle period T [s].
        """
        for name, s in (("gamma", self.gamma), ("d", self.d)):
            if not isinstance(s, FourierSeries):
                raise ParameterError(f"{where}.{name}", s, "a FourierSeries")
            s.check(f"{where}.{name}")
        check_ranges(where, self.d.range, self.gamma.range, self.down)

    def mirrored(self) -> FourierLeg:
        return FourierLeg(self.gamma.negated(), self.d, self.down)

    def to_dict(self):
        return {"type": "fourier", "down": self.down, "gamma": self.gamma.to_dict(),
                "d": self.d.to_dict()}

    @classmethod
    def from_dict(cls, table: dict, where: str, period: float = 1.0) -> FourierLeg:
        """A Fourier leg from a gait file's leg table (``type = "fourier"``).

        Parameters
        ----------
        table : dict
            The table: ``gamma`` and ``d`` (series, see :meth:`FourierSeries.from_dict`),
            optionally ``down`` (bool, default true).
        where : str
            The table's name in messages (e.g. ``"gait.left"``).
        period : float, optional
            The gait's period [s] (the series' period; unused here).
        """
        check_keys(where, table, {"type", "down", "gamma", "d"}, {"gamma", "d"})
        down = table.get("down", True)
        if not isinstance(down, bool):
            raise ParameterError(f"{where}.down", down, "true or false")
        return cls(FourierSeries.from_dict(table["gamma"], where + ".gamma"),
                   FourierSeries.from_dict(table["d"], where + ".d"), down)
