"""Draw the figures of docs/slip.md, "What the paper saw: a weak leg, and weight":
docs/figures/weak-leg.png and docs/figures/weight-tradeoff.png, and print their numbers.
Run: python docs/make_paper_effects.py [--quick]   (about a minute on 2 cores)

(a) weak-leg.png: the `symmetric` gait (straight ahead along x) with the left leg's
    stroke scaled by 1.0 ... 0.8 about the gait's cycle-mean shape
    (`rollerblader.gaits.scaling.scale_strokes`), ideal blades: the paths over 6 cycles,
    and the turn per cycle against the gain (with the weak right leg's, its mirror).
(b) weight-tradeoff.png: settled displacement per cycle of the `symmetric` gait against
    the platform mass M = 1 ... 8 kg, blades mu = 0.3, caster Coulomb friction. Left: the
    blades carry a fixed share of the weight (blade_load = 0.25), so traction and caster
    friction both grow with the weight; right: each blade takes only a fraction alpha of
    the weight added to the reference robot, the casters the rest.

"Settled": the last two cycles of the run agree to 1e-6 m. A run that has not settled
after 40 cycles (it is losing speed) is run for up to 600 cycles.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rollerblader import Robot, get_gait
from rollerblader._io import atomic_output
from rollerblader.gaits.gait import Gait
from rollerblader.gaits.scaling import scale_strokes
from rollerblader.simulation import simulate

FIGURES = Path(__file__).parent / "figures"
GAINS = (1.0, 0.95, 0.9, 0.85, 0.8)
WEAK_CYCLES = 6
MU = 0.3            # blade lateral friction [-]: where slip already costs progress
CASTER = 0.05       # caster Coulomb coefficient [-]: a rolling-resistance-like value
CASTERS_FIXED = (0.0, 0.03, CASTER)
ALPHAS = (0.25, 0.2, 0.15)  # each blade's share of the added weight (0.25: fixed share)
MASSES = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
SETTLED = 1e-6      # [m]: last two cycles' displacements agree to this


def cycle_mean_shape(gait: Gait, n: int = 4096) -> np.ndarray:
    """The gait's shape averaged over one cycle (gamma1, d1, gamma2, d2) [rad, m].

    Parameters
    ----------
    gait : Gait
        The gait.
    n : int
        Samples per cycle, evenly spaced (exact for a trigonometric polynomial of degree
        below n).
    """
    t = np.arange(n) * gait.period / n
    return np.asarray(gait.shape(t).r, dtype=float).mean(axis=0)


def weak_leg(gain: float, side: int = 0) -> Gait:
    """The `symmetric` gait with one leg's stroke scaled by ``gain`` about the cycle mean.

    Parameters
    ----------
    gain : float
        The weak leg's gain [-] (1: as commanded).
    side : int
        0: the left leg is weak, 1: the right leg.
    """
    gait = get_gait("symmetric")
    gains = (gain, 1.0) if side == 0 else (1.0, gain)
    return scale_strokes(gait, gains, cycle_mean_shape(gait))


def pivot_speeds(gait: Gait, n: int = 20000) -> tuple[float, float]:
    """Cycle means of the forward speed and the turn rate that the blade constraints give
    when the platform does not move sideways (body xi_y = 0), over one cycle
    [m per cycle, rad per cycle].

    At heading 0 with xi_y = 0 the constraints of docs/conventions.md ("Nonholonomic constraints") read
    (u - b w) sin g1 = d1' and (u + b w) sin(-g2) = d2': each blade fixes the forward speed
    of its own leg's pivot, as the wheels of a differential drive do. Exact for the
    `symmetric` gait (which stays on its axis); only an estimate for a weak leg.

    Parameters
    ----------
    gait : Gait
        A two-blade gait with both blades always down.
    n : int
        Midpoint samples per cycle (they avoid the 0/0 at gamma = 0).
    """
    t = (np.arange(n) + 0.5) * gait.period / n
    s = gait.shape(t)
    b = Robot().b
    v1 = s.rdot[:, 1] / np.sin(s.r[:, 0])     # left pivot's forward speed [m/s]
    v2 = s.rdot[:, 3] / np.sin(-s.r[:, 2])    # right pivot's
    return float(np.mean((v1 + v2) / 2) * gait.period), \
        float(np.mean((v2 - v1) / (2 * b)) * gait.period)


def blade_share(M: float, alpha: float) -> float:
    """Each blade's share of the weight [-] when a blade takes ``alpha`` of the weight
    added to (or taken from) the reference robot's and holds 0.25 of the reference weight.

    Parameters
    ----------
    M : float
        Platform mass [kg].
    alpha : float
        Each blade's share of the added weight [-] (0.25: the fixed share).
    """
    w0, w = Robot().weight, Robot(M=M).weight
    return (0.25 * w0 + alpha * (w - w0)) / w


def settled_displacement(robot: Robot, gait: Gait) -> tuple[float, int, bool]:
    """Forward displacement of the last cycle [m], the cycles run, and whether it settled.

    Parameters
    ----------
    robot : Robot
        The robot (any friction).
    gait : Gait
        The gait, run from rest.
    """
    for cycles in (40, 600):
        d = simulate(robot, gait, cycles=cycles, rate=1, max_samples=200)\
            .cycle_displacements()[:, 0]
        if abs(d[-1] - d[-2]) <= SETTLED:
            return float(d[-1]), cycles, True
    return float(d[-1]), cycles, False


def caster_to_traction(robot: Robot) -> float:
    """The casters' Coulomb force over the blades' total lateral limit [-]:
    caster_coulomb N_c / (mu (N1 + N2)).

    Parameters
    ----------
    robot : Robot
        The robot.
    """
    w = robot.weight
    return robot.caster_coulomb * (1 - 2 * robot.blade_load) * w \
        / (robot.mu * 2 * robot.blade_load * w)


def weak_leg_figure(quick: bool) -> None:
    """Paths and turn per cycle of the weak-leg gaits; prints the table.

    Parameters
    ----------
    quick : bool
        Only print (no figure).
    """
    print("(a) symmetric gait, weak left leg, ideal blades, "
          f"{WEAK_CYCLES} cycles; per cycle (body frame of the cycle start)")
    print(f"{'gain':>5} {'dx [m]':>8} {'dy [m]':>8} {'dtheta [rad]':>13} "
          f"{'radius [m]':>11} {'right weak dtheta':>18} {'pivot-speed dx, dtheta':>23}")
    rows, paths = [], []
    for g in GAINS:
        res = simulate(Robot(), weak_leg(g), cycles=WEAK_CYCLES, rate=50)
        d = res.cycle_displacements()[-1]
        dr = simulate(Robot(), weak_leg(g, 1), cycles=2).cycle_displacements()[-1]
        chord = float(np.hypot(d[0], d[1]))
        radius = chord / (2 * np.sin(abs(d[2]) / 2)) if abs(d[2]) > 1e-12 else np.inf
        rows.append((g, *d, radius, dr[2]))
        paths.append(res.q[:, :2])
        kx, kth = pivot_speeds(weak_leg(g))
        print(f"{g:5.2f} {d[0]:8.4f} {d[1]:+8.4f} {d[2]:+13.4f} {radius:11.3f} "
              f"{dr[2]:+18.4f} {kx:11.4f} {kth:+11.4f}")
    if quick:
        return
    fig = Figure(figsize=(11.0, 4.4))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": (1.4, 1.0)})
    colours = ("#000000", "#0072B2", "#009E73", "#E69F00", "#D55E00")
    for (g, *_), p, c in zip(rows, paths, colours, strict=True):
        ax1.plot(p[:, 0], p[:, 1], color=c, lw=1.2, label=f"left gain {g:g}")
    ax1.set_aspect("equal")
    ax1.set_xlabel("x [m]")
    ax1.set_ylabel("y [m]")
    ax1.set_title(f"(a) paths of O over {WEAK_CYCLES} cycles (symmetric gait)", loc="left",
                  fontsize="medium")
    ax1.legend(fontsize="small")
    r = np.array(rows)
    ax2.plot(r[:, 0], r[:, 3], "o-", color="#0072B2", label="left leg weak")
    ax2.plot(r[:, 0], r[:, 5], "s--", color="#D55E00", label="right leg weak")
    ax2.axhline(0.0, color="k", lw=0.6)
    ax2.invert_xaxis()
    ax2.set_xlabel("gain of the weak leg")
    ax2.set_ylabel(r"turn per cycle $\Delta\theta$ [rad] (+: left)")
    ax2.set_title("(b) turn per cycle", loc="left", fontsize="medium")
    ax2.legend(fontsize="small")
    for ax in (ax1, ax2):
        ax.grid(True, lw=0.4, alpha=0.5)
    fig.tight_layout()
    out = FIGURES / "weak-leg.png"
    with atomic_output(out, "figure") as tmp:
        fig.savefig(tmp, dpi=130)
    print(f"wrote {out}")


def weight_figure(quick: bool) -> None:
    """Settled displacement per cycle against the platform mass; prints the tables.

    Parameters
    ----------
    quick : bool
        Three masses, only print (no figure).
    """
    gait = get_gait("symmetric")
    masses = MASSES[::3] if quick else MASSES
    print(f"(b) symmetric gait, mu = {MU}, settled dx per cycle [m] (cycles run; * not "
          "settled)")
    print("  blades carry a fixed share (blade_load = 0.25)")
    fixed = {}
    for cc in CASTERS_FIXED:
        vals = []
        for M in masses:
            dx, n, ok = settled_displacement(Robot(M=M, mu=MU, caster_coulomb=cc), gait)
            vals.append(dx)
            print(f"    caster_coulomb {cc:4.2f}  M {M:3.0f} kg  dx {dx:7.4f}  ({n}"
                  f"{'' if ok else '*'})")
        fixed[cc] = vals
    scaled = []
    for M in masses:
        k = M / Robot().M
        dx, n, ok = settled_displacement(
            Robot(mu=MU, caster_coulomb=CASTER).scaled(k), gait)
        scaled.append(dx)
        print(f"    every mass and inertia x {k:5.3f} (M {M:3.0f} kg), caster_coulomb "
              f"{CASTER}: dx {dx:7.4f}  ({n}{'' if ok else '*'})")
    print(f"  each blade takes alpha of the added weight, caster_coulomb {CASTER}")
    shares = {}
    for a in ALPHAS:
        vals = []
        for M in masses:
            robot = Robot(M=M, mu=MU, caster_coulomb=CASTER, blade_load=blade_share(M, a))
            dx, n, ok = settled_displacement(robot, gait)
            vals.append(dx)
            print(f"    alpha {a:4.2f}  M {M:3.0f} kg  blade_load {robot.blade_load:5.3f}  "
                  f"caster/traction {caster_to_traction(robot):5.3f}  dx {dx:7.4f}  "
                  f"({n}{'' if ok else '*'})")
        shares[a] = vals
    if quick:
        return
    fig = Figure(figsize=(11.0, 4.4))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    ideal = simulate(Robot(), gait, cycles=2).cycle_displacements()[-1, 0]
    for cc, c, mk in zip(CASTERS_FIXED, ("#999999", "#009E73", "#0072B2"), "sD^",
                         strict=True):
        ax1.plot(masses, fixed[cc], mk + "-", color=c, label=f"caster_coulomb {cc:g}")
    ax1.plot(masses, scaled, "x:", color="#CC79A7",
             label=f"all masses scaled, caster_coulomb {CASTER:g}")
    for a, c, mk in zip(ALPHAS, ("#0072B2", "#E69F00", "#D55E00"), "^ov", strict=True):
        ax2.plot(masses, shares[a], mk + "-", color=c,
                 label=rf"$\alpha$ = {a:g}" + (" (fixed share)" if a == 0.25 else ""))
    for ax, where in ((ax1, "lower right"), (ax2, "lower left")):
        ax.axhline(ideal, color="k", lw=0.8, ls=":", label="ideal blades, no loss")
        ax.set_xlabel("platform mass M [kg]")
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize="small", loc=where)
    ax1.set_ylabel("settled displacement per cycle [m]")
    ax1.set_title(rf"(a) fixed share: blade_load 0.25, $\mu$ = {MU:g}", loc="left",
                  fontsize="medium")
    ax2.set_title(rf"(b) blades take $\alpha$ of the added weight, caster_coulomb "
                  f"{CASTER:g}", loc="left", fontsize="medium")
    fig.tight_layout()
    out = FIGURES / "weight-tradeoff.png"
    with atomic_output(out, "figure") as tmp:
        fig.savefig(tmp, dpi=130)
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> int:
    """Print the numbers and write both figures.

    Parameters
    ----------
    argv : list of str, optional
        ``--quick``: fewer masses, no figures (a check that the script runs).
    """
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    t0 = time.perf_counter()
    weak_leg_figure(quick)
    weight_figure(quick)
    print(f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
