"""Keep Numba's on-disk cache consistent with the kernel sources.

Numba's ``cache=True`` invalidates a cached function when its own source file changes,
but not when a function it calls from another module does (the callee is compiled into
the caller). The compiled kernels of this package call across modules, so after an edit
or an upgrade a cache could serve stale machine code. This module hashes the sources of
every kernel module and, when the hash differs from the one recorded beside the cache,
deletes the cached files of those modules before any kernel is loaded.

It also says, on standard error, when the kernels are about to be compiled (no cache yet,
or a dropped one): the first run is otherwise silent for about half a minute.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

COMPILING = "compiling the numerical kernels (first run only, about 30 s)..."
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
