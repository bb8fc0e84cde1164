"""The local connection of the two-blade mode over a 2-D slice of shape space.

With both blades down, the reduced dynamics (paper Eq. 13, :class:`ReducedDynamics`) give
the body velocity as xi = -A(r) rdot + Iinv(r) p: a kinematic part, the local connection A
(3 x 4) times the shape velocity, plus a momentum term along the one direction of S_q. On a
slice (two of gamma1, d1, gamma2, d2 varied, the other two fixed) only the two columns of A
of the varied variables act; as in geometric locomotion they are drawn as three vector
fields, one per body direction (xi_x, xi_y, xi_theta), each the row of -A restricted to the
slice: the body velocity per unit shape velocity. The momentum term's coefficient Iinv(r)
(3,) is the field beside them.

Singular configurations (the axle lines coincide: gamma1 = gamma2 = 0) are found from the
conditioning of the constraints' group part (the two constraint rows' columns in xi); where
its smallest-to-largest singular value ratio is below ``singular_tol`` the fields are NaN
and the point is in the mask.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite
from ..gaits.limits import GAMMA_LIMIT, LEG_REACH
from ..model.robot import Robot

SHAPE_NAMES = ("gamma1", "d1", "gamma2", "d2")
BODY_NAMES = ("xi_x", "xi_y", "xi_theta")
# Points whose constraints' group part has a singular-value ratio below this are singular.
SINGULAR_TOL = 1e-6


def _allowed(name: str) -> tuple[float, float]:
    """The range a shape variable may take [rad or m] (open for gamma)."""
    return (-GAMMA_LIMIT, GAMMA_LIMIT) if name.startswith("gamma") else LEG_REACH


def check_shape_value(field_name: str, name: str, value) -> float:
    """``value`` as a float in the range of shape variable ``name``, or a ParameterError.

    Parameters
    ----------
    field_name : str
        The field in messages (``--at``, ``slice.d1``).
    name : str
        Shape variable: one of gamma1, d1, gamma2, d2.
    value : float
        Its value [rad for gamma, m for d].

    Returns
    -------
    float
        The value.
    """
    low, high = _allowed(name)
    is_gamma = name.startswith("gamma")
    return finite(field_name, value, low=low, high=high, low_open=is_gamma,
                  high_open=is_gamma)



# Default grid range of a varied variable [rad for a gamma, m for a d].
DEFAULT_RANGE = {"gamma": (-1.2, 1.2), "d": (0.2, 0.5)}


def slice_ranges(text: str | None, vary: tuple[str, str], field: str = "range"
                 ) -> tuple[tuple[float, float], tuple[float, float]]:
    """The grid ranges of the two varied variables from ``"ULOW:UHIGH,VLOW:VHIGH"``, or
    :data:`DEFAULT_RANGE` for each when ``text`` is None or empty.

    Parameters
    ----------
    text : str or None
        The ranges as the user wrote them [rad or m].
    vary : (str, str)
        The varied variables' names (for the defaults).
    field : str
        The name of the input in messages (``--range`` on the command line).

    Raises
    ------
    ParameterError
        When ``text`` is not two ``LOW:HIGH`` pairs of numbers.
    """
    if not text:
        return tuple(DEFAULT_RANGE["gamma" if n.startswith("gamma") else "d"]
                     for n in vary)  # type: ignore[return-value]
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        out = []
        for p in parts:
            lo, colon, hi = p.partition(":")
            if not colon:
                raise ValueError
            out.append((float(lo), float(hi)))
    except ValueError:
        raise ParameterError(field, text, "ULOW:UHIGH,VLOW:VHIGH, e.g. "
                             "-0.6:0.6,0.2:0.5") from None
    return out[0], out[1]

@dataclass(frozen=True)
class ShapeSlice:
    """A 2-D slice of shape space: two shape variables varied, the other two fixed.

    Parameters
    ----------
    vary : tuple of str
        The two varied variables (u, v), distinct, from gamma1, d1, gamma2, d2.
    fixed : tuple of (str, float)
        The other two variables and their values [rad or m].

    Attributes
    ----------
    vary : tuple of str
        As given.
    fixed : tuple of (str, float)
        As given, as floats, in the order of ``SHAPE_NAMES``.
    """

    vary: tuple[str, str]
    fixed: tuple[tuple[str, float], ...] = field(default=())

    def __post_init__(self):
        vary = tuple(self.vary)
        if len(vary) != 2 or len(set(vary)) != 2 or any(n not in SHAPE_NAMES for n in vary):
            raise ParameterError("vary", ",".join(map(str, vary)), "two different names "
                                 f"of {', '.join(SHAPE_NAMES)}")
        given = dict(self.fixed)
        rest = [n for n in SHAPE_NAMES if n not in vary]
        extra = sorted(set(given) - set(rest))
        if extra:
            raise ParameterError("at", extra[0], f"one of the fixed variables {', '.join(rest)}")
        fixed = []
        for n in rest:
            if n not in given:
                raise ParameterError(f"at.{n}", None, f"a value for {n} (the variables not "
                                     "varied must be fixed)")
            fixed.append((n, check_shape_value(f"at.{n}", n, given[n])))
        object.__setattr__(self, "vary", vary)
        object.__setattr__(self, "fixed", tuple(fixed))

    @property
    def indices(self) -> tuple[int, int]:
        """Positions of the varied variables (u, v) in the shape r."""
        return SHAPE_NAMES.index(self.vary[0]), SHAPE_NAMES.index(self.vary[1])

    def point(self, u: float, v: float) -> np.ndarray:
        """The full shape at slice coordinates (u, v).

        Parameters
        ----------
        u, v : float
            Values of the first and second varied variable [rad or m].

        Returns
        -------
        numpy.ndarray, shape (4,)
            r = (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        """
        r = np.empty(4)
        for n, val in self.fixed:
            r[SHAPE_NAMES.index(n)] = val
        i, j = self.indices
        r[i], r[j] = u, v
        return r


class _Evaluator:
    """Caches the two-blade :class:`ReducedDynamics` of one robot (kernels load lazily)."""

    def __init__(self, robot: Robot):
        from ..dynamics import ReducedDynamics

        self.dyn = ReducedDynamics(robot, "both")

    def conditioning(self, r) -> float:
        s = np.linalg.svd(self.dyn.constraints(r)[:, :3], compute_uv=False)
        return float(s[-1] / s[0])

    def connection(self, r, tol: float):
        """(A (3, 4), Iinv (3,)) at r, or None where r is singular."""
        if self.conditioning(r) < tol:
            return None
        try:
            A, B = self.dyn.connection(r)
        except RollerbladerError:
            return None
        return A, B[:, 0]


# The height function F from the connection by central differences, beside the evaluator
# it differentiates (its convention and derivation: rollerblader.geometry.height).
_FD_STEP = 1e-5  # central-difference step of the height function [rad or m]


def se2_bracket(a, b) -> np.ndarray:
    """The Lie bracket of se(2) for body twists (v_x, v_y, w).

    Parameters
    ----------
    a, b : array_like, shape (3,)
        Twists (v_x [m/s], v_y [m/s], w [rad/s]) (or any consistent units).

    Returns
    -------
    numpy.ndarray, shape (3,)
        [a, b] = (w_a J v_b - w_b J v_a, 0), J = R(pi/2).
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    return np.array([-a[2] * b[1] + b[2] * a[1], a[2] * b[0] - b[2] * a[0], 0.0])


def _height_at(ev: _Evaluator, sl: ShapeSlice, u: float, v: float, tol: float):
    """F at (u, v) by central differences, or None if any stencil point is singular."""
    i, j = sl.indices
    h = _FD_STEP
    cols = {}
    for du, dv in ((0, 0), (h, 0), (-h, 0), (0, h), (0, -h)):
        out = ev.connection(sl.point(u + du, v + dv), tol)
        if out is None:
            return None
        cols[du, dv] = out[0][:, [i, j]]
    dAv_du = (cols[h, 0][:, 1] - cols[-h, 0][:, 1]) / (2 * h)
    dAu_dv = (cols[0, h][:, 0] - cols[0, -h][:, 0]) / (2 * h)
    Au, Av = cols[0, 0][:, 0], cols[0, 0][:, 1]
    return -(dAv_du - dAu_dv) + se2_bracket(Au, Av)


def local_connection(robot: Robot, shape_slice: ShapeSlice, u: float, v: float, *,
                     singular_tol: float = SINGULAR_TOL) -> tuple[np.ndarray, np.ndarray]:
    """The connection's columns of the varied variables and the momentum coefficient.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    shape_slice : ShapeSlice
        The slice.
    u, v : float
        Slice coordinates [rad or m].
    singular_tol : float, optional
        Singular-value ratio of the constraints' group part below which the point is
        singular (dimensionless).

    Returns
    -------
    A : numpy.ndarray, shape (3, 2)
        Columns of A(r) for u and v, in xi = -A rdot + Iinv p [m/rad or 1, rad/rad or 1/m].
    Iinv : numpy.ndarray, shape (3,)
        The momentum term's coefficient (body velocity per unit of the momentum p).

    Raises
    ------
    RollerbladerError
        At a singular configuration (the axle lines coincide).
    """
    ev = _Evaluator(robot)
    r = shape_slice.point(u, v)
    out = ev.connection(r, singular_tol)
    if out is None:
        raise RollerbladerError(f"shape ({', '.join(f'{x:.6g}' for x in r)}) is singular: "
                                "both axle lines coincide, the connection is undefined there")
    i, j = shape_slice.indices
    return out[0][:, [i, j]], out[1]


@dataclass(frozen=True)
class ConnectionFields:
    """The connection, momentum coefficient and height functions over a grid of a slice.

    Arrays are indexed [..., iv, iu] (rows along v, columns along u, as ``meshgrid``).

    Parameters
    ----------
    shape_slice : ShapeSlice
        The slice.
    u, v : numpy.ndarray, shape (N,)
        Grid values of the first and second varied variable [rad or m].
    A : numpy.ndarray, shape (3, 2, N, N)
        A[k, c]: row k (xi_x, xi_y, xi_theta) of the connection, column c (u, v); NaN where
        singular. The vector field of body direction k is -A[k].
    Iinv : numpy.ndarray, shape (3, N, N)
        The momentum term's coefficient, NaN where singular.
    height : numpy.ndarray, shape (3, N, N)
        The height functions (see :func:`rollerblader.geometry.height.height_function`),
        NaN where singular or next to a singular point.
    singular : numpy.ndarray of bool, shape (N, N)
        True where the configuration is singular (fields undefined).
    conditioning : numpy.ndarray, shape (N, N)
        Singular-value ratio of the constraints' group part (0: axle lines coincide).
    """

    shape_slice: ShapeSlice
    u: np.ndarray
    v: np.ndarray
    A: np.ndarray
    Iinv: np.ndarray
    height: np.ndarray
    singular: np.ndarray
    conditioning: np.ndarray

    def to_dict(self) -> dict:
        """The fields as JSON-ready lists (NaN as None).

        Returns
        -------
        dict
            ``vary``, ``fixed``, ``u``, ``v``, ``singular``, ``conditioning`` and per body
            direction ``connection`` (the u and v components of -A), ``momentum`` and
            ``height``.
        """
        def lst(a):
            a = np.asarray(a, float)
            return [[None if not np.isfinite(x) else float(x) for x in row] for row in a]

        out = {"vary": list(self.shape_slice.vary), "fixed": dict(self.shape_slice.fixed),
               "u": self.u.tolist(), "v": self.v.tolist(),
               "singular": self.singular.astype(int).tolist(),
               "conditioning": lst(self.conditioning),
               "convention": "xi = -A rdot + Iinv p; field = -A (u, v columns); height = "
                             "-(dA_v/du - dA_u/dv) + [A_u, A_v]"}
        for k, name in enumerate(BODY_NAMES):
            out[name] = {"connection_u": lst(-self.A[k, 0]), "connection_v": lst(-self.A[k, 1]),
                         "momentum": lst(self.Iinv[k]), "height": lst(self.height[k])}
        return out


def connection_fields(robot: Robot, shape_slice: ShapeSlice, u_range: tuple[float, float],
                      v_range: tuple[float, float], grid: int = 21, *,
                      singular_tol: float = SINGULAR_TOL) -> ConnectionFields:
    """Evaluate the connection, momentum coefficient and height functions on a grid.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    shape_slice : ShapeSlice
        The slice.
    u_range, v_range : tuple of float
        (low, high) of the grid along u and v [rad or m], inside the variables' ranges.
    grid : int, optional
        Points per axis, in [3, 201].
    singular_tol : float, optional
        Singular-value ratio below which a point is singular (dimensionless, in (0, 0.1]).

    Returns
    -------
    ConnectionFields
        The fields.
    """
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or not 3 <= grid <= 201:
        raise ParameterError("grid", grid, "an integer in [3, 201]")
    singular_tol = finite("singular_tol", singular_tol, low=0.0, high=0.1, low_open=True)
    axes = []
    for name, rng, what in ((shape_slice.vary[0], u_range, "range.u"),
                            (shape_slice.vary[1], v_range, "range.v")):
        if len(rng) != 2:
            raise ParameterError(what, rng, "two numbers LOW,HIGH")
        lo = check_shape_value(f"{what}.low", name, rng[0])
        hi = check_shape_value(f"{what}.high", name, rng[1])
        if not lo < hi:
            raise ParameterError(what, list(rng), "LOW < HIGH")
        axes.append(np.linspace(lo, hi, int(grid)))
    u, v = axes
    n = int(grid)
    ev = _Evaluator(robot)
    i, j = shape_slice.indices
    A = np.full((3, 2, n, n), np.nan)
    Iinv = np.full((3, n, n), np.nan)
    H = np.full((3, n, n), np.nan)
    cond = np.empty((n, n))
    for iv in range(n):
        for iu in range(n):
            r = shape_slice.point(u[iu], v[iv])
            cond[iv, iu] = ev.conditioning(r)
            out = ev.connection(r, singular_tol)
            if out is None:
                continue
            A[:, :, iv, iu] = out[0][:, [i, j]]
            Iinv[:, iv, iu] = out[1]
            h = _height_at(ev, shape_slice, u[iu], v[iv], singular_tol)
            if h is not None:
                H[:, iv, iu] = h
    singular = ~np.isfinite(A[0, 0])
    return ConnectionFields(shape_slice, u, v, A, Iinv, H, singular, cond)
