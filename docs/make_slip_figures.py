"""Draw docs/figures/slip-vs-mu.png: what a finite friction coefficient does to Type II
gaits (docs/slip.md). Run: python docs/make_slip_figures.py [--quick]

(a) the `symmetric` gait's displacement per cycle against mu, with caster friction
    (1 N s/m) and without any loss;
(b) its surge undulation (half the peak-to-peak forward speed xi_x over the last cycle),
    and the sideways undulation (half the peak-to-peak of xi_y) of `gait2`, whose path
    does undulate (the symmetric gait's cannot: it is mirror symmetric, y = theta = 0).

Each point is an 8-cycle run from rest; the last cycle is measured (settled: the last two
cycles agree to 1e-2 or better with caster friction). The numbers are printed too.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rollerblader import Robot, get_gait
from rollerblader._io import atomic_output
from rollerblader.simulation import simulate

OUT = Path(__file__).parent / "figures" / "slip-vs-mu.png"
MUS = (2.0, 1.4, 1.0, 0.7, 0.5, 0.35, 0.25, 0.15, 0.1, 0.05)
CYCLES = 8
CASTER = 1.0  # caster viscous friction [N s/m] of the lossy runs


def measure(gait: str, mu: float, caster: float, cycles: int = CYCLES) -> dict[str, float]:
    """Displacement per cycle [m] and undulations [m/s] of the last cycle of a run.

    Parameters
    ----------
    gait : str
        Built-in gait name.
    mu : float
        Lateral friction coefficient [-] (inf: ideal blades).
    caster : float
        Caster viscous friction [N s/m].
    cycles : int
        Number of cycles run.
    """
    res = simulate(Robot(mu=mu, caster_viscous=caster), get_gait(gait), cycles=cycles,
                   rate=200)
    last = res.t >= res.t[-1] - res.gait.period - 1e-9
    xi = res.body_velocity[last]
    d = res.cycle_displacements()[-1]
    return {"distance": float(np.hypot(d[0], d[1])), "dx": float(d[0]),
            "surge": float(np.ptp(xi[:, 0]) / 2), "sway": float(np.ptp(xi[:, 1]) / 2)}


def main(argv: list[str] | None = None) -> int:
    """Run the sweep, print its table and write the figure.

    Parameters
    ----------
    argv : list of str, optional
        ``--quick``: four values of mu, 3 cycles (a check that the script runs).
    """
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    mus = MUS[::3] if quick else MUS
    cycles = 3 if quick else CYCLES
    ideal = {"symmetric": measure("symmetric", np.inf, CASTER, cycles)}
    ideal_g2 = measure("gait2", np.inf, CASTER, cycles)
    rows = []
    for mu in mus:
        sym = measure("symmetric", mu, CASTER, cycles)
        sym0 = measure("symmetric", mu, 0.0, cycles)
        g2 = measure("gait2", mu, CASTER, cycles)
        rows.append((mu, sym["dx"], sym0["dx"], sym["surge"], g2["sway"]))
    print(f"{'mu':>6} {'sym dx [m]':>11} {'(no loss)':>10} {'surge [m/s]':>12} "
          f"{'gait2 sway [m/s]':>17}")
    print(f"{'inf':>6} {ideal['symmetric']['dx']:11.4f} {ideal['symmetric']['dx']:10.4f} "
          f"{ideal['symmetric']['surge']:12.4f} {ideal_g2['sway']:17.4f}")
    for mu, dx, dx0, surge, sway in rows:
        print(f"{mu:6.2f} {dx:11.4f} {dx0:10.4f} {surge:12.4f} {sway:17.4f}")
    if quick:
        return 0
    r = np.array(rows)
    fig = Figure(figsize=(11.0, 4.2))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.semilogx(r[:, 0], r[:, 1], "o-", color="#0072B2",
                 label=f"caster friction {CASTER:g} N s/m")
    ax1.semilogx(r[:, 0], r[:, 2], "s--", color="#999999", label="no loss")
    ax1.axhline(ideal["symmetric"]["dx"], color="k", lw=0.8, ls=":",
                label=r"ideal blades ($\mu = \infty$)")
    ax1.set_xlabel(r"lateral friction coefficient $\mu$")
    ax1.set_ylabel("displacement per cycle [m]")
    ax1.set_title("(a) symmetric gait: forward progress", loc="left", fontsize="medium")
    ax1.legend(fontsize="small")
    ax2.semilogx(r[:, 0], r[:, 3], "o-", color="#0072B2",
                 label=r"symmetric: surge, $\frac{1}{2}$ptp $\xi_x$")
    ax2.semilogx(r[:, 0], r[:, 4], "^-", color="#D55E00",
                 label=r"gait2: sway, $\frac{1}{2}$ptp $\xi_y$")
    ax2.axhline(ideal_g2["sway"], color="#D55E00", lw=0.8, ls=":",
                label=r"gait2, ideal blades")
    ax2.axhline(ideal["symmetric"]["surge"], color="#0072B2", lw=0.8, ls=":",
                label=r"symmetric, ideal blades")
    ax2.set_xlabel(r"lateral friction coefficient $\mu$")
    ax2.set_ylabel("undulation amplitude [m/s]")
    ax2.set_title(f"(b) undulation over the last cycle (casters {CASTER:g} N s/m)",
                  loc="left", fontsize="medium")
    ax2.legend(fontsize="small")
    for ax in (ax1, ax2):
        ax.grid(True, lw=0.4, alpha=0.5)
    fig.tight_layout()
    with atomic_output(OUT, "figure") as tmp:
        fig.savefig(tmp, dpi=130)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
