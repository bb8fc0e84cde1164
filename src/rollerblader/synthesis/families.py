"""Gait families: a parameter vector in, a gait out.

Each family names its parameters, bounds them, and turns a vector into a
:class:`~rollerblader.gaits.Gait`:

* :class:`Type2Family`: both blades down all the time, each of gamma1, d1, gamma2, d2 a
  Fourier series of order K in the period (K = 1 is the paper's Eq. 18; written as
  sinusoidal legs then, as Fourier legs otherwise). 4 (2K + 1) parameters.
* :class:`Type1Family`: the paper's Type I legs (PUSH, COAST, lifted RETURN) with the leg
  angle, the reach at the start and end of PUSH, the PUSH and COAST fractions per leg, and
  when the right leg's cycle starts. 11 parameters.
* :class:`MixedFamily`: a sinusoidal left leg (K = 1) with a Type I right leg. 12
  parameters.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from .._validation import ParameterError, finite
from ..gaits import FourierLeg, FourierSeries, Gait, Phase, Sinusoid, SinusoidalLeg, StrokeLeg

FAMILIES = ("type2", "type1", "mixed")
MAX_ORDER = 6
# bounds of the coefficients (the hardware constraints do the real limiting)
_GAMMA_OFFSET = (-1.0, 1.0)
_D_OFFSET = (0.20, 0.52)
_GAMMA_COEF = 0.8
_D_COEF = 0.12
_MIN_RETURN = 0.15  # shortest RETURN (blade lifted and carried back), fraction of the period


class Family(ABC):
    """A parametrised set of gaits. Subclasses are frozen dataclasses.

    Attributes
    ----------
    name : str
        ``type2``, ``type1`` or ``mixed``.
    period : float
        The gaits' period T [s].
    """

    name: str
    period: float

    @property
    @abstractmethod
    def names(self) -> tuple[str, ...]:
        """The parameters' names, in vector order."""

    @property
    @abstractmethod
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the parameters (units as :attr:`names` say)."""

    @abstractmethod
    def gait(self, x: np.ndarray, name: str = "synthesized", description: str = "") -> Gait:
        """The gait of parameter vector ``x``.

        Parameters
        ----------
        x : numpy.ndarray
            The parameters, in :attr:`names` order.
        name, description : str
            The gait's name and one-line description.
        """

    @abstractmethod
    def starts(self) -> list[np.ndarray]:
        """Generic starting points, used without a geometric seed (a few distinct ones)."""

    @property
    def always_down(self) -> bool:
        """Whether both blades stay down the whole cycle (the height functions apply)."""
        return False

    @abstractmethod
    def still(self, x: np.ndarray) -> np.ndarray:
        """``x`` with its motion taken out (a gait that leaves a robot at rest where it is):
        a two-blade gait held at the shape it starts from, a Type I leg that pushes
        nothing.

        Parameters
        ----------
        x : numpy.ndarray
            The parameters.
        """

    @property
    def size(self) -> int:
        return len(self.names)

    def raw_shape(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The shape (n, 4) at phases ``u`` = t / T, also where ``x`` is no valid gait (a
        reach or angle out of the gait's own ranges), so that its margins can say how far
        out it is. The default builds the gait (valid vectors only).

        Parameters
        ----------
        x : numpy.ndarray
            The parameters.
        u : numpy.ndarray
            Phases in [0, 1).
        """
        return np.asarray(self.gait(x).shape(np.asarray(u) * self.period).r)

    def clip(self, x: np.ndarray) -> np.ndarray:
        """``x`` moved inside the bounds.

        Parameters
        ----------
        x : numpy.ndarray
            The parameters.
        """
        lo, hi = self.bounds
        return np.clip(np.asarray(x, dtype=float), lo, hi)


