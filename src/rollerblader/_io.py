"""Writing files whole or not at all: every output of the package goes through here.

A file is written to a temporary name in the destination folder and renamed into place
only when it is complete, so an error (or Ctrl-C) part-way leaves nothing half-written.
"""

from __future__ import annotations

import json
import math
import os
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from ._validation import RollerbladerError


def reserve_temp(path: str | Path, what: str = "output") -> Path:
    """Create an empty temporary file beside ``path`` (same suffix, hidden name) and
    return its path. It is created like any new file (mode 0666 less the umask, unlike
    ``tempfile.mkstemp``'s 0600), so the renamed output has the usual permissions.

    Raises
    ------
    RollerbladerError
        If the destination folder does not exist.
    """
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise RollerbladerError(f"{what} {str(p)!r}: folder {str(folder)!r} does not exist")
    while True:
        tmp = folder / f".{p.stem}.{secrets.token_hex(4)}{p.suffix or '.tmp'}"
        try:
            os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
            return tmp
        except FileExistsError:  # pragma: no cover - 32 random bits
            continue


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
    tmp_path = reserve_temp(p, what)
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


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if hasattr(v, "item"):  # numpy scalars
        return _toml_value(v.item())
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dumps_toml(data: dict) -> str:
    """TOML text for a table of scalars, lists and (one level of) sub-tables, which is all
    the package's files need (gaits, robots, calibrations); ``tomllib`` reads it back."""
    top = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            top += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(top) + "\n"
