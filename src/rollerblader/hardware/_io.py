"""Writing files whole or not at all."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from .._validation import RollerbladerError


def atomic_write(path: str | Path, write: Callable[[IO[str]], None], what: str,
                 newline: str | None = None) -> Path:
    """Write a text file through a temporary file in the same folder, renamed into place
    only once ``write`` has finished, so a failure leaves nothing half-written."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise RollerbladerError(f"{what} {str(p)!r}: folder {str(folder)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", newline=newline) as fh:
            write(fh)
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return p


def atomic_path(path: str | Path, what: str) -> tuple[Path, Path]:
    """A temporary path beside ``path`` for writers that take a file name (matplotlib);
    the caller renames it with ``os.replace(tmp, path)``."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise RollerbladerError(f"{what} {str(p)!r}: folder {str(folder)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=p.suffix or ".tmp", dir=folder)
    os.close(fd)
    return p, Path(tmp)
