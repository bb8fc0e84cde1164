"""The studio's Analyse panel: the two-blade connection fields over a slice of shape space.

``GET /api/connection-plot?vary=U,V&at=NAME=VALUE,NAME=VALUE&grid=N`` (and ``range``)
is the figure ``rollerblader connection --out`` draws (docs/geometry.md): the geometry
package's :func:`~rollerblader.geometry.connection_fields` evaluated on the grid and drawn
by its own :func:`~rollerblader.geometry.plots.plot_fields`, returned as PNG bytes. The
grid is limited to ``GRID_RANGE`` points per axis so that one request stays short (about
two seconds at 41 x 41 on this machine).
"""

from __future__ import annotations

from dataclasses import dataclass

from .._validation import ParameterError
from ..geometry.connection import DEFAULT_RANGE, ShapeSlice, slice_ranges  # noqa: F401
from ..model.robot import Robot
from .plotting import parse_pairs, render_png

GRID_RANGE = (5, 41)  # points per axis
DEFAULT_GRID = 21
# the default grid ranges of ``rollerblader connection`` [rad for a gamma, m for a d]
QUERY_FIELDS = ("vary", "at", "grid", "range")


def query_field(exc: ParameterError) -> str:
    """The query field an error of the geometry API is about (``at.d1`` -> ``at``,
    ``range.u.low`` -> ``range``).

    Parameters
    ----------
    exc : ParameterError
        An error raised while reading or evaluating a :class:`ConnectionRequest`.

    Returns
    -------
    str
        One of ``vary``, ``at``, ``grid``, ``range``, or the error's own field.
    """
    top = exc.field.split(".", 1)[0]
    return top if top in QUERY_FIELDS else exc.field


@dataclass(frozen=True)
class ConnectionRequest:
    """The connection fields the page asks for (the query of ``GET /api/connection-plot``).

    Parameters
    ----------
    shape_slice : rollerblader.geometry.ShapeSlice
        The two varied shape variables and the values of the two fixed ones [rad or m].
    u_range, v_range : tuple of float
        (low, high) of the grid along the first and second varied variable [rad or m].
    grid : int
        Points per axis, in ``GRID_RANGE``.
    """

    shape_slice: ShapeSlice
    u_range: tuple[float, float]
    v_range: tuple[float, float]
    grid: int = DEFAULT_GRID

    @classmethod
    def from_query(cls, query) -> ConnectionRequest:
        """The request from a query string's parameters.

        Parameters
        ----------
        query : starlette.datastructures.QueryParams
            The query (any mapping with ``get`` and ``getlist``): ``vary`` (``U,V``, two
            of gamma1, d1, gamma2, d2), ``at`` (``NAME=VALUE,NAME=VALUE`` [rad or m] for
            the two others; may be repeated), ``grid`` (points per axis, default 21),
            ``range`` (``ULOW:UHIGH,VLOW:VHIGH`` [rad or m]; default -1.2:1.2 for a
            gamma, 0.2:0.5 for a d, as ``rollerblader connection``).

        Returns
        -------
        ConnectionRequest

        Raises
        ------
        ParameterError
            For a malformed or out-of-range field; :func:`query_field` gives the query
            field it is about (``vary``, ``at``, ``grid``, ``range``).
        """
        vary = query.get("vary")
        if not vary:
            raise ParameterError("vary", None, "two different names of gamma1, d1, gamma2, "
                                 "d2, e.g. gamma1,gamma2")
        items = [p for text in query.getlist("at") for p in text.split(",") if p.strip()]
        sl = ShapeSlice(tuple(n.strip() for n in vary.split(",")), parse_pairs("at", items))
        text = query.get("grid") or str(DEFAULT_GRID)
        lo, hi = GRID_RANGE
        if not (text.isdigit() and lo <= int(text) <= hi):
            raise ParameterError("grid", text, f"an integer in {lo}..{hi} (points per axis)")
        rng = query.get("range")
        ur, vr = slice_ranges(rng, sl.vary)
        return cls(shape_slice=sl, u_range=ur, v_range=vr, grid=int(text))


def connection_plot_png(robot: Robot, req: ConnectionRequest) -> bytes:
    """The PNG of the connection fields' figure (``rollerblader connection --out``).

    The fields are evaluated by :func:`rollerblader.geometry.connection_fields` and drawn
    by :func:`rollerblader.geometry.plots.plot_fields` (vector fields -A, momentum
    coefficient and height function per body direction; singular points crossed).
    Slow (about 1 s at 9 x 9, 2 s at 41 x 41, most of it drawing): call it in a
    worker thread.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    req : ConnectionRequest
        The slice, ranges and grid.

    Returns
    -------
    bytes
        The PNG file's bytes.

    Raises
    ------
    ParameterError
        For a range outside the varied variables' allowed ranges (field ``range.u...``).
    """
    from ..geometry import connection_fields
    from ..geometry.plots import plot_fields

    fields = connection_fields(robot, req.shape_slice, req.u_range, req.v_range, req.grid)
    return render_png(lambda out: plot_fields(fields, out))
