"""Speed of the slip plant against the exact simulator, measured in the same run.

For 10 cycles of ``asymmetric`` (Type II) and of ``gait2`` (Type I) at the default
tolerances (rtol 1e-10): wall time per simulated second of

* the exact simulator (``Robot()``, mu = inf), in its default formulation and in the full
  one (the formulation the slip plant extends: the baseline of the ratios),
* the slip plant with mu = 0.5 (blades that stick and slip: the compiled DOP853 with its
  compiled event location, stopping at every stick/slip switch),
* the slip plant with mu = inf and rolling resistance (no slip events: the cost of the
  plant's right-hand side and of its larger state alone),

and the ratios slip / exact. Each is the best of five runs, the cases interleaved so that
the machine's other load falls on all of them alike, after a warm-up (kernels compiled and
loaded). Target (issue 18): the slip plant on ``gait2`` at mu = 0.5 within 2x the exact
full run of the same gait (the exit status is 1 when missed).
Run: ``python benchmarks/bench_slip.py``.
"""

from __future__ import annotations

import math
import time

from rollerblader import Robot, get_gait
from rollerblader.simulation import simulate

CYCLES = 10
REPEAT = 5
TARGET_RATIO = 2.0  # slip (mu = 0.5) / exact (full), gait2


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def measure(name: str) -> dict[str, float]:
    """Best wall time [ms per simulated second] of each case on gait ``name``."""
    g = get_gait(name)
    sim_s = CYCLES * g.period
    cases = {"exact": (Robot(), None), "exact_full": (Robot(), "full"),
             "slip": (Robot(mu=0.5), None), "rolling": (Robot(rolling=0.02), None)}
    def run(robot, form, cycles):
        return simulate(robot, g, cycles=cycles, **({"formulation": form} if form else {}))
    for robot, form in cases.values():  # warm-up: compile and load the kernels
        run(robot, form, 1)
    best = dict.fromkeys(cases, math.inf)
    for _ in range(REPEAT):
        for key, (robot, form) in cases.items():
            best[key] = min(best[key], timed(lambda r=robot, f=form: run(r, f, CYCLES)))
    out = {k: 1e3 * v / sim_s for k, v in best.items()}
    out["events"] = simulate(cases["slip"][0], g, cycles=CYCLES).event_log.count("slip")
    return out


def main() -> int:
    print(f"slip plant vs exact simulator: {CYCLES} cycles, wall ms per simulated second "
          f"(best of {REPEAT})")
    print(f"{'gait':<12} {'exact':>8} {'full':>8} {'mu=0.5':>8} {'/full':>6} {'/exact':>7} "
          f"{'slips':>6} {'rolling':>8} {'/full':>6}")
    ok = True
    for name in ("asymmetric", "gait2"):
        ms = measure(name)
        ratio = ms["slip"] / ms["exact_full"]
        print(f"{name:<12} {ms['exact']:8.3f} {ms['exact_full']:8.3f} {ms['slip']:8.3f} "
              f"{ratio:6.2f} {ms['slip'] / ms['exact']:7.2f} {int(ms['events']):6d} "
              f"{ms['rolling']:8.3f} {ms['rolling'] / ms['exact_full']:6.2f}")
        if name == "gait2":
            ok = ratio <= TARGET_RATIO
            print(f"target: gait2 slip (mu = 0.5) / exact full <= {TARGET_RATIO:g}: "
                  f"{ratio:.2f} {'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
