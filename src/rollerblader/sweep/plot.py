"""Looking at a sweep: a column of its rows over one or two of its varied parameters.

Two parameters of a ``[grid]`` sweep give a heat map (one cell per grid point, as the
geometric-locomotion tools show displacement over a gait's parameters); those of a
``[sample]`` sweep give coloured points; one parameter gives a line. Failed runs are drawn
distinctly: hatched cells on a heat map, black crosses among points, red crosses along the
bottom of a line plot. Cells whose value is null (``settled_dx`` of a run that never
settled, say) are grey.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._validation import ParameterError, RollerbladerError
from . import params
from .run import FIGURES, RESULT_COLUMNS
from .store import read_description, read_sweep

GID_FAILED = "failed-runs"  # gid of the artists that mark failed runs
_MAX_LEGEND_LINES = 8  # more lines than this get a colour bar instead of a legend


def _edges(values: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres (midpoints; half a spacing beyond the ends)."""
    if len(values) == 1:
        half = 0.5 * max(abs(values[0]) * 0.1, 1e-3)
        return np.array([values[0] - half, values[0] + half])
    mid = 0.5 * (values[1:] + values[:-1])
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def _label(path: str, unit: str) -> str:
    return f"{path} [{unit}]" if unit else path


def plot_sweep(folder: str | Path, out: str | Path, *, x: str | None = None,
               y: str | None = None, color: str = "dx_per_cycle",
               at: dict[str, float] | None = None, line: bool = False,
               size: tuple[int, int] = (800, 600)):
    """Plot ``color`` over the sweep's parameters ``x`` (and ``y``) and save the figure.

    Parameters
    ----------
    folder : str or Path
        A sweep's output folder.
    out : str or Path
        The figure file (``.png``, ``.svg`` or ``.pdf``), written atomically.
    x, y : str, optional
        Varied parameters on the horizontal and vertical axes; default the first and
        the next varied one not held by ``at`` (a line plot when there is none).
    color : str
        The column shown (one of :data:`~rollerblader.sweep.run.FIGURES`; units as
        in docs/sweeps.md).
    at : dict, optional
        ``{path: value}``: hold the grid's other varied parameters at the grid value
        nearest ``value``; required for every grid parameter not plotted.
    line : bool
        A line plot over ``x`` even for two parameters (one line per ``y`` value).
    size : (int, int)
        Image size [pixels] (at 100 dots per inch).

    Returns
    -------
    matplotlib.figure.Figure
        The figure saved to ``out`` (failed runs' artists have the gid
        :data:`GID_FAILED`).

    Raises
    ------
    RollerbladerError
        For an unknown parameter or column, a missing ``at`` value, or a folder that
        holds no finished runs (nothing is written).
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Rectangle

    from ..analysis.plots import FIGURE_FORMATS, save_figure

    if Path(out).suffix.lower() not in FIGURE_FORMATS:
        raise ParameterError("--out", str(out), "a .png, .svg or .pdf path")
    desc = read_description(folder)
    paths = [a["path"] for a in desc["axes"]]
    grid = {a["path"]: a.get("values") for a in desc["axes"]}
    at = dict(at or {})
    x = x or paths[0]
    if y is None and not line:
        y = next((p for p in paths if p != x and p not in at), None)
    for flag, p in (("--x", x), ("--y", y)):
        if p is not None and p not in paths:
            raise ParameterError(flag, p, f"one of the varied parameters {paths}")
    if y == x:
        raise ParameterError("--y", y, "a parameter other than --x")
    if color not in FIGURES:
        raise ParameterError("--color", color, f"one of {FIGURES}")
    for p in at:
        if p not in paths or p in (x, y):
            raise ParameterError("--at", p, "a varied parameter that is not plotted "
                                 f"(one of {[q for q in paths if q not in (x, y)]})")
    df = read_sweep(folder)
    if desc["kind"] == "grid":
        for p in paths:
            if p in (x, y):
                continue
            if p not in at:
                raise ParameterError("--at", f"nothing for {p}",
                                     f"PATH=VALUE for every grid parameter not plotted "
                                     f"(values of {p}: {grid[p]})")
            vals = np.asarray(grid[p])
            nearest = float(vals[np.argmin(np.abs(vals - at[p]))])
            at[p] = nearest
            df = df[df[p] == nearest]
    if df.empty:
        raise RollerbladerError(f"{str(folder)!r}: no finished runs to plot there")
    unit_of = {**{p: params.unit_of(p, desc["gait"], desc["robot"]) for p in paths},
               **RESULT_COLUMNS}
    failed = (df["status"] != "ok").to_numpy()
    w, h = size
    fig = Figure(figsize=(w / 100, h / 100), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    clabel = _label(color, unit_of[color])
    held = ", ".join(f"{p} = {v:.4g}" for p, v in at.items())
    gait_name = desc["gait"].get("name", "gait")
    ax.set_title(f"{gait_name}: {color}" + (f" ({held})" if held else ""), fontsize=10)
    ax.set_xlabel(_label(x, unit_of[x]))
    handles = []
    if y is None or line:
        groups = [(None, df)] if y is None else list(df.groupby(y, sort=True))
        many = len(groups) > _MAX_LEGEND_LINES
        cmap = _cmap()
        norm = None
        if y is not None:
            norm = Normalize(min(v for v, _ in groups), max(v for v, _ in groups))
        for value, sub in groups:
            sub = sub.sort_values(x)
            ok = sub[sub["status"] == "ok"]
            label = None if value is None or many else f"{y} = {value:.4g}"
            colour = "C0" if value is None else cmap(norm(value) if norm.vmax > norm.vmin
                                                      else 0.5)
            ax.plot(ok[x], ok[color], "o-", ms=3, label=label, color=colour)
        ax.set_ylabel(clabel)
        if failed.any():
            fx = df[x].to_numpy()[failed]
            ax.plot(fx, np.full(len(fx), 0.02), "x", color="red", ms=7, mew=1.5,
                    transform=ax.get_xaxis_transform(), gid=GID_FAILED, label="failed")
        if many:
            cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax)
            cb.set_label(_label(y, unit_of[y]))
        if (y is not None and not many) or failed.any():
            ax.legend(fontsize=8)
    elif desc["kind"] == "grid":
        xs, ys = np.asarray(sorted(grid[x])), np.asarray(sorted(grid[y]))
        Z = np.full((len(ys), len(xs)), np.nan)
        ix = np.searchsorted(xs, df[x].to_numpy())
        iy = np.searchsorted(ys, df[y].to_numpy())
        vals = df[color].to_numpy(dtype=float, na_value=np.nan)
        Z[iy, ix] = vals
        ex, ey = _edges(xs), _edges(ys)
        cmap = _cmap()
        mesh = ax.pcolormesh(ex, ey, np.ma.masked_invalid(Z), cmap=cmap, shading="flat")
        cb = fig.colorbar(mesh, ax=ax)
        cb.set_label(clabel)
        for i, j in zip(iy[failed], ix[failed], strict=True):
            ax.add_patch(Rectangle((ex[j], ey[i]), ex[j + 1] - ex[j], ey[i + 1] - ey[i],
                                   facecolor="white", edgecolor="black", hatch="xxx",
                                   lw=0.5, gid=GID_FAILED))
        missing = np.isnan(Z)
        missing[iy[failed], ix[failed]] = False
        if failed.any():
            handles.append(Patch(facecolor="white", edgecolor="black", hatch="xxx",
                                 label="failed"))
        if missing.any():
            handles.append(Patch(facecolor=cmap.get_bad(), label="no value / not run"))
        ax.set_xlim(ex[0], ex[-1])
        ax.set_ylim(ey[0], ey[-1])
        ax.set_ylabel(_label(y, unit_of[y]))
    else:
        ok = ~failed
        vals = df[color].to_numpy(dtype=float, na_value=np.nan)
        sc = ax.scatter(df[x].to_numpy()[ok], df[y].to_numpy()[ok], c=vals[ok], s=18,
                        cmap=_cmap(), plotnonfinite=True)
        cb = fig.colorbar(sc, ax=ax)
        cb.set_label(clabel)
        if failed.any():
            ax.scatter(df[x].to_numpy()[failed], df[y].to_numpy()[failed], marker="x",
                       color="black", s=30, gid=GID_FAILED)
            handles.append(ax.collections[-1])
            handles[-1].set_label("failed")
        ax.set_ylabel(_label(y, unit_of[y]))
    if handles:
        ax.legend(handles=handles, fontsize=8, loc="upper right", framealpha=0.8)
    save_figure(fig, out, dpi=100, what="--out")
    return fig


def _cmap():
    import matplotlib

    return matplotlib.colormaps["viridis"].with_extremes(bad="0.8")
