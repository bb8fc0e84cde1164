"""Run every benchmark: ``python benchmarks/run.py`` (each prints ratios against a baseline
measured in the same run; the exit status is non-zero when a target is missed)."""

import runpy
import sys
from pathlib import Path

HERE = Path(__file__).parent
BENCHES = ["bench_engine.py", "bench_simulation.py", "bench_long_runs.py", "bench_tracking.py", "bench_studio.py",
           "bench_sweep.py", "bench_synthesis.py", "bench_slip.py", "bench_fit.py",
           "bench_control.py", "bench_mujoco.py", "bench_startup.py"]


def main() -> int:
    status = 0
    sys.path.insert(0, str(HERE))
    for name in BENCHES:
        path = HERE / name
        if not path.exists():
            continue
        print(f"== {name}")
        try:
            runpy.run_path(str(path), run_name="__main__")
        except SystemExit as exc:
            status = status or int(exc.code or 0)
        print()
    return status


if __name__ == "__main__":
    sys.exit(main())