@dataclass(frozen=True)
class Type2Family(Family):
    """Both blades down; gamma_i, d_i Fourier series of order ``order`` in the period.

    Parameters
    ----------
    order : int
        K, 1..6.
    period : float
        T [s].
    """

    order: int = 1
    period: float = 1.0
    name: str = field(default="type2", init=False)

    def __post_init__(self) -> None:
        if isinstance(self.order, bool) or not isinstance(self.order, int) \
                or not 1 <= self.order <= MAX_ORDER:
            raise ParameterError("order", self.order, f"a whole number 1..{MAX_ORDER}")
        finite("period", self.period, low=0.05, high=60.0)

    @property
    def always_down(self) -> bool:
        return True

    @property
    def names(self):
        out = []
        for var in ("gamma1", "d1", "gamma2", "d2"):
            out.append(var + ".offset")
            out += [f"{var}.cos{k}" for k in range(1, self.order + 1)]
            out += [f"{var}.sin{k}" for k in range(1, self.order + 1)]
        return tuple(out)

    @property
    def bounds(self):
        K = self.order
        lo, hi = [], []
        for off, coef in ((_GAMMA_OFFSET, _GAMMA_COEF), (_D_OFFSET, _D_COEF)) * 2:
            lo += [off[0]] + [-coef] * 2 * K
            hi += [off[1]] + [coef] * 2 * K
        return np.array(lo), np.array(hi)

    def series(self, x: np.ndarray) -> list[FourierSeries]:
        """gamma1, d1, gamma2, d2 as Fourier series.

        Parameters
        ----------
        x : numpy.ndarray
            The parameters.
        """
        K = self.order
        x = np.asarray(x, dtype=float).reshape(4, 2 * K + 1)
        return [FourierSeries(float(v[0]), tuple(map(float, v[1:K + 1])),
                              tuple(map(float, v[K + 1:]))) for v in x]

    def vector(self, series: list[FourierSeries]) -> np.ndarray:
        """The parameters of gamma1, d1, gamma2, d2 given as series (of order <= K).

        Parameters
        ----------
        series : list of 4 FourierSeries
            gamma1, d1, gamma2, d2.
        """
        K = self.order
        out = np.zeros((4, 2 * K + 1))
        for row, s in zip(out, series, strict=True):
            n = min(K, s.order)
            row[0] = s.offset
            row[1:1 + n] = s.cos[:n]
            row[K + 1:K + 1 + n] = s.sin[:n]
        return out.reshape(-1)

    def gait(self, x, name="synthesized", description=""):
        g1, d1, g2, d2 = self.series(x)
        T = self.period
        if self.order == 1:  # the paper's Eq. 18
            def sin(s):
                a, b = s.cos[0], s.sin[0]
                return Sinusoid(s.offset, math.hypot(a, b), T, math.atan2(a, b))
            legs = (SinusoidalLeg(sin(g1), sin(d1)), SinusoidalLeg(sin(g2), sin(d2)))
        else:
            legs = (FourierLeg(g1, d1), FourierLeg(g2, d2))
        return Gait(name, legs[0], legs[1], T, description, family="type2")

    def raw_shape(self, x, u):
        return np.stack([s.values(np.asarray(u)) for s in self.series(x)], axis=-1)

    def still(self, x):
        # held at the shape the gait starts from (its join, if it has one)
        t0 = np.zeros(1)
        return self.vector([FourierSeries(float(s.values(t0)[0])) for s in self.series(x)])

    def starts(self):
        # legs swept back, in antiphase (a forward skate) and in phase (a turn), each
        # offset from the singular configuration gamma1 = gamma2 = 0
        out = []
        for sign in (-1.0, 1.0):
            v = [FourierSeries(0.35, (0.0,), (0.2,)), FourierSeries(0.345, (-0.05,), (0.0,)),
                 FourierSeries(-0.35, (0.0,), (sign * 0.2,)),
                 FourierSeries(0.345, (-0.05,), (0.0,))]
            out.append(self.vector(v))
        return out


def _stroke(gamma: float, d_start: float, d_end: float, push: float, coast: float,
            offset: float) -> StrokeLeg:
    phases = [Phase("PUSH", push)]
    if coast > 1e-9:
        phases.append(Phase("COAST", coast))
    phases.append(Phase("RETURN", 1.0 - push - (coast if coast > 1e-9 else 0.0)))
    return StrokeLeg(gamma, tuple(phases), d_start, d_end, offset=offset % 1.0)


_STROKE_NAMES = ("gamma", "d_start", "d_end", "push", "coast")
_STROKE_LO = [-1.0, 0.27, 0.27, 0.1, 0.0]
_STROKE_HI = [1.0, 0.42, 0.42, 1.0 - _MIN_RETURN, 0.6]


