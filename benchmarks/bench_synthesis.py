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

    python benchmarks/bench_synthesis.py --grid

The reachable grid (issue 19, item 2): targets made from what scaled built-in gaits
really achieve, so that each is reachable by construction: type2 (``symmetric`` with
both legs turned 0.1 rad, ``asymmetric``) and type1 (GAIT 1 and 2 with their strokes
scaled) at amplitudes x 0.4 .. 1, steady (the gait's settled motion per cycle, when it
settles within 80 cycles, turning at most pi per cycle) and ``--from-rest 3`` and
``10``; gaits outside the limits are left out. For
each: the reach-only search (no cost stage), its wall time, simulations and error;
every one must be within 1 %, and the time / 10 s ratio is printed (load-dependent).
"""

from __future__ import annotations

import argparse
import math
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


def _grid_gaits(scales: tuple[float, ...]) -> list[tuple[str, object]]:
    from dataclasses import replace

    from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg, get_gait

    def type2(name, scale, turn):
        g = get_gait(name)

        def leg(lg):
            return SinusoidalLeg(Sinusoid(lg.gamma.offset + turn, scale * lg.gamma.amplitude,
                                          lg.gamma.period, lg.gamma.phase),
                                 Sinusoid(lg.d.offset, scale * lg.d.amplitude, lg.d.period,
                                          lg.d.phase))
        return Gait(f"{name}-x{scale:g}", leg(g.left), leg(g.right), g.period, family="type2")

    def type1(name, scale):
        g = get_gait(name)

        def leg(lg):
            return replace(lg, d_end=lg.d_start + scale * (lg.d_end - lg.d_start))
        return Gait(f"{name}-x{scale:g}", leg(g.left), leg(g.right), g.period, family="type1")

    out = []
    for scale in scales:
        out += [("type2", type2("symmetric", scale, 0.1)), ("type2", type2("asymmetric",
                                                                           scale, 0.0)),
                ("type1", type1("gait1", scale)), ("type1", type1("gait2", scale))]
    return out


def _add(targets: list, fam: str, name: str, mode: str, vec, n: int | None) -> None:
    from rollerblader._validation import ParameterError

    try:
        targets.append((mode, Target(*vec, from_rest=n)))
    except ParameterError as exc:
        print(f"{fam:<7}{name:<16}{mode:<13}left out: outside the targets' ranges ({exc})")


def grid(scales: tuple[float, ...]) -> int:
    from rollerblader.simulation import simulate
    from rollerblader.synthesis.limits import measure
    from rollerblader.synthesis.target import compose

    robot, limits = Robot(), Limits()
    synthesize(Target(0.1, 0.0, 0.0), "type2", choose=False)  # compile and warm up
    print(f"{'family':<7}{'gait':<16}{'mode':<13}{'target':<30}{'wall [s]':>9}{'sims':>7}"
          f"{'error':>11}{'time/10s':>9}")
    missed = total = 0
    for fam, gait in _grid_gaits(scales):
        if measure(gait, limits, fam == "type2").margins.min() < 0:
            print(f"{fam:<7}{gait.name:<16}left out: outside the limits")
            continue
        run = simulate(robot, gait, cycles=80)
        targets = []
        per = run.periodicity()
        d = per["displacement_per_cycle"] if per["settled"] else None
        if d is None:
            print(f"{fam:<7}{gait.name:<16}{'steady':<13}left out: does not settle in 80 "
                  "cycles")
        else:
            _add(targets, fam, gait.name, "steady", (d["x"], d["y"], d["theta"]), None)
        for n in (3, 10):
            pose = run.cycle_q[n] - run.cycle_q[0]
            th = pose[2] / n
            z = complex(pose[0], pose[1]) / sum(np.exp(1j * k * th) for k in range(n))
            g = np.array([z.real, z.imag, th])
            acc = np.zeros(3)
            for _ in range(n):
                acc = compose(acc, g)
            assert np.allclose(acc, pose, atol=1e-9)
            _add(targets, fam, gait.name, f"from rest {n}", g, n)
        for mode, t in targets:
            total += 1
            t0 = time.perf_counter()
            try:
                res = synthesize(t, fam, choose=False)
                err, sims = res.relative_error, res.simulations
            except Exception as exc:  # noqa: BLE001 - an unreached target is reported
                err, sims = math.inf, getattr(getattr(exc, "closest", None), "simulations", 0)
            wall = time.perf_counter() - t0
            missed += err > ERROR_TARGET
            tv = ", ".join(f"{v:+.3f}" for v in t.vector)
            print(f"{fam:<7}{gait.name:<16}{mode:<13}{tv:<30}{wall:>9.1f}{sims:>7d}"
                  f"{100 * err:>10.2g}%{wall / TIME_TARGET:>9.2f}", flush=True)
    print(f"{total - missed} of {total} reachable targets reached within 1 %")
    return 0 if missed == 0 else 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="cap the baseline at 800 "
                    "evaluations / 30 s")
    ap.add_argument("--grid", action="store_true", help="the reachable grid instead")
    ap.add_argument("--scales", default="0.4,0.6,0.8,1.0", help="the grid's amplitude and "
                    "stroke factors (comma-separated)")
    args = ap.parse_args()
    if args.grid:
        return grid(tuple(float(v) for v in args.scales.split(",")))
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
