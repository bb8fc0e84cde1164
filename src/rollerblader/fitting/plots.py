"""The fit's comparison figure: the tracked run against the simulation, before and after."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validation import RollerbladerError
from .fit import FitResult

EXP_STYLE = {"color": "tab:orange", "lw": 1.4, "label": "tracked"}
BEFORE_STYLE = {"color": "tab:gray", "lw": 1.2, "ls": "--", "label": "simulated, as given"}
AFTER_STYLE = {"color": "tab:blue", "lw": 1.6, "label": "simulated, fitted"}


def fit_figure(result: FitResult, title: str | None = None) -> Any:
    """Two rows (before and after the fit), each the path (the experiment aligned to that
    simulation, as in the fit) and the heading theta(t).

    Parameters
    ----------
    result : FitResult
        What :func:`~rollerblader.fitting.fit` returned.
    title : str, optional
        The figure's title (default: the gait and the RMS gaps).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    if result.before is None or result.after is None:
        raise RollerbladerError("fit figure: the result has no comparisons to draw")
    fig = Figure(figsize=(11.0, 8.0), layout="constrained")
    axes = fig.subplots(2, 2, gridspec_kw={"width_ratios": [1.2, 1.0]})
    rows = (("as given", result.before, BEFORE_STYLE, result.rms_before),
            ("fitted", result.after, AFTER_STYLE, result.rms_after))
    for (label, cmp, style, (rp, rh)), (ax_p, ax_h) in zip(rows, axes, strict=True):
        sim, exp = cmp.sim, cmp.aligned
        lo, hi = cmp.overlap
        sel = (exp.t >= lo - 1e-9) & (exp.t <= hi + 1e-9)
        ax_p.plot(sim.x, sim.y, **style)
        ax_p.plot(exp.x[sel], exp.y[sel], ".", ms=3, color=EXP_STYLE["color"],
                  label=EXP_STYLE["label"])
        ax_p.set_aspect("equal", adjustable="datalim")
        ax_p.set_xlabel("x [m]")
        ax_p.set_ylabel("y [m]")
        ax_p.set_title(f"path, plant {label}: RMS gap {100 * rp:.2f} cm")
        ax_p.legend(loc="best", fontsize=8)
        ax_p.grid(True, alpha=0.3)
        ax_h.plot(sim.t, np.degrees(sim.theta), **style)
        ax_h.plot(exp.t[sel], np.degrees(exp.theta[sel]), ".", ms=3,
                  color=EXP_STYLE["color"], label=EXP_STYLE["label"])
        ax_h.set_xlabel("t [s] (simulation time)")
        ax_h.set_ylabel("heading [deg]")
        ax_h.set_title(f"heading, plant {label}: RMS gap {math.degrees(rh):.2f} deg")
        ax_h.grid(True, alpha=0.3)
    fitted = ", ".join(f"{n} = {v:.3g}" for n, v in zip(result.names, result.values,
                                                          strict=True))
    fig.suptitle(title or f"fit of gait {result.gait!r}: {fitted}")
    return fig