@dataclass(frozen=True)
class Type1Family(Family):
    """Type I legs (PUSH, COAST, RETURN), gamma fixed per leg.

    Parameters
    ----------
    period : float
        T [s].

    Notes
    -----
    The PUSH and COAST fractions are bounded so that RETURN keeps at least 15 % of the
    cycle; a longer sum is cut back (``push + coast`` is scaled to 0.85) when the gait is
    built, which the optimiser sees as a flat direction and avoids.
    """

    period: float = 1.0
    name: str = field(default="type1", init=False)

    def __post_init__(self) -> None:
        finite("period", self.period, low=0.05, high=60.0)

    @property
    def names(self):
        return (tuple(f"left.{n}" for n in _STROKE_NAMES)
                + tuple(f"right.{n}" for n in _STROKE_NAMES) + ("right.offset",))

    @property
    def bounds(self):
        return (np.array(_STROKE_LO * 2 + [0.0]), np.array(_STROKE_HI * 2 + [1.0]))

    def gait(self, x, name="synthesized", description=""):
        x = np.asarray(x, dtype=float)
        legs = []
        for i, off in ((0, 0.0), (5, float(x[10]))):
            g, ds, de, push, coast = (float(v) for v in x[i:i + 5])
            scale = min(1.0, (1.0 - _MIN_RETURN) / (push + coast))
            legs.append(_stroke(g, ds, de, push * scale, coast * scale, off))
        return Gait(name, legs[0], legs[1], self.period, description, family="type1")

    def still(self, x):
        x = np.array(x, dtype=float)
        x[2], x[7] = x[1], x[6]  # d_end = d_start: PUSH pushes nothing
        return x

    def starts(self):
        # the paper's GAIT 2 and GAIT 1 (legs swept back, half a cycle apart)
        return [np.array([0.4, 0.27, 0.42, 0.5, 0.0, -0.4, 0.27, 0.42, 0.5, 0.0, 0.5]),
                np.array([0.4, 0.27, 0.42, 0.25, 0.5, -0.4, 0.27, 0.42, 0.25, 0.5, 0.5])]


@dataclass(frozen=True)
class MixedFamily(Family):
    """A sinusoidal left leg (K = 1, blade always down) with a Type I right leg.

    Parameters
    ----------
    period : float
        T [s].
    """

    period: float = 1.0
    name: str = field(default="mixed", init=False)

    def __post_init__(self) -> None:
        finite("period", self.period, low=0.05, high=60.0)

    @property
    def names(self):
        return ("gamma1.offset", "gamma1.cos1", "gamma1.sin1", "d1.offset", "d1.cos1",
                "d1.sin1") + tuple(f"right.{n}" for n in _STROKE_NAMES) + ("right.offset",)

    @property
    def bounds(self):
        lo = [_GAMMA_OFFSET[0], -_GAMMA_COEF, -_GAMMA_COEF, _D_OFFSET[0], -_D_COEF, -_D_COEF]
        hi = [_GAMMA_OFFSET[1], _GAMMA_COEF, _GAMMA_COEF, _D_OFFSET[1], _D_COEF, _D_COEF]
        return np.array(lo + _STROKE_LO + [0.0]), np.array(hi + _STROKE_HI + [1.0])

    def gait(self, x, name="synthesized", description=""):
        x = np.asarray(x, dtype=float)
        T = self.period

        def sin(o, a, b):
            return Sinusoid(float(o), math.hypot(a, b), T, math.atan2(a, b))
        left = SinusoidalLeg(sin(*x[0:3]), sin(*x[3:6]))
        g, ds, de, push, coast = (float(v) for v in x[6:11])
        scale = min(1.0, (1.0 - _MIN_RETURN) / (push + coast))
        right = _stroke(g, ds, de, push * scale, coast * scale, float(x[11]))
        return Gait(name, left, right, T, description, family="mixed")

    def still(self, x):
        x = np.array(x, dtype=float)
        x[[1, 2, 4, 5]] = 0.0
        x[8] = x[7]
        return x

    def starts(self):
        # the built-in skate-and-stride
        a = 0.25
        return [np.array([0.35, 0.0, a, 0.345, -0.075, 0.0, -0.4, 0.27, 0.42, 0.5, 0.0, 0.0])]


def family(name: str, *, order: int = 1, period: float = 1.0) -> Family:
    """The family called ``name`` (``type2``, ``type1`` or ``mixed``).

    Parameters
    ----------
    name : str
        The family.
    order : int, optional
        Fourier order K of a ``type2`` family (1..6); must be 1 for the others.
    period : float, optional
        The gaits' period T [s], 0.05..60.
    """
    if name == "type2":
        return Type2Family(order=order, period=period)
    if order != 1:
        raise ParameterError("order", order, "1 for the type1 and mixed families (only "
                             "type2 gaits are Fourier series)")
    if name == "type1":
        return Type1Family(period=period)
    if name == "mixed":
        return MixedFamily(period=period)
    raise ParameterError("family", name, f"one of {', '.join(FAMILIES)}")
