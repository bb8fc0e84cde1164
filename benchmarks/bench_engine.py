"""The simulation engine's speed targets (issue 18, item 8), each in one run of this script.

Every figure is printed beside its target and, where there is one, a baseline measured in
the same run:

(a) the exact core: 10 cycles of ``asymmetric`` (reduced formulation) at the loosest rtol
    of 1e-6 .. 1e-12 (atol = rtol / 100) whose final pose stays within 1e-6 (m, rad) of a
    tight run (rtol 1e-13, atol 1e-15); wall ms per simulated second, warm, best of 5.
    Target <= 0.3 ms.
(b) the steered plant on ``steer-sideways`` and on a steered ``gait1`` (gait1 with both
    blades steered, delta = +-0.3 sin(2 pi t / T)), at the simulator's default tolerances;
    wall ms per simulated second, warm, best of 3. Target <= 1.5 ms; the exact core's
    figure of (a) at the same default tolerances is the baseline.
(c) the slipping plant on ``gait2`` with mu = 0.5 against the exact ``gait2`` (both at the
    default tolerances, both formulations "full" as the slip plant runs): the ratio of
    their wall times. Target <= 2.
(d) a batch of 1,000 ``asymmetric`` amplitude variants through ``simulate_many`` on a warm
    Dask ``LocalCluster`` of 2 workers, at the rtol of (a); simulated s per wall s.
    Target >= 5,000; baseline: the same runs one after another in this process.
(e) ``rollerblader sweep`` over the same 1,000 runs (10 cycles of ``asymmetric`` each),
    the whole command timed as a subprocess; simulated s per wall s. Target >= 4,000.
(f) the cold start: the first ``simulate``, ``synthesize`` (the tutorial's diagonal of
    docs/synthesis.md) and ``sweep`` (100 runs) of a fresh copy, each a subprocess with
    an empty ``NUMBA_CACHE_DIR`` of its own (so every kernel it needs is compiled), against
    the same command run again on the now-filled cache (warm). Target: cold <= warm + 60 s.

``--quick`` is a smoke run (fewer cycles, runs and repeats; no cold start): its figures
are not comparable with the targets. The exit status is 1 when a target is missed.
Run: ``python benchmarks/bench_engine.py [--quick]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rollerblader import Robot, get_gait
from rollerblader.gaits import Gait
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation import simulate, simulate_many

TARGET_CORE_MS = 0.3
TARGET_STEER_MS = 1.5
TARGET_SLIP_RATIO = 2.0
TARGET_BATCH = 5000.0
TARGET_SWEEP = 4000.0
TARGET_COLD_S = 60.0
ROBOT = Robot()
RTOLS = (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)


@dataclasses.dataclass
class Sizes:
    """How much work each measurement does."""

    cycles: int = 10          # (a), (d), (e)
    steer_cycles: int = 2     # (b)
    slip_cycles: int = 10     # (c)
    n_runs: int = 1000        # (d), (e)
    serial_runs: int = 200    # the baseline of (d)
    repeat: int = 5
    cold: bool = True
    cold_sweep_runs: int = 100


QUICK = Sizes(cycles=2, steer_cycles=1, slip_cycles=2, n_runs=40, serial_runs=20, repeat=1,
              cold=False)


class Report:
    """Collects the figures, prints each beside its target and remembers misses."""

    def __init__(self) -> None:
        self.missed: list[str] = []

    def figure(self, label: str, value: float, unit: str, target: float | None,
               better: str, extra: str = "") -> None:
        if target is None:
            verdict = ""
        else:
            ok = math.isfinite(value) and (value <= target if better == "low"
                                           else value >= target)
            sign = "<=" if better == "low" else ">="
            verdict = f"  target {sign} {target:g}: {'met' if ok else 'MISSED'}"
            if not ok:
                self.missed.append(label)
        print(f"  {label:<44} {value:10.4g} {unit:<18}{verdict}{extra}", flush=True)


def best_time(fn, repeat: int) -> float:
    """The shortest of ``repeat`` wall times of ``fn()`` [s]."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def loosest_rtol(gait: Gait, cycles: int) -> tuple[float, float]:
    """The loosest rtol of :data:`RTOLS` whose final pose is within 1e-6 of a tight run,
    and that run's error."""
    ref = simulate(ROBOT, gait, cycles=cycles, rtol=1e-13, atol=1e-15).q[-1, :3]
    for rtol in RTOLS:
        q = simulate(ROBOT, gait, cycles=cycles, rtol=rtol, atol=rtol * 1e-2).q[-1, :3]
        err = float(np.abs(q - ref).max())
        if err <= 1e-6:
            return rtol, err
    return RTOLS[-1], math.nan


