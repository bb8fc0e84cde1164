"""Figures of the geometric analysis, in the style of sysplotter's: vector fields of the
connection per body direction, height functions as colour maps with the loop drawn on them,
and the estimate against the exact simulated displacement."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .connection import BODY_NAMES, ConnectionFields

_LABELS = {"xi_x": r"$\xi_x$", "xi_y": r"$\xi_y$", "xi_theta": r"$\xi_\theta$"}


def _robust_limit(a: np.ndarray, q: float = 95.0) -> float:
    """Symmetric colour limit: the q-th percentile of |a| (a pole does not wash it out)."""
    vals = np.abs(a[np.isfinite(a)])
    return float(np.percentile(vals, q)) if vals.size else 1.0


def plot_fields(fields: ConnectionFields, path: str | Path, loops=()) -> None:
    """Write the connection's vector fields, momentum coefficient and height functions.

    Three columns (xi_x, xi_y, xi_theta); rows: the vector field -A (body velocity per unit
    shape velocity, arrows scaled per panel, clipped at the 95th percentile of their length),
    the momentum coefficient Iinv and the height function (colour, clipped likewise).
    Singular points are drawn as black crosses and left blank.

    Parameters
    ----------
    fields : ConnectionFields
        From :func:`rollerblader.geometry.connection_fields`.
    path : str or Path
        Output image (.png, .svg or .pdf).
    loops : sequence of SinusoidalLoop, optional
        Loops to draw on the height functions.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    u, v = fields.u, fields.v
    U, V = np.meshgrid(u, v)
    names = fields.shape_slice.vary
    fig, axes = plt.subplots(3, 3, figsize=(12, 11), constrained_layout=True)
    su, sv = np.where(fields.singular)
    for k, name in enumerate(BODY_NAMES):
        fu, fv = -fields.A[k, 0], -fields.A[k, 1]
        length = np.hypot(fu, fv)
        cap = _robust_limit(length)
        scale = np.where(length > cap, cap / np.where(length > 0, length, 1), 1.0)
        ax = axes[0, k]
        ax.quiver(U, V, fu * scale, fv * scale, color="tab:blue", angles="xy", pivot="mid")
        ax.set_title(f"connection field {_LABELS[name]} (-A row)")
        for row, data, title in ((1, fields.Iinv[k], "momentum coefficient"),
                                 (2, fields.height[k], "height function")):
            ax = axes[row, k]
            lim = _robust_limit(data)
            mesh = ax.pcolormesh(U, V, np.ma.masked_invalid(data), cmap="RdBu_r",
                                 vmin=-lim, vmax=lim, shading="nearest")
            fig.colorbar(mesh, ax=ax, shrink=0.8)
            ax.set_title(f"{title} {_LABELS[name]}")
            if row == 2:
                for lp in loops:
                    uv, _ = lp.at(np.linspace(0, lp.period, 200))
                    ax.plot(uv[0], uv[1], "k-", lw=1.5)
        for row in range(3):
            ax = axes[row, k]
            ax.plot(u[su], v[sv], "kx", ms=8, mew=2)
            ax.set_xlabel(names[0])
            ax.set_ylabel(names[1])
            ax.set_aspect("equal" if names[0][0] == names[1][0] else "auto")
    fixed = ", ".join(f"{n} = {x:g}" for n, x in fields.shape_slice.fixed)
    fig.suptitle(f"two-blade connection over ({names[0]}, {names[1]}), {fixed}; "
                 "x: singular (axle lines coincide)")
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_estimate(rows, path: str | Path) -> None:
    """Write the estimate against the exact displacement as the amplitude grows.

    Left: |displacement| per component (exact, height estimate, height + momentum) against
    the amplitude scale (log-log); right: the relative errors, with a slope-1 guide.

    Parameters
    ----------
    rows : list of EstimateRow
        From :func:`rollerblader.geometry.compare_with_simulation`.
    path : str or Path
        Output image (.png, .svg or .pdf).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    s = np.array([r.scale for r in rows])
    exact = np.array([r.exact for r in rows])
    hgt = np.array([r.estimate.height for r in rows])
    tot = np.array([r.estimate.total for r in rows])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    for k, (name, col) in enumerate(zip(("dx [m]", "dy [m]", "dtheta [rad]"),
                                        ("tab:blue", "tab:orange", "tab:green"), strict=True)):
        a1.loglog(s, np.abs(exact[:, k]), "o-", color=col, label=f"|{name}| exact")
        a1.loglog(s, np.abs(hgt[:, k]), "x:", color=col, label="height only")
        a1.loglog(s, np.abs(tot[:, k]), "s--", color=col, mfc="none", label="height + momentum")
    a1.set_xlabel("amplitude scale")
    a1.set_title("displacement over the first cycle from rest")
    a1.legend(fontsize=7, ncol=3)
    eh = [r.relative_error("height") for r in rows]
    et = [r.relative_error("total") for r in rows]
    a2.loglog(s, eh, "x:", label="height only")
    a2.loglog(s, et, "s--", label="height + momentum")
    a2.loglog(s, et[-1] * s / s[-1], "k-", lw=0.8, label="slope 1")
    a2.set_xlabel("amplitude scale")
    a2.set_ylabel("relative error")
    a2.legend()
    fig.savefig(path, dpi=90)
    plt.close(fig)
