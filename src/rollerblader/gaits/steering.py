"""Steering paths of the blades: delta1(t), delta2(t) (docs/steering.md).

A gait may carry a :class:`Steering`: one :class:`BladeSteering` per blade, each a sinusoid
at a whole multiple of the gait's frequency,

    delta(t) = offset + amplitude sin(2 pi harmonic t / T + phase),

delta > 0 turning the blade counter-clockwise seen from above (docs/steering.md,
Convention). In a gait file::

    [steering.left]
    offset = 1.5707963
    amplitude = 0.0
    [steering.right]
    offset = -1.5707963

A blade with no table is not steered (delta = 0). The angle stays within
``|delta| <= DELTA_MAX`` = pi/2: a blade turned by delta and one turned by delta +- pi lie
on the same axle line and impose the same constraint (one rolls backwards), so this range
reaches every rolling direction once; it is also the travel of the prototype's servos
(about 180 degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validation import ParameterError, check_keys, finite

DELTA_MAX = math.pi / 2 + 1e-12  # [rad]; the slack lets pi/2 typed to 16 digits pass


@dataclass(frozen=True)
class BladeSteering:
    """One blade's steering angle over the cycle.

    Parameters
    ----------
    offset : float
        Mean angle [rad].
    amplitude : float
        Amplitude of the sinusoid [rad].
    phase : float
        Its phase at t = 0 [rad].
    harmonic : int
        Multiple of the gait's frequency, >= 1.
    """

    offset: float = 0.0
    amplitude: float = 0.0
    phase: float = 0.0
    harmonic: int = 1

    def check(self, where: str) -> None:
        """Raise :class:`~rollerblader._validation.ParameterError` for a value out of range.

        Parameters
        ----------
        where : str
            The blade's name in messages (``gait.steering.left``).
        """
        lim = "|offset| + |amplitude| <= pi/2 (a blade turned by pi more lies on the " \
              "same axle line)"
        off = finite(f"{where}.offset", self.offset, low=-DELTA_MAX, high=DELTA_MAX)
        amp = finite(f"{where}.amplitude", self.amplitude, low=0.0)
        if abs(off) + amp > DELTA_MAX:
            raise ParameterError(f"{where}.amplitude", self.amplitude,
                                 f"at most {DELTA_MAX - abs(off):.6g} here: {lim}")
        finite(f"{where}.phase", self.phase)
        h = self.harmonic
        if isinstance(h, bool) or not isinstance(h, (int, np.integer)) or h < 1 or h > 64:
            raise ParameterError(f"{where}.harmonic", h, "a whole number from 1 to 64")

    def evaluate(self, t, period: float):
        """(delta, delta', delta'') at ``t`` [rad, rad/s, rad/s^2].

        Parameters
        ----------
        t : float or numpy.ndarray
            Time [s].
        period : float
            The gait's cycle period T [s].
        """
        w = 2.0 * math.pi * self.harmonic / period
        arg = w * np.asarray(t, float) + self.phase
        s, c = np.sin(arg), np.cos(arg)
        a = self.amplitude
        return self.offset + a * s, a * w * c, -a * w * w * s

    def peak_rate(self, period: float) -> float:
        """The largest |delta'| [rad/s].

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """
        return abs(self.amplitude) * 2.0 * math.pi * self.harmonic / period

    def mirrored(self) -> BladeSteering:
        """The mirror image (y -> -y): the angle changes sign."""
        # -(c + a sin(x)) = -c + a sin(x + pi)
        return BladeSteering(-self.offset + 0.0, self.amplitude,
                             self.phase + math.pi if self.amplitude else self.phase,
                             self.harmonic)

    @property
    def zero(self) -> bool:
        """Whether the blade is never steered."""
        return self.offset == 0.0 and self.amplitude == 0.0

    def to_dict(self) -> dict:
        """The blade's table in a gait file."""
        return {"offset": self.offset, "amplitude": self.amplitude, "phase": self.phase,
                "harmonic": int(self.harmonic)}

    @classmethod
    def from_dict(cls, table, where: str) -> BladeSteering:
        """Read a ``[steering.left]`` or ``[steering.right]`` table.

        Parameters
        ----------
        table : dict
            ``offset``, ``amplitude``, ``phase`` [rad] and ``harmonic`` (all optional).
        where : str
            The table's name in messages.
        """
        if not isinstance(table, dict):
            raise ParameterError(where, table, "a table with offset, amplitude, phase, "
                                 "harmonic")
        check_keys(where, table, {"offset", "amplitude", "phase", "harmonic"})
        out = cls(**table)
        out.check(where)
        return out


@dataclass(frozen=True)
class Steering:
    """The steering paths of both blades.

    Parameters
    ----------
    left, right : BladeSteering
        Blade 1 (left leg) and blade 2 (right leg).
    """

    left: BladeSteering = field(default_factory=BladeSteering)
    right: BladeSteering = field(default_factory=BladeSteering)

    def check(self, where: str = "gait.steering") -> None:
        """Check both blades (errors name ``where.left.offset`` etc.).

        Parameters
        ----------
        where : str
            The steering's name in messages.
        """
        for name, blade in (("left", self.left), ("right", self.right)):
            if not isinstance(blade, BladeSteering):
                raise ParameterError(f"{where}.{name}", blade, "a BladeSteering")
            blade.check(f"{where}.{name}")

    def __call__(self, t, period: float):
        """(delta, delta', delta'') at ``t``, each of shape (..., 2) [rad, rad/s, rad/s^2].

        Parameters
        ----------
        t : float or numpy.ndarray
            Time [s].
        period : float
            The gait's cycle period T [s].
        """
        a = self.left.evaluate(t, period)
        b = self.right.evaluate(t, period)
        return tuple(np.stack([x, y], axis=-1) for x, y in zip(a, b, strict=True))

    def mirrored(self) -> Steering:
        """The mirror image (y -> -y): blade 1 at delta becomes blade 2 at -delta."""
        return Steering(left=self.right.mirrored(), right=self.left.mirrored())

    @property
    def zero(self) -> bool:
        """Whether neither blade is ever steered."""
        return self.left.zero and self.right.zero

    def to_dict(self) -> dict:
        """The ``[steering]`` table of a gait file (blades that are never steered are
        left out)."""
        return {name: blade.to_dict() for name, blade in (("left", self.left),
                                                          ("right", self.right))
                if not blade.zero}

    @classmethod
    def from_dict(cls, table, where: str = "steering") -> Steering:
        """Read a gait file's ``[steering]`` table.

        Parameters
        ----------
        table : dict
            Optional ``left`` and ``right`` tables (see :class:`BladeSteering`).
        where : str
            The table's name in messages.
        """
        if not isinstance(table, dict):
            raise ParameterError(where, table, "a table with [steering.left] and/or "
                                 "[steering.right]")
        check_keys(where, table, {"left", "right"})
        return cls(**{k: BladeSteering.from_dict(v, f"{where}.{k}")
                      for k, v in table.items()})
