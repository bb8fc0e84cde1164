"""Speed of the MuJoCo engine against our slip plant and the exact simulator, measured in
the same run (docs/mujoco.md).

For 5 cycles of ``symmetric`` (Type II) and of ``gait2`` (Type I): wall time per
simulated second of

* the exact simulator (reduced formulation, its compiled DOP853: the baseline),
* our slip plant with mu = 0.5 (SciPy's DOP853 with exact stick/slip events),
* MuJoCo with mu = 0.5 at its default step (1e-4 s) and at 2.5e-4 s,

and the ratios to the exact simulator. Each is the best of three runs after a warm-up
(kernels compiled and loaded). No target: MuJoCo's cost is its fixed step times a Python
call per step; the ratios are the numbers to watch.
Run: ``python benchmarks/bench_mujoco.py`` (needs the [mujoco] extra).
"""

from __future__ import annotations

import math
import time

from rollerblader import Robot, get_gait
from rollerblader.simulation import simulate

CYCLES = 5


def best_time(fn, repeat: int = 3) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    try:
        import mujoco  # noqa: F401

        from rollerblader.simulation.mujoco_engine import MujocoOptions, simulate_mujoco
    except ImportError:
        print('skipped: mujoco is not installed (pip install "rollerblader[mujoco]")')
        return 0
    print(f"MuJoCo vs our simulators: {CYCLES} cycles, wall ms per simulated second")
    print(f"{'gait':<10} {'exact':>8} {'slip':>8} {'ratio':>6} {'mj 1e-4':>8} {'ratio':>6} "
          f"{'mj 2.5e-4':>9} {'ratio':>6}")
    slippy = Robot(mu=0.5)
    for name in ("symmetric", "gait2"):
        g = get_gait(name)
        sim_s = CYCLES * g.period
        runs = {
            "exact": lambda g=g: simulate(Robot(), g, cycles=CYCLES),
            "slip": lambda g=g: simulate(slippy, g, cycles=CYCLES),
            "mj": lambda g=g: simulate_mujoco(slippy, g, cycles=CYCLES),
            "mj_fast": lambda g=g: simulate_mujoco(slippy, g, cycles=CYCLES,
                                                   options=MujocoOptions(dt=2.5e-4)),
        }
        simulate(Robot(), g, cycles=1)  # warm-up: compile and load the kernels
        simulate(slippy, g, cycles=1)
        simulate_mujoco(slippy, g, cycles=0.1)
        ms = {k: 1e3 * best_time(fn) / sim_s for k, fn in runs.items()}
        e = ms["exact"]
        print(f"{name:<10} {e:8.2f} {ms['slip']:8.2f} {ms['slip'] / e:6.1f} "
              f"{ms['mj']:8.2f} {ms['mj'] / e:6.1f} {ms['mj_fast']:9.2f} "
              f"{ms['mj_fast'] / e:6.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