def steered_gait1() -> Gait:
    """``gait1`` with both blades steered: delta = +-0.3 sin(2 pi t / T) [rad]."""
    g = get_gait("gait1")
    steer = Steering(BladeSteering(0.0, 0.3, 0.0), BladeSteering(0.0, 0.3, math.pi))
    return dataclasses.replace(g, name="gait1-steered", steering=steer)


def variants(n: int) -> list[Gait]:
    """``n`` amplitude variants of ``asymmetric`` (seed 0), as bench_simulation.py."""
    base = get_gait("asymmetric")
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        a1, a2 = rng.uniform(0.1, 0.3), rng.uniform(0.05, 0.2)
        left = dataclasses.replace(base.left, gamma=dataclasses.replace(base.left.gamma,
                                                                        amplitude=a1))
        right = dataclasses.replace(base.right, gamma=dataclasses.replace(
            base.right.gamma, amplitude=a2))
        out.append(Gait(f"asym-{i}", left, right, base.period))
    return out


def _load_kernels() -> None:
    simulate(Robot(), get_gait("asymmetric"), cycles=0.05)


def command() -> list[str]:
    """The ``rollerblader`` console command of this interpreter's environment."""
    exe = Path(sys.executable).with_name("rollerblader")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "rollerblader.cli.main"]


def sweep_spec(n: int, cycles: int, rtol: float) -> str:
    """A sweep spec of ``n`` seeded ``asymmetric`` amplitude variants."""
    return (f'gait = "asymmetric"\ncycles = {cycles}\nrtol = {rtol!r}\n'
            f'atol = {rtol * 1e-2!r}\n[sample]\nn = {n}\nseed = 0\n'
            '"left.gamma.amplitude" = [0.1, 0.3]\n"right.gamma.amplitude" = [0.05, 0.2]\n')


def timed(args: list[str], env: dict | None = None, cwd: str | None = None) -> float:
    """Wall time of a subprocess [s] (its output discarded; a failure stops the script)."""
    t0 = time.perf_counter()
    proc = subprocess.run(args, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args[:3])} ... failed ({proc.returncode}):\n"
                         f"{proc.stderr[-2000:]}")
    return wall


def core(rep: Report, size: Sizes) -> float:
    """(a); returns the chosen rtol."""
    gait = get_gait("asymmetric")
    rtol, err = loosest_rtol(gait, size.cycles)
    wall = best_time(lambda: simulate(ROBOT, gait, cycles=size.cycles, rtol=rtol,
                                      atol=rtol * 1e-2), size.repeat)
    print(f"(a) exact core, {size.cycles} cycles of asymmetric, reduced: loosest rtol "
          f"{rtol:.0e} (final pose within {err:.1e} of rtol 1e-13)")
    rep.figure("exact core, warm", 1e3 * wall / (size.cycles * gait.period),
               "ms per simulated s", TARGET_CORE_MS, "low")
    return rtol


def steered(rep: Report, size: Sizes) -> None:
    """(b)."""
    gait = get_gait("asymmetric")
    base = best_time(lambda: simulate(ROBOT, gait, cycles=size.steer_cycles),
                     size.repeat) / (size.steer_cycles * gait.period)
    print(f"(b) steered plant, {size.steer_cycles} cycle(s), default tolerances "
          f"(baseline: asymmetric, fixed blades, same tolerances: {1e3 * base:.3f} ms per "
          "simulated s)")
    for g in (get_gait("steer-sideways"), steered_gait1()):
        simulate(ROBOT, g, cycles=0.1)  # warm-up
        per = best_time(lambda g=g: simulate(ROBOT, g, cycles=size.steer_cycles),
                        min(size.repeat, 3)) / (size.steer_cycles * g.period)
        rep.figure(f"steered {g.name}", 1e3 * per, "ms per simulated s", TARGET_STEER_MS,
                   "low", f"  ({per / base:.0f} x the fixed blades)")


def slipping(rep: Report, size: Sizes) -> None:
    """(c)."""
    g = get_gait("gait2")
    slip = Robot(mu=0.5)
    for r in (ROBOT, slip):
        simulate(r, g, cycles=0.5, formulation="full")  # warm-up
    reps = min(size.repeat, 3)
    exact = best_time(lambda: simulate(ROBOT, g, cycles=size.slip_cycles,
                                       formulation="full"), reps)
    slipped = best_time(lambda: simulate(slip, g, cycles=size.slip_cycles,
                                         formulation="full"), reps)
    sim_s = size.slip_cycles * g.period
    print(f"(c) slipping plant, gait2, mu = 0.5, {size.slip_cycles} cycles, full: "
          f"{1e3 * slipped / sim_s:.3f} ms per simulated s against the exact "
          f"{1e3 * exact / sim_s:.3f}")
    rep.figure("slip / exact wall time", slipped / exact, "x", TARGET_SLIP_RATIO, "low")


