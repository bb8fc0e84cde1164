"""The gait interface: a prescribed shape path r(t) and a contact schedule.

A :class:`Gait` is two legs and a cycle period. Each leg (a :class:`Leg`) says how its
angle gamma and reach d move and when its blade is down. Leg families live in their own
modules (``sinusoidal``: Type II legs of the paper's Eq. 18; ``stroke``: Type I
PUSH/COAST/RETURN legs); any mixture of families makes a gait, so a leg that skates
sinusoidally can be paired with one that is lifted and returned.

Everything downstream (simulator, plots, hardware) reads a gait only through
:meth:`Gait.shape`, :meth:`Gait.contacts`, :meth:`Gait.contact_events` and the compiled
:attr:`Gait.path` / :attr:`Gait.schedule`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._validation import ParameterError, finite
from .path import ContactEvent, ContactSchedule, Segment, ShapePath, ShapeSample
from .steering import Steering


class Leg(ABC):
    """One leg's part of a gait. Subclasses are frozen dataclasses, checked (``check``)
    when a :class:`Gait` is built from them.

    To write a new leg family, implement

    1. ``gamma_segments(period)`` and ``d_segments(period)``: the pieces (see
       :class:`~rollerblader.gaits.path.Segment`) of gamma [rad] and d [m] over one
       variable period, and ``variable_periods(period)`` giving that period for each;
    2. ``switches(period)``: ``(down at t=0+, instants of contact change in (0, period])``;
    3. ``check(where, period)``: raise :class:`~rollerblader._validation.ParameterError`
       for anything out of range, naming fields as ``where + ".field"``.
    """

    @abstractmethod
    def gamma_segments(self, period: float) -> tuple[Segment, ...]:
        """The pieces of gamma [rad] over one of its periods.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """

    @abstractmethod
    def d_segments(self, period: float) -> tuple[Segment, ...]:
        """The pieces of d [m] over one of its periods.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """

    def variable_periods(self, period: float) -> tuple[float, float]:
        """Periods of (gamma, d) [s]; by default the gait's cycle period.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """
        return period, period

    @abstractmethod
    def switches(self, period: float) -> tuple[bool, tuple[float, ...]]:
        """``(down at t = 0+, instants of contact change in (0, period])`` [s].

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """

    @abstractmethod
    def check(self, where: str, period: float) -> None:
        """Raise :class:`~rollerblader._validation.ParameterError` for anything out of
        range, naming fields as ``where + ".field"``.

        Parameters
        ----------
        where : str
            The leg's name in messages (e.g. ``"gait.left"``).
        period : float
            The gait's cycle period T [s].
        """

    def to_dict(self) -> dict:
        """A TOML-ready description (inverse of the family's reader)."""
        raise NotImplementedError(type(self).__name__ + " cannot be written to TOML")


