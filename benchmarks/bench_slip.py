"""Speed of the slip plant against the exact simulator, measured in the same run.

For 10 cycles of ``asymmetric`` (Type II) and of ``gait2`` (Type I) at the default
tolerances (rtol 1e-10): wall time per simulated second of

* the exact simulator (full formulation, its compiled DOP853: the baseline),
* the slip plant with mu = 0.5 (blades that stick and slip: SciPy's DOP853 with event
  location over the compiled right-hand side),
* the slip plant with mu = inf and rolling resistance (no slip events: the cost of SciPy's
  loop alone),

and the ratio slip / exact. Each is the best of three runs after a warm-up (kernels
compiled and loaded). No target: the slip plant trades speed for exact event location in
a Python loop; the ratio is the number to watch.
Run: ``python benchmarks/bench_slip.py``.
"""

from __future__ import annotations

import math
import time

from rollerblader import Robot, get_gait
from rollerblader.simulation import simulate

CYCLES = 10


def best_time(fn, repeat: int = 3) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    print(f"slip plant vs exact simulator: {CYCLES} cycles, wall ms per simulated second")
    print(f"{'gait':<12} {'exact':>8} {'mu=0.5':>8} {'ratio':>7} {'events':>7} "
          f"{'rolling':>8} {'ratio':>7}")
    for name in ("asymmetric", "gait2"):
        g = get_gait(name)
        sim_s = CYCLES * g.period
        cases = {"exact": Robot(), "slip": Robot(mu=0.5), "rolling": Robot(rolling=0.02)}
        for robot in cases.values():  # warm-up: compile and load the kernels
            simulate(robot, g, cycles=1, formulation="full")
        ms = {k: 1e3 * best_time(lambda r=r, g=g: simulate(r, g, cycles=CYCLES,
                                                           formulation="full")) / sim_s
              for k, r in cases.items()}
        n_events = simulate(cases["slip"], g, cycles=CYCLES).event_log.count("slip")
        print(f"{name:<12} {ms['exact']:8.3f} {ms['slip']:8.3f} "
              f"{ms['slip'] / ms['exact']:7.1f} {n_events:7d} {ms['rolling']:8.3f} "
              f"{ms['rolling'] / ms['exact']:7.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
