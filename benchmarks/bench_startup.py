"""Start-up of the command: ``rollerblader --version`` and ``rollerblader --help``.

    python benchmarks/bench_startup.py [--runs 15]

Each is run as a user runs it (the installed ``rollerblader`` script, else ``python -m
rollerblader.cli.main``), interleaved with ``python -c pass`` (the bare interpreter) in
the same run, so that a loaded machine slows both alike; the medians are compared.

Target (issue 21): <= 0.3 s for each. On an idle machine the bare interpreter starts in
about 25 ms, so the target is also stated as a ratio to it: <= 12 times ``python -c
pass``. A command meets the target when either holds (the ratio is the one that stays
meaningful under load; the absolute time is the user's).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGET_S = 0.3
TARGET_RATIO = 12.0  # 0.3 s against a bare interpreter's ~25 ms on an idle machine


def command() -> list[str]:
    """How a user starts the command: the script beside this Python, or ``-m``."""
    script = Path(sys.executable).with_name("rollerblader")
    return [str(script)] if script.exists() else [sys.executable, "-m",
                                                  "rollerblader.cli.main"]


def wall(argv: list[str]) -> float:
    """Wall time of one run of ``argv`` [s] (its output discarded; it must succeed)."""
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15, help="runs of each (default 15)")
    args = ap.parse_args()
    cases = {"python -c pass": [sys.executable, "-c", "pass"],
             "rollerblader --version": command() + ["--version"],
             "rollerblader --help": command() + ["--help"]}
    for argv in cases.values():  # warm the file cache: the first run reads from disk
        wall(argv)
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.runs):
        for name, argv in cases.items():
            times[name].append(wall(argv))
    med = {name: statistics.median(ts) for name, ts in times.items()}
    base = med["python -c pass"]
    print(f"{'':<24} {'median':>9} {'min':>8} {'ratio':>7}   target")
    print(f"{'python -c pass':<24} {base * 1e3:7.0f} ms {min(times['python -c pass']) * 1e3:5.0f}"
          f" ms {1.0:7.2f}   (the same run's bare interpreter)")
    status = 0
    for name in ("rollerblader --version", "rollerblader --help"):
        ratio = med[name] / base
        ok = med[name] <= TARGET_S or ratio <= TARGET_RATIO
        status = status or (0 if ok else 1)
        print(f"{name:<24} {med[name] * 1e3:7.0f} ms {min(times[name]) * 1e3:5.0f} ms "
              f"{ratio:7.2f}   <= {TARGET_S:g} s or <= {TARGET_RATIO:g}x: "
              f"{'met' if ok else 'MISSED'}")
    return status


if __name__ == "__main__":
    sys.exit(main())
