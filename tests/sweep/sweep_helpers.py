"""Helpers of the sweep tests: small specs, the CLI in a real subprocess, and functions
the tests send to Dask workers (module-level, so the workers can import them)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def write_spec(folder: Path, text: str, name: str = "spec.toml") -> Path:
    p = Path(folder) / name
    p.write_text(text)
    return p


def cli(*args, timeout=120, **kw) -> subprocess.CompletedProcess:
    """``rollerblader ARGS`` in a subprocess (the real console entry point)."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "rollerblader.cli.main", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=env, **kw)


def square(x):
    """x * x, with the worker's process id."""
    return x * x, os.getpid()


def slow_square(x):
    """x * x after 20 ms (so chunks are in flight when a test acts)."""
    time.sleep(0.02)
    return x * x, os.getpid()


def square_or_die(item):
    """(x, marker): x * x, but the first worker to reach x == 50 with no marker file yet
    creates it and kills its own process with SIGKILL (mid-chunk)."""
    x, marker = item
    if x == 50 and not os.path.exists(marker):
        Path(marker).write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return x * x, os.getpid()


def die_on_three(x):
    """x * x, but the worker that gets x == 3 kills itself with SIGKILL, every time."""
    if x == 3:
        os.kill(os.getpid(), signal.SIGKILL)
    return x * x


def worker_state():
    """What a test wants to know about a worker process: whether the simulator is loaded
    and whether SIGINT is ignored."""
    return {"simulator": "rollerblader.simulation" in sys.modules,
            "sigint_ignored": signal.getsignal(signal.SIGINT) == signal.SIG_IGN,
            "omp_threads": os.environ.get("OMP_NUM_THREADS")}