@dataclass(frozen=True)
class Gait:
    """A gait: the left leg (leg 1), the right leg (leg 2) and a cycle period.

    Parameters
    ----------
    name : str
        Short name, as listed by ``rollerblader gaits``.
    left, right : Leg
        Leg 1 (pivot at body y = +b) and leg 2 (pivot at y = -b).
    period : float
        Cycle period T [s]; used for "per cycle" figures and the contact schedule.
    description : str
        One line for listings.
    family : str
        The gait's family, for listings (``type1``, ``type2``, ``mixed``, ``file``);
        not compared.
    steering : Steering, optional
        The blades' steering paths delta1(t), delta2(t) (docs/steering.md); None (the
        default): fixed blades.
    """

    name: str
    left: Leg
    right: Leg
    period: float = 1.0
    description: str = ""
    family: str = field(default="", compare=False)
    steering: Steering | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError("gait.name", self.name, "a non-empty string")
        object.__setattr__(self, "period",
                           finite("gait.period", self.period, low=0.0, low_open=True))
        for where, leg in (("gait.left", self.left), ("gait.right", self.right)):
            if not isinstance(leg, Leg):
                raise ParameterError(where, leg, "a leg (SinusoidalLeg, StrokeLeg, ...)")
            leg.check(where, self.period)
        if self.steering is not None:
            if not isinstance(self.steering, Steering):
                raise ParameterError("gait.steering", self.steering, "a Steering or None")
            self.steering.check("gait.steering")

    # -- compiled forms ------------------------------------------------------------------
    @cached_property
    def path(self) -> ShapePath:
        """The shape path r(t) = (gamma1, d1, gamma2, d2)(t) in numeric form."""
        g1p, d1p = self.left.variable_periods(self.period)
        g2p, d2p = self.right.variable_periods(self.period)
        return ShapePath(
            periods=(g1p, d1p, g2p, d2p),
            segments=(self.left.gamma_segments(self.period), self.left.d_segments(self.period),
                      self.right.gamma_segments(self.period),
                      self.right.d_segments(self.period)))

    @cached_property
    def schedule(self) -> ContactSchedule:
        """When each blade is down."""
        down1, sw1 = self.left.switches(self.period)
        down2, sw2 = self.right.switches(self.period)
        return ContactSchedule(self.period, (down1, down2), (tuple(sw1), tuple(sw2)))

    @property
    def steers(self) -> bool:
        """Whether the gait carries a steering path (even one held at zero): it then runs
        on the steerable model (docs/steering.md)."""
        return self.steering is not None

    def steering_segments(self) -> tuple[tuple[Segment, ...], tuple[Segment, ...]]:
        """The blades' steering angles delta1(t), delta2(t) [rad] as segments of period T
        (each one sinusoid, ``delta = offset + amplitude sin(2 pi harmonic t / T +
        phase)``; zero for a gait without steering), the two shape variables the
        steerable model adds after the legs'."""
        st = self.steering if self.steering is not None else Steering()
        out = []
        for blade in (st.left, st.right):
            w = 2.0 * math.pi * blade.harmonic / self.period
            out.append((Segment(0.0, self.period, 0.0,
                                poly=(float(blade.offset), 0.0, 0.0, 0.0),
                                amplitude=float(blade.amplitude), omega=w,
                                phase=float(blade.phase)),))
        return out[0], out[1]

    @cached_property
    def peak_steering_rates(self) -> tuple[float, float]:
        """The largest |delta_i dot| [rad/s] of each blade (0 without steering)."""
        st = self.steering
        if st is None:
            return 0.0, 0.0
        return st.left.peak_rate(self.period), st.right.peak_rate(self.period)

    # -- what the rest of the package reads ------------------------------------------------
    @cached_property
    def peak_shape_rates(self) -> tuple[float, float]:
        """The largest |gamma_i dot| [rad/s] and |d_i dot| [m/s] over a cycle (sampled at
        2048 points per period)."""
        rd = np.abs(self.shape(np.linspace(0.0, self.period, 2049)).rdot)
        return float(rd[:, [0, 2]].max()), float(rd[:, [1, 3]].max())

    def shape(self, t: float | np.ndarray) -> ShapeSample:
        """r(t), r'(t), r''(t) [rad, m, per s, per s^2]; arrays of shape (..., 4).

        Parameters
        ----------
        t : float or numpy.ndarray
            Time [s].
        """
        return self.path(t)

    def contacts(self, t: float) -> tuple[bool, bool]:
        """Whether (left, right) blades are down just after time ``t`` [s].

        Parameters
        ----------
        t : float
            Time [s].
        """
        return self.schedule.state(t)

    def contact_events(self, t_start: float, t_end: float) -> list[ContactEvent]:
        """Scheduled contact changes in ``(t_start, t_end]``, in the order they act.

        Parameters
        ----------
        t_start, t_end : float
            The interval [s].
        """
        return self.schedule.events(t_start, t_end)

    @property
    def duty_factors(self) -> tuple[float, float]:
        """Fraction of the cycle each blade spends on the ground, from the schedule."""
        T = self.period
        out = []
        for blade in (0, 1):
            edges = sorted({0.0, T, *(s % T for s in self.schedule.switches[blade])})
            down = sum(b - a for a, b in zip(edges, edges[1:], strict=False)
                       if self.schedule.state(0.5 * (a + b))[blade])
            out.append(down / T)
        return out[0], out[1]

    def mirrored(self) -> Gait:
        """The mirror image (y -> -y): leg 1 at (gamma, d) becomes leg 2 at (-gamma, d)."""
        return Gait(self.name + "-mirrored", left=_mirror_leg(self.right),
                    right=_mirror_leg(self.left), period=self.period,
                    description="mirror image of " + self.name, family=self.family,
                    steering=None if self.steering is None else self.steering.mirrored())

    def to_dict(self) -> dict:
        """A TOML-ready description that :func:`~rollerblader.gaits.load_gait` reads back."""
        out = {"name": self.name, "description": self.description, "period": self.period,
               "left": self.left.to_dict(), "right": self.right.to_dict()}
        if self.steering is not None:
            out["steering"] = self.steering.to_dict()
        return out


def _mirror_leg(leg: Leg) -> Leg:
    mirror = getattr(leg, "mirrored", None)
    if mirror is None:
        raise ParameterError("gait", type(leg).__name__, "legs that define mirrored()")
    return mirror()
