"""Speed of the simulator, measured against baselines in the same run.

For 10 cycles of ``asymmetric`` (Type II) and of ``gait2`` (Type I), at the loosest
tolerance whose final pose stays within 1e-6 (m, rad) of a tight-tolerance run:

* wall time per simulated second of the reduced and of the full formulation, and their
  ratio;
* the same reduced right-hand side integrated by SciPy's ``solve_ivp`` (DOP853) at the
  same tolerance, as the baseline (ratio = baseline / ours).

Then the throughput of a batch of 1,000 ``asymmetric`` amplitude variants (simulated
seconds per wall second) through :func:`simulate_many` on Dask worker processes with 1 and
with 2 workers (parallel efficiency = thr(2) / (2 thr(1)); the cluster is started once and
warmed up, as in a notebook), against the thread pool the project used before (baseline).

Targets on this 2-core machine: <= 0.4 ms wall per simulated second for one run,
>= 5,000 simulated seconds per wall second for the batch, parallel efficiency >= 0.8.
Run: ``python benchmarks/bench_simulation.py``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.integrate import solve_ivp

from rollerblader import Robot, get_gait
from rollerblader.gaits import Gait
from rollerblader.simulation import rhs, simulate, simulate_many
from rollerblader.simulation.batch import simulated_seconds

CYCLES = 10
TARGET_MS = 0.4
TARGET_BATCH = 5000.0
TARGET_EFFICIENCY = 0.8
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
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
        q = simulate(ROBOT, gait, cycles=CYCLES, formulation=formulation, rtol=rtol,
                     atol=rtol * 1e-2).q[-1, :3]
        err = float(np.abs(q - ref).max())
        if err <= 1e-6:
            return rtol, err
    raise RuntimeError("no tolerance reaches 1e-6")


def scipy_baseline(gait, rtol):
    """The reduced RHS (same compiled kernel) driven by scipy.integrate.solve_ivp."""
    rows, first, periods = gait.path.table()
    t_end = CYCLES * gait.period
    pb = rhs.Problem(rhs.REDUCED, 0, rows, first, periods, ROBOT.params, np.empty(0),
                     np.ones(1), 1e-3, 0.0, t_end)
    obs = np.empty(0)

    def fun(t, y):
        dy = np.empty(len(y))
        rhs.evaluate(pb, t, y, dy, obs)
        return dy

    t_eval = np.linspace(0, t_end, 100 * CYCLES + 1)
    return lambda: solve_ivp(fun, (0, t_end), np.zeros(4), method="DOP853", rtol=rtol,
                             atol=rtol * 1e-2, t_eval=t_eval)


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


def _load_kernels():
    from rollerblader.simulation import simulate as sim

    sim(Robot(), get_gait("asymmetric"), cycles=0.05)


def batch_throughput(gaits, rtol, workers):
    """Simulated seconds per wall second of simulate_many on a warm LocalCluster."""
    from distributed import Client, LocalCluster

    kw = dict(cycles=CYCLES, rtol=rtol, atol=rtol * 1e-2, max_samples=2)
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(_load_kernels)
        simulate_many(ROBOT, gaits[:8], client=client, **kw)
        t0 = time.perf_counter()
        batch = simulate_many(ROBOT, gaits, client=client, **kw)
        wall = time.perf_counter() - t0
    assert not batch.failed
    return simulated_seconds(batch) / wall


def thread_pool_throughput(gaits, rtol):
    """The old way (a thread pool in one process), as the batch baseline."""
    kw = dict(cycles=CYCLES, rtol=rtol, atol=rtol * 1e-2, max_samples=2)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=os.cpu_count()) as pool:
        runs = list(pool.map(lambda g: simulate(ROBOT, g, **kw), gaits))
    return sum(float(r.t[-1]) for r in runs) / (time.perf_counter() - t0)


def main() -> int:
    print(f"rollerblader simulation benchmark ({os.cpu_count()} cores), {CYCLES} cycles")
    _load_kernels()
    simulate(ROBOT, get_gait("asymmetric"), cycles=0.1, formulation="full")
    ok = True
    chosen = {}
    for name in ("asymmetric", "gait2"):
        gait = get_gait(name)
        times = {}
        for form in ("reduced", "full"):
            rtol, err = loosest_tolerance(gait, form)
            chosen[name, form] = rtol
            wall = best_time(lambda g=gait, f=form, tol=rtol: simulate(
                ROBOT, g, cycles=CYCLES, formulation=f, rtol=tol, atol=tol * 1e-2))
            per = 1e3 * wall / (CYCLES * gait.period)
            times[form] = per
            print(f"  {name:<11} {form:<8} rtol {rtol:.0e} (final pose within {err:.1e}"
                  f" of tight): {per:.3f} ms per simulated s  "
                  f"(target {TARGET_MS} ms: x{TARGET_MS / per:.2f})")
            if name == "asymmetric" and form == "reduced":
                ok &= per <= TARGET_MS
        print(f"  {name:<11} full / reduced time ratio: {times['full'] / times['reduced']:.2f}")
        if name == "asymmetric":
            base = best_time(scipy_baseline(gait, chosen[name, "reduced"]), repeat=2)
            per_b = 1e3 * base / (CYCLES * gait.period)
            print(f"  baseline: SciPy solve_ivp(DOP853) on the same compiled reduced RHS: "
                  f"{per_b:.3f} ms per simulated s; ours is x{per_b / times['reduced']:.1f} "
                  "faster")
    n = 1000
    gaits = variants(n)
    rtol = chosen["asymmetric", "reduced"]
    thr1 = batch_throughput(gaits, rtol, 1)
    thr2 = batch_throughput(gaits, rtol, 2)
    threads = thread_pool_throughput(gaits, rtol)
    eff = thr2 / (2 * thr1)
    print(f"  batch of {n} asymmetric variants (simulate_many on Dask): 1 worker {thr1:.0f}, "
          f"2 workers {thr2:.0f} simulated s per wall s (target {TARGET_BATCH:.0f}: "
          f"x{thr2 / TARGET_BATCH:.2f}); parallel efficiency {eff:.2f} (target "
          f"{TARGET_EFFICIENCY})")
    print(f"  baseline: a thread pool of {os.cpu_count()} in one process: {threads:.0f} "
          f"simulated s per wall s; processes are x{thr2 / threads:.2f}")
    ok &= thr2 >= TARGET_BATCH and eff >= TARGET_EFFICIENCY
    print("all targets met" if ok else "SOME TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
