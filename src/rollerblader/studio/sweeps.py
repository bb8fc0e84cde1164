"""The studio's Analyse panel: the sweeps found in the studio's folder and their plots.

A sweep's output folder (``rollerblader sweep ... --out DIR``, docs/sweeps.md) anywhere
inside the studio's folder is listed with its varied parameters and figure columns; its
plot is drawn by the sweep package's own :func:`~rollerblader.sweep.plot.plot_sweep` and
returned as PNG bytes (:func:`.plotting.render_png`). Folder names go through :meth:`Workspace.resolve_folder`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from .._validation import ParameterError, RollerbladerError
from .plotting import parse_pairs, render_png
from .workspace import Workspace

DEFAULT_COLOR = "dx_per_cycle"
DEFAULT_SIZE = (800, 600)  # pixels
SIZE_RANGE = ((200, 2400), (150, 1800))  # pixels: width, height
# plot_sweep names its arguments as the command line does; the HTTP API's names
_FIELDS = {"--x": "x", "--y": "y", "--color": "color", "--at": "at", "--out": "size"}


def _message(exc: Exception, real: Path, name: str) -> str:
    # the page knows the relative name, not the server's absolute path
    return str(exc).replace(str(real), name)


def describe_sweep(workspace: Workspace, name: str) -> dict:
    """What the page needs to plot sweep folder ``name``: its varied parameters and the
    columns it can colour by.

    Parameters
    ----------
    workspace : Workspace
        The studio's folder.
    name : str
        The sweep folder, relative to the studio's folder.

    Returns
    -------
    dict
        ``name``; ``kind`` ("grid" or "sample"); ``gait`` (the base gait's name);
        ``cycles``; ``runs`` (the runs the spec defines); ``parts`` (finished chunk
        files); ``parameters``, one ``{path, unit, values}`` (grid) or ``{path, unit,
        low, high}`` (sample) per varied parameter; ``columns``, one ``{name, unit}``
        per figure column; ``default_color``.

    Raises
    ------
    PathRefused
        If ``name`` is not a folder inside the studio's folder.
    RollerbladerError
        If the folder holds no readable sweep description.
    """
    from ..sweep import params
    from ..sweep.run import FIGURES, RESULT_COLUMNS
    from ..sweep.store import PART_GLOB, read_description

    real = workspace.resolve_folder(name)
    try:
        desc = read_description(real)
        axes = desc["axes"]
        gait, robot = desc["gait"], desc["robot"]
        parameters = []
        for a in axes:
            entry = {"path": a["path"], "unit": params.unit_of(a["path"], gait, robot)}
            if "values" in a:
                entry["values"] = [float(v) for v in a["values"]]
            else:
                entry["low"], entry["high"] = float(a["low"]), float(a["high"])
            parameters.append(entry)
        runs = (math.prod(len(p["values"]) for p in parameters) if desc["kind"] == "grid"
                else int(desc["n"]))
        out = {"name": name, "kind": desc["kind"], "gait": gait.get("name", "gait"),
               "cycles": float(desc["cycles"]), "runs": runs,
               "parts": len(list(real.glob(PART_GLOB))), "parameters": parameters,
               "columns": [{"name": c, "unit": RESULT_COLUMNS[c]} for c in FIGURES],
               "default_color": DEFAULT_COLOR}
    except RollerbladerError as exc:
        raise RollerbladerError(_message(exc, real, name)) from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise RollerbladerError(f"sweep folder {name!r}: its description is unreadable "
                                f"({type(exc).__name__}: {exc})") from None
    json.dumps(out, allow_nan=False)  # strict JSON: refuses a non-finite value here
    return out


def list_sweeps(workspace: Workspace) -> list[dict]:
    """The sweep folders inside the studio's folder, each as :func:`describe_sweep`
    gives it, or ``{name, error}`` for one whose description cannot be read.

    Parameters
    ----------
    workspace : Workspace
        The studio's folder.
    """
    out = []
    for name in workspace.list_sweeps():
        try:
            out.append(describe_sweep(workspace, name))
        except (RollerbladerError, ValueError) as exc:
            out.append({"name": name, "error": str(exc)})
    return out


@dataclass(frozen=True)
class PlotRequest:
    """A sweep plot the page asks for (the query of ``GET /api/sweep-plot``).

    Parameters
    ----------
    dir : str
        The sweep folder, relative to the studio's folder.
    x, y : str or None
        Varied parameters on the axes (None: the plot's default).
    color : str
        The figure column shown.
    at : tuple of (str, float)
        Values [the parameters' units] at which a grid's other varied parameters are held.
    line : bool
        A line plot over ``x``.
    size : (int, int)
        Image size [pixels].
    """

    dir: str
    x: str | None = None
    y: str | None = None
    color: str = DEFAULT_COLOR
    at: tuple[tuple[str, float], ...] = ()
    line: bool = False
    size: tuple[int, int] = DEFAULT_SIZE

    @classmethod
    def from_query(cls, query) -> PlotRequest:
        """The request from a query string's parameters.

        Parameters
        ----------
        query : starlette.datastructures.QueryParams
            The query (any mapping with ``get``, ``getlist`` and ``[]``): ``dir``,
            ``x``, ``y``, ``color``, ``at`` (repeated ``PATH=VALUE``), ``line`` (0 or 1),
            ``size`` (``WxH`` [pixels]).

        Returns
        -------
        PlotRequest

        Raises
        ------
        ParameterError
            Naming the field (``dir``, ``at``, ``line``, ``size``) that is malformed.
        """
        name = query.get("dir")
        if name is None:
            raise ParameterError("dir", None, "the name of a sweep folder in the studio "
                                 "folder")
        at = parse_pairs("at", query.getlist("at"), key="PATH")
        line = query.get("line", "0")
        if line not in ("0", "1", "true", "false"):
            raise ParameterError("line", line, "0 or 1")
        size = DEFAULT_SIZE
        if query.get("size"):
            text = query["size"]
            w, sep, h = text.partition("x")
            (wlo, whi), (hlo, hhi) = SIZE_RANGE
            if not (sep and w.isdigit() and h.isdigit() and wlo <= int(w) <= whi
                    and hlo <= int(h) <= hhi):
                raise ParameterError("size", text, f"WxH pixels with W in {wlo}..{whi} "
                                     f"and H in {hlo}..{hhi}")
            size = (int(w), int(h))
        return cls(dir=name, x=query.get("x") or None, y=query.get("y") or None,
                   color=query.get("color") or DEFAULT_COLOR, at=at,
                   line=line in ("1", "true"), size=size)


def sweep_plot_png(workspace: Workspace, req: PlotRequest) -> bytes:
    """The PNG of a sweep's plot (:func:`rollerblader.sweep.plot.plot_sweep`), as bytes.

    Drawn into a temporary folder outside the studio's folder (nothing is written in
    it). Slow (tens of milliseconds to a second): call it in a worker thread.

    Parameters
    ----------
    workspace : Workspace
        The studio's folder.
    req : PlotRequest
        What to plot.

    Returns
    -------
    bytes
        The PNG file's bytes.

    Raises
    ------
    PathRefused
        If ``req.dir`` is not a folder inside the studio's folder.
    ParameterError
        For an unknown parameter or column, named as the query names it (``x``, ``y``,
        ``color``, ``at``).
    RollerbladerError
        If the folder holds no sweep or no finished run (the API names ``dir``).
    """
    from ..sweep.plot import plot_sweep

    real = workspace.resolve_folder(req.dir)
    describe_sweep(workspace, req.dir)  # a missing or unreadable description: one message
    try:
        return render_png(lambda out: plot_sweep(real, out, x=req.x, y=req.y,
                                                 color=req.color, at=dict(req.at),
                                                 line=req.line, size=req.size))
    except ParameterError as exc:
        allowed = exc.allowed
        for flag, name in _FIELDS.items():
            allowed = allowed.replace(flag, name)
        raise ParameterError(_FIELDS.get(exc.field, exc.field), exc.value, allowed) from None
    except RollerbladerError as exc:
        raise RollerbladerError(_message(exc, real, req.dir)) from None