def batch(rep: Report, size: Sizes, rtol: float) -> None:
    """(d)."""
    import logging

    from distributed import Client, LocalCluster

    from rollerblader.simulation.batch import simulated_seconds

    gaits = variants(size.n_runs)
    kw = dict(cycles=size.cycles, rtol=rtol, atol=rtol * 1e-2, max_samples=2)
    serial = best_time(lambda: [simulate(ROBOT, g, **kw) for g in gaits[:size.serial_runs]],
                       min(size.repeat, 2))
    serial_thr = size.serial_runs * size.cycles * gaits[0].period / serial
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=logging.CRITICAL) as cluster, \
            Client(cluster, set_as_default=False) as client:
        client.run(_load_kernels)
        simulate_many(ROBOT, gaits[:8], client=client, **kw)
        best = math.inf
        for _ in range(min(size.repeat, 2)):
            t0 = time.perf_counter()
            res = simulate_many(ROBOT, gaits, client=client, **kw)
            best = min(best, time.perf_counter() - t0)
    if res.failed:
        raise SystemExit(f"(d): {len(res.failed)} runs failed")
    print(f"(d) batch of {size.n_runs} asymmetric variants, simulate_many on a warm "
          f"LocalCluster of 2 workers, rtol {rtol:.0e} (baseline: one process, serial, "
          f"{serial_thr:.0f} simulated s per wall s)")
    thr = simulated_seconds(res) / best
    rep.figure("batch, 2 workers", thr, "simulated s / s", TARGET_BATCH, "high",
               f"  ({thr / serial_thr:.2f} x serial)")


def sweep(rep: Report, size: Sizes, rtol: float, tmp: Path) -> None:
    """(e)."""
    spec = tmp / "sweep.toml"
    spec.write_text(sweep_spec(size.n_runs, size.cycles, rtol))
    best = math.inf
    for i in range(min(size.repeat, 2)):
        best = min(best, timed([*command(), "sweep", str(spec), "--out",
                                str(tmp / f"sweep-out-{i}"), "--quiet", "--workers", "2"]))
    thr = size.n_runs * size.cycles * get_gait("asymmetric").period / best
    print(f"(e) rollerblader sweep, {size.n_runs} runs x {size.cycles} cycles of asymmetric, "
          f"whole command (LocalCluster of 2): {best:.2f} s wall")
    rep.figure("sweep command", thr, "simulated s / s", TARGET_SWEEP, "high")


def cold_start(rep: Report, size: Sizes, rtol: float, tmp: Path) -> None:
    """(f)."""
    spec = tmp / "cold.toml"
    spec.write_text(sweep_spec(size.cold_sweep_runs, size.cycles, rtol))
    cmds = {
        "simulate": ["simulate", "asymmetric", "--cycles", "10", "--quiet"],
        "synthesize": ["synthesize", "--target", "0.25,0.125,0", "--from-rest", "4",
                       "--cost", "servo-speed", "--out", "{dir}/diagonal.toml"],
        "sweep": ["sweep", str(spec), "--out", "{dir}/out", "--quiet"],
    }
    print("(f) cold start: each command's first run with an empty Numba cache of its own "
          "(compile included), against its second run (warm)")
    for name, args in cmds.items():
        cache = tmp / f"numba-{name}"
        cache.mkdir()
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
        walls = []
        for run in ("cold", "warm"):
            work = tmp / f"{name}-{run}"
            work.mkdir()
            walls.append(timed([*command(), *[a.format(dir=work) for a in args]], env=env,
                               cwd=str(work)))
        cold, warm = walls
        rep.figure(f"{name}: cold - warm", cold - warm, "s", TARGET_COLD_S, "low",
                   f"  (cold {cold:.1f} s, warm {warm:.1f} s)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="a smoke run: small sizes, no cold start (figures not comparable)")
    args = ap.parse_args(argv)
    size = QUICK if args.quick else Sizes()
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"rollerblader engine benchmark{' (--quick)' if args.quick else ''}: "
          f"{os.cpu_count()} cores, load average {load}", flush=True)
    _load_kernels()
    rep = Report()
    rtol = core(rep, size)
    steered(rep, size)
    slipping(rep, size)
    batch(rep, size, rtol)
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        sweep(rep, size, rtol, tmp)
        if size.cold:
            cold_start(rep, size, rtol, tmp)
        else:
            print("(f) cold start: skipped in --quick")
    print("all targets met" if not rep.missed else "MISSED: " + ", ".join(rep.missed))
    return 1 if rep.missed else 0


if __name__ == "__main__":
    sys.exit(main())
