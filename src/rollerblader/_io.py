"""Writing files whole or not at all: every output of the package goes through here.

A file is written to a temporary name in the destination folder and renamed into place
only when it is complete, so an error (or Ctrl-C) part-way leaves nothing half-written.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from ._validation import RollerbladerError


@contextmanager
def atomic_output(path: str | Path, what: str = "output") -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) for writers that take a file name;
    renamed to ``path`` when the block ends normally, deleted when it raises.

    Raises
    ------
    RollerbladerError
        If the destination folder does not exist.
    """
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise RollerbladerError(f"{what} {str(p)!r}: folder {str(folder)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=p.suffix or ".tmp", dir=folder)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, p)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def atomic_write(path: str | Path, write: Callable[[IO[str]], None], what: str = "output",
                 newline: str | None = None) -> Path:
    """Write a text file with ``write(handle)``, whole or not at all; returns the path."""
    with atomic_output(path, what) as tmp, open(tmp, "w", newline=newline) as fh:
        write(fh)
    return Path(path)


def write_text_atomic(path: str | Path, text: str, what: str = "output") -> Path:
    """Write ``text`` to ``path``, whole or not at all."""
    return atomic_write(path, lambda fh: fh.write(text), what)
