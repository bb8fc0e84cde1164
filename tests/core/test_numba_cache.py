"""Cached compiled kernels are dropped when any kernel source changes."""

import shutil
from pathlib import Path

import rollerblader
from rollerblader._numba_cache import KERNEL_MODULES, ensure_consistent


def test_a_changed_kernel_source_drops_every_cached_kernel(tmp_path):
    pkg = Path(rollerblader.__file__).parent
    for rel in KERNEL_MODULES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(pkg / rel, tmp_path / rel)

    def fake_caches():
        out = []
        for rel in KERNEL_MODULES:
            src = tmp_path / rel
            cache = src.parent / "__pycache__"
            cache.mkdir(exist_ok=True)
            f = cache / f"{src.stem}.kernel-1.py311.nbi"
            f.write_text("x")
            out.append(f)
        return out

    ensure_consistent(tmp_path)  # first time: records the sources' hash
    kept = fake_caches()
    ensure_consistent(tmp_path)  # unchanged sources: the cache stays
    assert all(f.exists() for f in kept)
    (tmp_path / "dynamics" / "full.py").write_text("# edited\n", encoding="utf-8")
    ensure_consistent(tmp_path)  # a callee changed: every kernel's cache goes
    assert not any(f.exists() for f in kept)
