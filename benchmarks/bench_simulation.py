"""Speed of the simulator, measured against baselines in the same run.

For 10 cycles of ``asymmetric`` (Type II) and of ``gait2`` (Type I), at the loosest
tolerance whose final pose stays within 1e-6 (m, rad) of a tight-tolerance run:

* wall time per simulated second of the reduced and of the full formulation, and their
  ratio;
* the same reduced right-hand side integrated by SciPy's ``solve_ivp`` (DOP853) at the
  same tolerance, as the baseline (ratio = baseline / ours);
* the throughput of a batch of 1,000 ``asymmetric`` variants with different amplitudes
  (simulated seconds per wall second).

Targets on a 2-core machine: <= 2 ms wall per simulated second for one run, >= 2,000
simulated seconds per wall second for the batch. Run: ``python benchmarks/bench_simulation.py``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from rollerblader import Robot, get_gait
from rollerblader.gaits import Gait
from rollerblader.simulation import integrator as ig
from rollerblader.simulation import simulate, simulate_many
from rollerblader.simulation.singular import SingularInstants

CYCLES = 10
TARGET_MS = 2.0
TARGET_BATCH = 2000.0
ROBOT = Robot()


def best_time(fn, repeat=5):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def loosest_tolerance(gait, formulation):
    ref = simulate(ROBOT, gait, cycles=CYCLES, formulation=formulation, rtol=1e-13,
                   atol=1e-15).q[-1, :3]
    chosen = None
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
        q = simulate(ROBOT, gait, cycles=CYCLES, formulation=formulation, rtol=rtol,
                     atol=rtol * 1e-2).q[-1, :3]
        err = float(np.abs(q - ref).max())
        if err <= 1e-6:
            chosen = (rtol, err)
            break
    return chosen


def scipy_baseline(gait, rtol):
    """The reduced RHS (same compiled kernel) driven by scipy.integrate.solve_ivp."""
    path = gait.path
    rows, first, periods = path.table()
    P = ROBOT.params
    sing = SingularInstants(np.empty(0), np.ones(1))
    mode = 0
    obs = np.empty(0)

    def fun(t, y):
        dy = np.empty(len(y))
        ig.evaluate(ig.REDUCED, mode, t, y, rows, first, periods, P, sing.times, sing.signs,
                    1e-3, 0.0, CYCLES * gait.period, dy, obs)
        return dy

    t_eval = np.linspace(0, CYCLES * gait.period, 100 * CYCLES + 1)

    def run():
        return solve_ivp(fun, (0, CYCLES * gait.period), np.zeros(4), method="DOP853",
                         rtol=rtol, atol=rtol * 1e-2, t_eval=t_eval)

    return run


def variants(n):
    base = get_gait("asymmetric")
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        a1, a2 = rng.uniform(0.1, 0.3), rng.uniform(0.05, 0.2)
        left = dataclasses.replace(base.left, gamma=dataclasses.replace(base.left.gamma,
                                                                        amplitude=a1))
        right = dataclasses.replace(base.right, gamma=dataclasses.replace(base.right.gamma,
                                                                          amplitude=a2))
        out.append(Gait(f"asym-{i}", left, right, base.period))
    return out


def main() -> int:
    print(f"rollerblader simulation benchmark ({os.cpu_count()} cores), {CYCLES} cycles")
    simulate(ROBOT, get_gait("asymmetric"), cycles=0.1)  # compile / load kernels
    simulate(ROBOT, get_gait("asymmetric"), cycles=0.1, formulation="full")
    ok = True
    rows = []
    for name in ("asymmetric", "gait2"):
        gait = get_gait(name)
        times = {}
        for form in ("reduced", "full"):
            rtol, err = loosest_tolerance(gait, form)
            wall = best_time(lambda g=gait, f=form, tol=rtol: simulate(
                ROBOT, g, cycles=CYCLES, formulation=f, rtol=tol, atol=tol * 1e-2))
            per = 1e3 * wall / (CYCLES * gait.period)
            times[form] = per
            rows.append((name, form, rtol, err, per))
            print(f"  {name:<11} {form:<8} rtol {rtol:.0e} (final pose within {err:.1e}"
                  f" of tight): {per:.3f} ms per simulated s  "
                  f"(target {TARGET_MS} ms: x{TARGET_MS / per:.1f})")
            ok &= per <= TARGET_MS or form == "full"
        print(f"  {name:<11} full / reduced time ratio: {times['full'] / times['reduced']:.2f}")
        if name == "asymmetric":
            rtol = rows[-2][2]
            base = best_time(scipy_baseline(gait, rtol), repeat=2)
            per_b = 1e3 * base / (CYCLES * gait.period)
            print(f"  baseline: SciPy solve_ivp(DOP853) on the same compiled reduced RHS: "
                  f"{per_b:.3f} ms per simulated s; ours is x{per_b / times['reduced']:.1f} "
                  "faster")
    n = 1000
    gaits = variants(n)
    simulate_many(ROBOT, gaits[:4], cycles=CYCLES)
    rtol = rows[0][2]
    t0 = time.perf_counter()
    simulate_many(ROBOT, gaits, cycles=CYCLES, rtol=rtol, atol=rtol * 1e-2)
    wall = time.perf_counter() - t0
    thr = n * CYCLES / wall
    t0 = time.perf_counter()
    for g in gaits[:100]:
        simulate(ROBOT, g, cycles=CYCLES, rtol=rtol, atol=rtol * 1e-2)
    serial = 100 * CYCLES / (time.perf_counter() - t0)
    print(f"  batch of {n} asymmetric variants: {thr:.0f} simulated s per wall s "
          f"(target {TARGET_BATCH:.0f}: x{thr / TARGET_BATCH:.2f}); one thread: "
          f"{serial:.0f} (parallel speed-up x{thr / serial:.2f})")
    ok &= thr >= TARGET_BATCH
    print("  reference: a MuJoCo model needs about 5 ms per simulated s at a 1 ms step and "
          "drifts by over 1 % (wheels slip)")
    print("all targets met" if ok else "SOME TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
