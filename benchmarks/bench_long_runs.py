"""Long runs: wall time and peak memory for 1,000, 10,000 and 100,000 cycles.

Each run is a fresh process that simulates ``gait2`` (four contact changes a cycle, so
its event log grows fastest) and ``symmetric`` (singular twice a cycle), streaming every
sample at 100 Hz to a trajectory CSV as the ``simulate`` command does, and keeping at
most 20,000 samples in memory for the plot. Printed: wall seconds, milliseconds per cycle
(linear time means the same figure at every length), and the process's peak resident
memory, next to its resident memory before the run (the baseline, measured in the same
process: imports and compiled kernels).

Targets: time linear in the cycles (ms per cycle at 100,000 within 25 % of that at
1,000), peak memory under 300 MB at 100,000 cycles. Run:
``python benchmarks/bench_long_runs.py [--quick]`` (``--quick`` stops at 10,000).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
from rollerblader import Robot, get_gait
from rollerblader.simulation import CsvSink, simulate
gait, cycles, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
simulate(Robot(), get_gait(gait), cycles=1)          # load the kernels
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
t0 = time.perf_counter()
with open(out, "w", newline="") as fh:
    res = simulate(Robot(), get_gait(gait), cycles=cycles, output=CsvSink(fh),
                   max_samples=20000)
wall = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"wall": wall, "base_mb": base, "peak_mb": peak,
                  "events": len(res.events), "samples": res.n_samples}))
"""

TARGET_MB = 300.0
TARGET_LINEAR = 1.25


def run(gait: str, cycles: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.csv"
        p = subprocess.run([sys.executable, "-c", CHILD, gait, str(cycles), str(out)],
                           capture_output=True, text=True, check=True)
        res = json.loads(p.stdout.strip().splitlines()[-1])
        res["csv_mb"] = out.stat().st_size / 2**20
    return res


def main() -> int:
    sizes = [1000, 10000] if "--quick" in sys.argv else [1000, 10000, 100000]
    print(f"long runs, streamed to CSV at 100 Hz: {', '.join(map(str, sizes))} cycles")
    ok = True
    for gait in ("gait2", "symmetric"):
        per_cycle = {}
        for n in sizes:
            r = run(gait, n)
            per_cycle[n] = 1e3 * r["wall"] / n
            print(f"  {gait:<10} {n:>7} cycles: {r['wall']:8.1f} s, {per_cycle[n]:.3f} ms per "
                  f"cycle, peak {r['peak_mb']:.0f} MB (baseline {r['base_mb']:.0f} MB before "
                  f"the run), {r['events']} events, CSV {r['csv_mb']:.0f} MB")
        ratio = per_cycle[sizes[-1]] / per_cycle[sizes[0]]
        print(f"  {gait:<10} time per cycle, {sizes[-1]} vs {sizes[0]} cycles: x{ratio:.2f} "
              f"(target <= {TARGET_LINEAR})")
        ok &= ratio <= TARGET_LINEAR
        if sizes[-1] == 100000:
            ok &= r["peak_mb"] <= TARGET_MB
    print("all targets met" if ok else "SOME TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
