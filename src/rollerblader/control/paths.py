"""Reference paths for a controller to follow: a polyline through waypoints, or a circle.

Both answer the same questions about a pose: the closest point, the path's heading there,
the signed cross-track error (positive: the robot is to the left of the path) and the
point a given arc length further on (the lookahead point).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite, read_text


@dataclass(frozen=True)
class PathPoint:
    """Where a pose projects onto a path.

    Attributes
    ----------
    s : float
        Arc length of the closest point from the path's start [m].
    point : numpy.ndarray
        The closest point (x, y) [m].
    heading : float
        The path's direction there [rad].
    cross_track : float
        Signed distance of the pose from the path, positive to the left of it [m].
    """

    s: float
    point: np.ndarray
    heading: float
    cross_track: float


class ReferencePath:
    """A path in the plane (abstract: :class:`Polyline`, :class:`Circle`)."""

    closed: bool = False

    @property
    def length(self) -> float:
        """Arc length [m] (a closed path's circumference)."""
        raise NotImplementedError

    def project(self, x: float, y: float) -> PathPoint:
        """The closest point of the path to (x, y) [m].

        Parameters
        ----------
        x, y : float
            The position [m].
        """
        raise NotImplementedError

    def at(self, s: float) -> tuple[np.ndarray, float]:
        """The point and heading at arc length ``s`` [m] (clamped to the ends of an open
        path, wrapped on a closed one).

        Parameters
        ----------
        s : float
            Arc length [m].
        """
        raise NotImplementedError

    def sample(self, n: int = 400) -> np.ndarray:
        """``n`` points along the path, shape (n, 2) [m].

        Parameters
        ----------
        n : int, optional
            How many.
        """
        return np.array([self.at(s)[0] for s in np.linspace(0.0, self.length, n)])


@dataclass(frozen=True, eq=False)
class Polyline(ReferencePath):
    """Straight pieces through waypoints.

    Parameters
    ----------
    points : numpy.ndarray, shape (n, 2)
        The waypoints (x, y) [m], n >= 2, consecutive ones distinct.
    """

    points: np.ndarray

    def __post_init__(self) -> None:
        p = np.asarray(self.points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
            raise ParameterError("path", f"{len(p)} point(s)", "at least two waypoints x,y")
        if not np.isfinite(p).all():
            raise ParameterError("path", "a waypoint that is not a finite number",
                                 "finite x, y [m]")
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        if (seg < 1e-9).any():
            k = int(np.argmax(seg < 1e-9))
            raise ParameterError(f"path[{k + 1}]", tuple(p[k + 1]),
                                 "a waypoint different from the one before it")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "_cum", np.concatenate([[0.0], np.cumsum(seg)]))

    @property
    def length(self):
        return float(self._cum[-1])

    def project(self, x, y):
        p = self.points
        q = np.array([x, y], dtype=float)
        a, b = p[:-1], p[1:]
        ab = b - a
        u = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        close = a + u[:, None] * ab
        d = np.linalg.norm(close - q, axis=1)
        k = int(np.argmin(d))
        heading = math.atan2(ab[k, 1], ab[k, 0])
        rel = q - close[k]
        side = -math.sin(heading) * rel[0] + math.cos(heading) * rel[1]
        return PathPoint(float(self._cum[k] + u[k] * np.linalg.norm(ab[k])), close[k],
                         heading, float(math.copysign(d[k], side) if d[k] > 0 else 0.0))

    def at(self, s):
        s = min(max(s, 0.0), self.length)
        k = int(np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0,
                        len(self.points) - 2))
        a, b = self.points[k], self.points[k + 1]
        u = (s - self._cum[k]) / (self._cum[k + 1] - self._cum[k])
        return a + u * (b - a), math.atan2(b[1] - a[1], b[0] - a[0])

    @classmethod
    def from_csv(cls, path: str) -> Polyline:
        """Waypoints from a CSV file with a header ``x,y`` (more columns are ignored).

        Parameters
        ----------
        path : str
            The file.
        """
        text = read_text(path, "path", "CSV text with a header line x,y")
        rows = list(csv.reader(io.StringIO(text)))
        if not rows or [c.strip() for c in rows[0][:2]] != ["x", "y"]:
            raise RollerbladerError(f"path file {path!r}: the first line must be the header "
                                    f"x,y (got {','.join(rows[0]) if rows else 'nothing'})")
        pts = []
        for i, row in enumerate(rows[1:], start=2):
            if not row or not "".join(row).strip():
                continue
            try:
                pts.append((float(row[0]), float(row[1])))
            except (ValueError, IndexError):
                raise RollerbladerError(f"path file {path!r}, line {i}: expected two "
                                        f"numbers x,y [m], got {','.join(row)!r}") from None
        return cls(np.array(pts))


@dataclass(frozen=True, eq=False)
class Circle(ReferencePath):
    """A circle of radius ``radius`` through the origin, tangent to the x axis there,
    run counter-clockwise (its centre at (0, radius)); a negative radius runs clockwise.

    Parameters
    ----------
    radius : float
        Signed radius [m], 0.2 <= |radius| <= 100.
    """

    radius: float
    closed = True

    def __post_init__(self) -> None:
        r = finite("--circle", self.radius)
        if not 0.2 <= abs(r) <= 100.0:
            raise ParameterError("--circle", r, "a radius with 0.2 <= |R| <= 100 m")

    @property
    def length(self):
        return 2 * math.pi * abs(self.radius)

    def project(self, x, y):
        r = self.radius
        c = np.array([0.0, r])
        rel = np.array([x, y]) - c
        dist = float(np.hypot(*rel))
        phi = math.atan2(rel[1], rel[0]) if dist > 0 else -math.pi / 2 * math.copysign(1, r)
        point = c + abs(r) * np.array([math.cos(phi), math.sin(phi)])
        sign = 1.0 if r > 0 else -1.0
        heading = phi + sign * math.pi / 2
        # to the left of a counter-clockwise circle is inside it
        cross = sign * (abs(r) - dist)
        s0 = (phi + sign * math.pi / 2) * sign  # phi = -pi/2 (r > 0) at the origin: s = 0
        s = (s0 % (2 * math.pi)) * abs(r)
        return PathPoint(s, point, heading, cross)

    def at(self, s):
        r = self.radius
        sign = 1.0 if r > 0 else -1.0
        phi = -sign * math.pi / 2 + sign * s / abs(r)
        point = np.array([0.0, r]) + abs(r) * np.array([math.cos(phi), math.sin(phi)])
        return point, phi + sign * math.pi / 2
