"""Gait synthesis against SciPy's Nelder-Mead on the same objective (issue 10's target).

    python benchmarks/bench_synthesis.py [--quick]

For a straight-ahead target (0.3 m per cycle) and a curved one (0.2 m forward, 0.05 m
left, 0.3 rad per cycle), periodic, Type II order 1 (12 parameters):

* ours: :func:`rollerblader.synthesis.synthesize` without the cost stage (reaching the
  target is what is compared), seeded from the height functions;
* baseline: ``scipy.optimize.minimize(method="Nelder-Mead")`` on the squared norm of the
  same penalised residual (same simulator, same hardware margins), from the family's
  generic start (no seeding), capped at 4,000 evaluations or 120 s;
* ours with the cost stage (``--cost energy``), the full ``rollerblader synthesize``.

Printed per target: wall time, simulations, relative error of the displacement. Targets:
<= 10 s per gait and within 1 % of the target; the ratios are time / 10 s and error / 1 %
(below 1 meets the target) and the baseline's time and error over ours.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.optimize import minimize

from rollerblader.model.robot import Robot
from rollerblader.synthesis import Limits, Target, synthesize
from rollerblader.synthesis.families import Type2Family
from rollerblader.synthesis.objective import Objective
from rollerblader.synthesis.target import size

TIME_TARGET = 10.0
ERROR_TARGET = 0.01


def nelder_mead(target: Target, max_evals: int, max_wall: float) -> dict:
    fam = Type2Family()
    obj = Objective(Robot(), fam, target, Limits(), "energy")
    x0 = fam.starts()[0]
    t0 = time.perf_counter()

    class Stop(Exception):
        pass

    def f(x):
        if time.perf_counter() - t0 > max_wall:
            raise Stop
        x = obj.clip(x)
        e = obj.evaluate([x])[0]
        pen = np.minimum(obj.margins(x), 0.0) * 10.0
        return float(e.residual @ e.residual + pen @ pen)

    best = x0
    try:
        sol = minimize(f, x0, method="Nelder-Mead",
                       options={"maxfev": max_evals, "xatol": 1e-10, "fatol": 1e-16})
        best = sol.x
    except Stop:
        best = min(obj.cache.values(), key=lambda e: float(e.residual @ e.residual)).x
    wall = time.perf_counter() - t0
    e = obj.evaluate([obj.clip(best)])[0]
    err = size(e.achieved - target.vector) / target.size
    return {"wall": wall, "sims": obj.simulations, "error": err}


def ours(target: Target, choose: bool) -> dict:
    t0 = time.perf_counter()
    res = synthesize(target, "type2", choose=choose)
    return {"wall": time.perf_counter() - t0, "sims": res.simulations,
            "error": res.relative_error}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="cap the baseline at 800 "
                    "evaluations / 30 s")
    args = ap.parse_args()
    max_evals, max_wall = (800, 30.0) if args.quick else (4000, 120.0)
    synthesize(Target(0.1, 0.0, 0.0), "type2", choose=False)  # compile and warm up
    targets = {"straight": Target(0.3, 0.0, 0.0), "curved": Target(0.2, 0.05, 0.3)}
    ok = True
    print(f"{'target':<10}{'method':<26}{'wall [s]':>10}{'sims':>8}{'error':>12}"
          f"{'time/10s':>10}{'err/1%':>9}")
    for name, t in targets.items():
        rows = {"ours (reach)": ours(t, False), "ours (reach + energy)": ours(t, True),
                "Nelder-Mead, no seed": nelder_mead(t, max_evals, max_wall)}
        for method, r in rows.items():
            print(f"{name:<10}{method:<26}{r['wall']:>10.2f}{r['sims']:>8d}"
                  f"{100 * r['error']:>11.3g}%{r['wall'] / TIME_TARGET:>10.2f}"
                  f"{r['error'] / ERROR_TARGET:>9.2g}")
        r, a, b = (rows["ours (reach)"], rows["ours (reach + energy)"],
                   rows["Nelder-Mead, no seed"])
        print(f"{'':<10}Nelder-Mead / ours (reach): time x{b['wall'] / r['wall']:.1f}, "
              f"simulations x{b['sims'] / r['sims']:.1f}, error "
              f"{100 * b['error']:.3g}% vs {100 * r['error']:.2g}%")
        ok &= a["wall"] <= TIME_TARGET and a["error"] <= ERROR_TARGET
    print("targets met" if ok else "a target was missed")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
