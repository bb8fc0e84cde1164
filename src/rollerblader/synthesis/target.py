"""What a synthesised gait must do: a displacement per cycle, in the periodic regime or
over the first N cycles from rest.

Displacements are rigid motions of the plane (x, y, theta): (x, y) in the body frame at
the start of the cycle (x forward, y left) [m] and the change of heading [rad], as the
summary's ``periodic`` entry reports them (``docs/conventions.md``). N cycles of a motion
g compose as g^N (the pose reached by repeating g), which for a straight target is N times
it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import ParameterError, finite

# A turn of 1 rad weighs as much as LENGTH_SCALE metres in errors and sizes: about the
# distance from the platform's centre to a blade at mid reach (b + d = 0.12 + 0.345 m),
# rounded, so an error of 0.01 rad counts like one of 3 mm.
LENGTH_SCALE = 0.3
MAX_FROM_REST = 50


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rigid motion ``a`` followed by ``b`` (``b`` in the frame ``a`` ends in).

    Parameters
    ----------
    a, b : numpy.ndarray, shape (3,)
        (x [m], y [m], theta [rad]).
    """
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]])


def power(g: np.ndarray, n: int) -> np.ndarray:
    """``g`` repeated ``n`` times (``n`` >= 0).

    Parameters
    ----------
    g : numpy.ndarray, shape (3,)
        (x [m], y [m], theta [rad]).
    n : int
        How many times.
    """
    out = np.zeros(3)
    for _ in range(n):
        out = compose(out, g)
    return out


def size(g: np.ndarray) -> float:
    """Size of a displacement [m]: ``hypot(x, y, LENGTH_SCALE * theta)``.

    Parameters
    ----------
    g : numpy.ndarray, shape (..., 3)
        (x [m], y [m], theta [rad]).
    """
    g = np.asarray(g, dtype=float)
    return float(np.sqrt(g[..., 0] ** 2 + g[..., 1] ** 2 + (LENGTH_SCALE * g[..., 2]) ** 2))


@dataclass(frozen=True)
class Target:
    """A motion per cycle for a gait to achieve.

    Parameters
    ----------
    dx, dy : float
        Displacement per cycle, forward and left, in the body frame at the cycle's
        start [m].
    dtheta : float
        Change of heading per cycle [rad].
    from_rest : int, optional
        If given (1..50), the first ``from_rest`` cycles from rest must move the robot by
        the target repeated that many times; otherwise the gait's periodic regime must
        move it by the target every cycle.
    """

    dx: float
    dy: float
    dtheta: float
    from_rest: int | None = None

    def __post_init__(self) -> None:
        for name in ("dx", "dy"):
            finite(f"target.{name}", getattr(self, name), low=-2.0, high=2.0)
        finite("target.dtheta", self.dtheta, low=-math.pi, high=math.pi)
        if self.from_rest is not None:
            n = self.from_rest
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_FROM_REST:
                raise ParameterError("target.from_rest", n,
                                     f"a whole number of cycles 1..{MAX_FROM_REST}")
        if size(self.vector) < 1e-4:
            raise ParameterError("target", f"({self.dx:g}, {self.dy:g}, {self.dtheta:g})",
                                 "a displacement of at least 0.1 mm (or 0.33 mrad) per cycle;"
                                 " to stand still use the coast gait")

    @property
    def vector(self) -> np.ndarray:
        """(dx, dy, dtheta) per cycle [m, m, rad]."""
        return np.array([self.dx, self.dy, self.dtheta], dtype=float)

    @property
    def size(self) -> float:
        """:func:`size` of the per-cycle target [m]."""
        return size(self.vector)

    def mirrored(self) -> Target:
        """The mirror image (y -> -y): (dx, -dy, -dtheta)."""
        return Target(self.dx, -self.dy, -self.dtheta, self.from_rest)

    @classmethod
    def parse(cls, text: str, from_rest: int | None = None) -> Target:
        """A target from ``"DX,DY,DTHETA"`` (the CLI's ``--target``).

        Parameters
        ----------
        text : str
            Three numbers separated by commas [m, m, rad].
        from_rest : int, optional
            See the class.
        """
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) != 3:
            raise ParameterError("--target", text, "three numbers DX,DY,DTHETA [m, m, rad]")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise ParameterError("--target", text,
                                 "three numbers DX,DY,DTHETA [m, m, rad]") from None
        return cls(*values, from_rest=from_rest)

    def to_dict(self) -> dict:
        return {"dx": self.dx, "dy": self.dy, "dtheta": self.dtheta,
                "from_rest": self.from_rest}
