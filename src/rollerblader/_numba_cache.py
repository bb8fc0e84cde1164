"""Keep Numba's on-disk cache consistent with the kernel sources.

Numba's ``cache=True`` invalidates a cached function when its own source file changes,
but not when a function it calls from another module does (the callee is compiled into
the caller). The compiled kernels of this package call across modules, so after an edit
or an upgrade a cache could serve stale machine code. This module hashes the sources of
every kernel module and, when the hash differs from the one recorded beside the cache,
deletes the cached files of those modules before any kernel is loaded.

It also says, on standard error, when the kernels are about to be compiled (no cache yet,
or a dropped one): the first run is otherwise silent for half a minute or more (minutes on
a loaded machine). It does not promise a duration: for the ``rollerblader`` command (which
sets :data:`REPORT`), once the compilations have stopped for :data:`QUIET` seconds, or
when the command has finished if that comes first, it says how long they took. A program
or test session using the package says nothing more than the notice.
"""

from __future__ import annotations

import hashlib
import os
import sys
import threading
import time
from pathlib import Path

COMPILING = "compiling the numerical kernels (first run only; cached after that)..."
QUIET = 1.0  # s without a compilation: the kernels are compiled, say how long it took
REPORT = False  # say how long the compilation took (set by the command line's main)
_timers: list[_CompileTimer] = []  # the one started with the notice
# Modules every simulation compiles first: no cached index of theirs means a compilation.
_FIRST_COMPILED = ("model/_generated.py", "model/kernels.py")

_PKG = Path(__file__).parent
KERNEL_MODULES = (
    "model/_generated.py",
    "model/_steer_generated.py",
    "model/kernels.py",
    "dynamics/common.py",
    "dynamics/reduced.py",
    "dynamics/full.py",
    "simulation/rhs.py",
    "simulation/dop853.py",
    "dynamics/slip.py",
    "model/_slip_generated.py",
    "simulation/slip_settle.py",
)


def _digest(root: Path) -> str:
    h = hashlib.sha256()
    for rel in KERNEL_MODULES:
        h.update(rel.encode())
        h.update((root / rel).read_bytes())
    return h.hexdigest()


def _has_cache(root: Path, rel: str) -> bool:
    src = root / rel
    if any((src.parent / "__pycache__").glob(f"{src.stem}.*.nbi")):
        return True
    env = os.environ.get("NUMBA_CACHE_DIR")
    return bool(env) and any(Path(env).rglob(f"{src.stem}.*.nbi"))


def kernels_cached(root: Path = _PKG) -> bool:
    """Whether compiled kernels are cached on disk for the package under ``root``."""
    try:
        return all(_has_cache(root, rel) for rel in _FIRST_COMPILED)
    except OSError:
        return False


def ensure_consistent(root: Path = _PKG, announce: bool = True) -> None:
    """Drop the cached kernels if any kernel source under ``root`` (the package folder)
    changed since they were compiled; then, if ``announce`` and no compiled kernels are
    cached, say on standard error that they are about to be compiled."""
    try:
        digest = _digest(root)
        stamp = root / "model" / "__pycache__" / "rollerblader-kernels.sha256"
        if not (stamp.is_file() and stamp.read_text().strip() == digest):
            for rel in KERNEL_MODULES:
                src = root / rel
                cache = src.parent / "__pycache__"
                for f in list(cache.glob(f"{src.stem}.*.nbi")) + \
                        list(cache.glob(f"{src.stem}.*.nbc")):
                    f.unlink(missing_ok=True)
            stamp.parent.mkdir(exist_ok=True)
            stamp.write_text(digest + "\n")
    except OSError:  # a read-only install: Numba then caches elsewhere or not at all
        pass
    if announce and not kernels_cached(root):
        print(COMPILING, file=sys.stderr, flush=True)
        _CompileTimer().install()


def report_compile_time() -> None:
    """Say how long the kernels took to compile, if they were compiled in this process
    and that has not been said yet (the command line calls it when a command is done)."""
    for timer in _timers:
        timer.report()


def compiled_message(waited: float, compiling: float) -> str:
    """The line said once the kernels are compiled.

    Parameters
    ----------
    waited : float
        Wall time from the notice to the end of the last compilation [s].
    compiling : float
        Wall time spent inside Numba's compilations [s].
    """
    return (f"compiled the numerical kernels in {waited:.0f} s ({compiling:.0f} s of it "
            "compiling); later runs load them from the cache")


class _CompileTimer:
    """Times Numba's compilations after the notice (its ``numba:compile`` events, the
    outermost of nested ones) and, if :data:`REPORT`, says how long they took once none
    has started for :data:`QUIET` seconds, or when :func:`report_compile_time` is called
    first; then stops listening."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()
        self.depth = 0
        self.started = 0.0
        self.compiling = 0.0
        self.last_end: float | None = None
        self._timer: threading.Timer | None = None
        self._lock = threading.Lock()
        self._done = False
        self._listener = None

    def install(self) -> None:
        """Listen to Numba's compile events."""
        from numba.core import event

        timer = self

        class _Listener(event.Listener):
            def on_start(self, ev) -> None:
                timer.start()

            def on_end(self, ev) -> None:
                timer.end()

        self._listener = _Listener()
        event.register("numba:compile", self._listener)
        _timers.append(self)

    def start(self) -> None:
        """A compilation starts (cancels a pending report)."""
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None
            self.depth += 1
            if self.depth == 1:
                self.started = time.perf_counter()

    def end(self) -> None:
        """A compilation ends; the outermost one schedules the report."""
        with self._lock:
            self.depth = max(0, self.depth - 1)
            if self.depth:
                return
            self.last_end = time.perf_counter()
            self.compiling += self.last_end - self.started
            if not self._done:
                self._timer = threading.Timer(QUIET, self.report)
                self._timer.daemon = True
                self._timer.start()

    def report(self) -> None:
        """Say how long the compilations took (once; nothing if none ran)."""
        with self._lock:
            if not REPORT or self._done or self.last_end is None or self.depth:
                return
            self._done = True
            if self._timer is not None:
                self._timer.cancel()
        print(compiled_message(self.last_end - self.t0, self.compiling), file=sys.stderr,
              flush=True)
        if self._listener is not None:
            from numba.core import event

            event.unregister("numba:compile", self._listener)
