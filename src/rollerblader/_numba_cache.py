"""Keep Numba's on-disk cache consistent with the kernel sources.

Numba's ``cache=True`` invalidates a cached function when its own source file changes,
but not when a function it calls from another module does (the callee is compiled into
the caller). The compiled kernels of this package call across modules, so after an edit
or an upgrade a cache could serve stale machine code. This module hashes the sources of
every kernel module and, when the hash differs from the one recorded beside the cache,
deletes the cached files of those modules before any kernel is loaded.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_PKG = Path(__file__).parent
KERNEL_MODULES = (
    "model/_generated.py",
    "model/kernels.py",
    "dynamics/common.py",
    "dynamics/reduced.py",
    "dynamics/full.py",
    "simulation/integrator.py",
)


def _digest(root: Path) -> str:
    h = hashlib.sha256()
    for rel in KERNEL_MODULES:
        h.update(rel.encode())
        h.update((root / rel).read_bytes())
    return h.hexdigest()


def ensure_consistent(root: Path = _PKG) -> None:
    """Drop the cached kernels if any kernel source under ``root`` (the package folder)
    changed since they were compiled."""
    try:
        digest = _digest(root)
        stamp = root / "model" / "__pycache__" / "rollerblader-kernels.sha256"
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return
        for rel in KERNEL_MODULES:
            src = root / rel
            cache = src.parent / "__pycache__"
            for f in list(cache.glob(f"{src.stem}.*.nbi")) + list(cache.glob(f"{src.stem}.*.nbc")):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest + "\n")
    except OSError:  # a read-only install: Numba then caches elsewhere or not at all
        pass
