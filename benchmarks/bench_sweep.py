"""Throughput of sweeps on Dask, measured against baselines in the same run.

1,000 ``asymmetric`` variants (``left.gamma.amplitude`` uniform in 0.1..0.3 and
``right.gamma.amplitude`` in 0.05..0.2, seed 0), 10 cycles each, at the loosest tolerance
whose final pose stays within 1e-6 (m, rad) of a tight run (as bench_simulation.py):

* baseline: the same runs one after another in this process (``run_one`` in a loop, on
  the first 200 variants), in simulated seconds per wall second;
* the engine (``map_chunks``) on a warm ``LocalCluster`` of 1 and of 2 worker processes:
  throughput, and the parallel efficiency thr(2) / (2 thr(1)) (each the best of two,
  alternated, so that a burst of load from other processes spoils neither alone);
* ``rollerblader sweep SPEC --out DIR --quiet`` as a subprocess: the whole command
  (interpreter start, cluster start, runs, Parquet writes, shut-down); and the same with
  ``--scheduler`` pointing at a running, warm cluster of 2 workers.

Targets on a 2-core machine: >= 5,000 simulated s per wall s (engine with 2 workers and
the whole command), efficiency >= 0.8. The exit status is 1 when a target is missed.
Run: ``python benchmarks/bench_sweep.py``.
"""

from __future__ import annotations

import logging
import math
import os
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np

from rollerblader import Robot, get_gait
from rollerblader.sweep.engine import EngineOptions, map_chunks
from rollerblader.sweep.run import context_of, load_kernels, run_key, run_one
from rollerblader.sweep.spec import load_spec

N = 1000
CYCLES = 10
SERIAL_N = 200
REPEAT = 2  # best of, for each measurement
TARGET_THROUGHPUT = 5000.0
TARGET_EFFICIENCY = 0.8


def loosest_rtol() -> float:
    """The loosest rtol whose final pose is within 1e-6 of an rtol = 1e-13 run."""
    from rollerblader.simulation import simulate

    gait = get_gait("asymmetric")
    ref = simulate(Robot(), gait, cycles=CYCLES, rtol=1e-13, atol=1e-15).q[-1, :3]
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        q = simulate(Robot(), gait, cycles=CYCLES, rtol=rtol, atol=rtol * 1e-2).q[-1, :3]
        if float(np.abs(q - ref).max()) <= 1e-6:
            return rtol
    return 1e-10


def spec_text(rtol: float) -> str:
    return (f'gait = "asymmetric"\ncycles = {CYCLES}\nrtol = {rtol!r}\natol = {rtol * 1e-2!r}\n'
            f'[sample]\nn = {N}\nseed = 0\n"left.gamma.amplitude" = [0.1, 0.3]\n'
            '"right.gamma.amplitude" = [0.05, 0.2]\n')


def start_cluster(workers: int):
    """A warm LocalCluster of ``workers`` processes and its client."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.CRITICAL)
    client = Client(cluster, set_as_default=False)
    client.run(load_kernels)
    return cluster, client


def engine_throughput(client, items: list, fn) -> float:
    """Simulated s per wall s of ``map_chunks`` over ``items`` on a warm cluster."""
    t0 = time.perf_counter()
    rows = map_chunks(fn, items, options=EngineOptions(client=client))
    wall = time.perf_counter() - t0
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        raise SystemExit(f"{len(bad)} runs failed, e.g. {bad[0]['message']}")
    return len(items) * CYCLES / wall


def command() -> list[str]:
    """The ``rollerblader`` console command of this environment."""
    exe = Path(sys.executable).with_name("rollerblader")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "rollerblader.cli.main"]


def main() -> int:
    rtol = loosest_rtol()
    with tempfile.TemporaryDirectory() as tmp:
        spec_path = Path(tmp) / "spec.toml"
        spec_path.write_text(spec_text(rtol))
        spec = load_spec(spec_path)
        ctx = context_of(spec)
        items = [(run_key(ctx, v), v) for v in spec.runs()]
        fn = partial(run_one, ctx)
        load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
        print(f"{N} asymmetric amplitude variants x {CYCLES} cycles, rtol = {rtol:g} "
              f"(final pose within 1e-6 of rtol 1e-13); {os.cpu_count()} cores, load "
              f"average {load} (other processes distort the parallel figures)")

        load_kernels()
        best = math.inf
        for _ in range(REPEAT):
            t0 = time.perf_counter()
            for item in items[:SERIAL_N]:
                fn(item)
            best = min(best, time.perf_counter() - t0)
        serial = SERIAL_N * CYCLES / best
        print(f"baseline, one process, serial:  {serial:8.0f} simulated s per wall s")

        clusters = {k: start_cluster(k) for k in (1, 2)}
        thr = {1: 0.0, 2: 0.0}
        try:
            for _ in range(REPEAT):        # alternated, best of each: fairer under load
                for k in (1, 2):
                    thr[k] = max(thr[k], engine_throughput(clusters[k][1], items, fn))
            # the whole command against the running (warm) 2-worker cluster
            address = clusters[2][1].scheduler.address
            t0 = time.perf_counter()
            subprocess.run([*command(), "sweep", str(spec_path), "--out",
                            str(Path(tmp) / "out-sched"), "--quiet", "--scheduler", address],
                           check=True)
            sched_wall = time.perf_counter() - t0
        finally:
            for cluster, client in clusters.values():
                client.close()
                cluster.close()
        thr1, thr2 = thr[1], thr[2]
        eff = thr2 / (2 * thr1)
        print(f"engine, 1 worker (warm):        {thr1:8.0f} simulated s per wall s "
              f"({thr1 / serial:.2f} x baseline)")
        print(f"engine, 2 workers (warm):       {thr2:8.0f} simulated s per wall s "
              f"({thr2 / serial:.2f} x baseline)")
        print(f"parallel efficiency thr(2) / (2 thr(1)) = {eff:.2f}")

        out = Path(tmp) / "out"
        t0 = time.perf_counter()
        subprocess.run([*command(), "sweep", str(spec_path), "--out", str(out), "--quiet"],
                       check=True)
        wall = time.perf_counter() - t0
        cmd_thr = N * CYCLES / wall
        print(f"rollerblader sweep (whole command, new LocalCluster of 2): {wall:.2f} s wall, "
              f"{cmd_thr:8.0f} simulated s per wall s ({cmd_thr / serial:.2f} x baseline)")
        sched_thr = N * CYCLES / sched_wall
        print(f"rollerblader sweep --scheduler (whole command, running 2-worker cluster): "
              f"{sched_wall:.2f} s wall, {sched_thr:8.0f} simulated s per wall s "
              f"({sched_thr / serial:.2f} x baseline)")

    missed = []
    for name, value, target in (("engine throughput", thr2, TARGET_THROUGHPUT),
                                ("command throughput", cmd_thr, TARGET_THROUGHPUT),
                                ("parallel efficiency", eff, TARGET_EFFICIENCY)):
        ok = value >= target and math.isfinite(value)
        print(f"target {name} >= {target:g}: {'met' if ok else 'MISSED'} ({value:.4g})")
        if not ok:
            missed.append(name)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
