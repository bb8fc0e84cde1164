"""Writing files whole or not at all: every output of the package goes through here.

A file is written to a temporary name in the destination folder and renamed into place
only when it is complete, so an error (or Ctrl-C) part-way leaves nothing half-written.

A command with several outputs collects them in an :class:`Outputs` set: every path is
checked before any work is done (folder exists and can be written to, the path is not a
folder, a device or under ``/proc`` or ``/sys``, its extension is one the writer makes,
no two outputs on one path), each output is written to its temporary file, and all are
renamed into place together at the end, so a failure anywhere leaves none of them.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from ._validation import ParameterError, RollerbladerError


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
        # JSON's escapes are TOML's, but not its surrogate pairs (\ud800\udc00) for
        # characters beyond U+FFFF, and TOML also escapes DEL
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if hasattr(v, "item"):  # numpy scalars
        return _toml_value(v.item())
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dumps_toml(data: dict) -> str:
    """TOML text for a table of scalars, lists and sub-tables, which is all the package's
    files need (gaits, robots, calibrations); ``tomllib`` reads it back.

    A sub-table gets a ``[name]`` header, its own sub-tables written inline
    (``gamma = { offset = 0.0 }``), except that a table of tables only (a calibration's
    ``servo``) gets one ``[name.key]`` header per entry.

    Parameters
    ----------
    data : dict
        Keys to scalars (bool, int, float, str, numpy scalars), lists of them, or dicts.

    Returns
    -------
    str
        The TOML text, ending in a newline.
    """
    top = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if not isinstance(v, dict):
            continue
        if v and all(isinstance(vv, dict) for vv in v.values()):
            for kk, vv in v.items():
                top += ["", f"[{k}.{kk}]"] + [f"{a} = {_toml_value(b)}" for a, b in vv.items()]
        else:
            top += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(top).lstrip("\n") + "\n"


def write_toml(path: str | Path, data: dict, what: str = "TOML file") -> Path:
    """Write ``data`` (see :func:`dumps_toml`) to ``path``, whole or not at all."""
    return write_text_atomic(path, dumps_toml(data), what)


# -- a command's set of outputs -------------------------------------------------------------
STDOUT = "-"
_SYSTEM_TREES = ("/proc", "/sys")


@dataclass
class _Output:
    flag: str
    target: str  # as the user gave it ("-" for standard output)
    temp: Path | None  # None for an output the command writes itself (``direct``)
    resolved: Path | None  # None for standard output


class Outputs:
    """The output files of one command: checked before the work, written all or none.

    Use as a context manager::

        with Outputs() as outs:
            csv = outs.add("--out", args.out, (".csv",), stdout=True)
            plot = outs.add("--plot", args.plot, (".png", ".svg", ".pdf"))
            ...                         # the work; then write each output to its path:
            result.to_csv(csv)          # (a temporary file beside the real one)
        print(outs.report())            # after the block: all renamed into place

    :meth:`add` checks the path at once and reserves its temporary file (which proves
    the folder can be written to). When the block ends normally every temporary file is
    renamed to its real name (standard output: copied there); when it raises, every
    temporary file is deleted, so no output of a failed command remains.

    An output that must exist while the command still runs (the camera calibration of
    ``servo emulate --world``, which ``servo follow`` reads meanwhile) is added with
    ``direct=True``: checked like the others, but the command writes it itself, whole
    (with :func:`write_text_atomic` or the like), and the set never renames anything over
    it nor deletes it.
    """

    def __init__(self) -> None:
        self._items: list[_Output] = []
        self._later: list[str] = []
        self.written: list[tuple[str, str]] = []

    def later(self, message: str) -> None:
        """Print ``message`` (e.g. "wrote x.csv (...)") once the outputs are in place, on
        standard output, or on standard error when an output goes to standard output."""
        self._later.append(message)

    # -- building the set -------------------------------------------------------------
    def add(self, flag: str, path: str | Path | None, extensions: Sequence[str] = (), *,
            stdout: bool = False, inputs: Sequence[str | Path] = (),
            kind: str = "file", direct: bool = False) -> Path | None:
        """Check one output and reserve its temporary file.

        Parameters
        ----------
        flag : str
            The option that named it (``--out``), used in messages.
        path : str, Path or None
            Where the user wants it; None: this output is not wanted (returns None).
        extensions : sequence of str
            The file name endings the writer makes (``(".png", ".svg")``); empty: any.
        stdout : bool
            Whether ``-`` (standard output) is allowed for this output.
        inputs : sequence of str or Path
            Files the command reads, which an output must not overwrite.
        kind : str
            What the output is, for messages ("video file": "a video file name ending
            in .mp4 or ...").
        direct : bool
            The command writes this output itself, atomically, at the real path (which
            is returned): checked only, never renamed over nor deleted by the set.

        Returns
        -------
        Path or None
            The temporary path to write the output to (with ``direct``: the real path).

        Raises
        ------
        ParameterError
            The path cannot be written, or is wrong for this output; naming ``flag``.
        """
        if path is None:
            return None
        text = str(path)
        exts = tuple(e.lower() for e in extensions)
        if text == STDOUT:
            if not stdout or direct:
                raise ParameterError(flag, text, "a file name (standard output, '-', is not "
                                     "possible for this output)")
            if any(o.resolved is None for o in self._items):
                other = next(o.flag for o in self._items if o.resolved is None)
                raise ParameterError(flag, text, f"a file name ({other} already writes to "
                                     "standard output)")
            suffix = exts[0] if exts else ".txt"
            temp = reserve_temp(Path(tempfile.gettempdir()) / f"rollerblader-stdout{suffix}")
            self._items.append(_Output(flag, text, temp, None))
            return temp
        if not text or text.endswith(("/", os.sep)):
            raise ParameterError(flag, text, "a file name")
        p = Path(text).expanduser()
        if exts and p.suffix.lower() not in exts:
            raise ParameterError(flag, text, f"a {kind} name ending in {', '.join(exts)}"
                                 + (" (or - for standard output)" if stdout else ""))
        resolved = p.resolve()
        for tree in _SYSTEM_TREES:
            if resolved.is_relative_to(tree):
                raise ParameterError(flag, text, f"a path outside {tree} (that is the "
                                     "kernel's, not a place for files)")
        if resolved.is_dir():
            raise ParameterError(flag, text, "a file name, not an existing folder")
        if resolved.exists() and not resolved.is_file():
            raise ParameterError(flag, text, "a regular file, not a device or pipe"
                                 + (" (- writes to standard output)" if stdout else ""))
        folder = resolved.parent
        if not folder.exists():
            raise ParameterError(flag, text, f"a path in an existing folder ({str(p.parent)!r}"
                                 " does not exist)")
        if not folder.is_dir():
            raise ParameterError(flag, text, f"a path in a folder ({str(p.parent)!r} is not "
                                 "one)")
        for o in self._items:
            if o.resolved == resolved:
                raise ParameterError(flag, text, f"a path different from {o.flag} "
                                     f"{o.target!r} (both would write the same file)")
        for src in inputs:
            if src is not None and str(src) != STDOUT and Path(src).resolve() == resolved:
                raise ParameterError(flag, text, f"a path different from the input "
                                     f"{str(src)!r} (it would be overwritten)")
        try:
            temp = reserve_temp(resolved)
        except OSError as exc:
            raise ParameterError(flag, text, "a path in a folder that can be written to "
                                 f"({exc.strerror or exc})") from None
        if direct:  # the check is done: the command writes the real file itself
            temp.unlink(missing_ok=True)
            self._items.append(_Output(flag, text, None, resolved))
            return resolved
        self._items.append(_Output(flag, text, temp, resolved))
        return temp

    def path(self, flag: str) -> Path | None:
        """The temporary path reserved for ``flag`` (None if that output is not wanted;
        the real path for a ``direct`` output)."""
        for o in self._items:
            if o.flag == flag:
                return o.resolved if o.temp is None else o.temp
        return None

    def __contains__(self, flag: str) -> bool:
        return any(o.flag == flag for o in self._items)

    @property
    def uses_stdout(self) -> bool:
        """Whether one output goes (or went) to standard output (then messages go to
        standard error)."""
        return any(o.resolved is None for o in self._items) or \
            any(p == STDOUT for _, p in self.written)

    # -- finishing ----------------------------------------------------------------------
    def commit(self) -> list[tuple[str, str]]:
        """Rename every temporary file into place (standard output: copy it there).

        Returns
        -------
        list of (flag, path)
            What was written, in the order the outputs were added.
        """
        items = [o for o in self._items if o.temp is not None]  # ``direct`` ones are written
        self._items = []
        try:
            for o in items:
                if o.resolved is None:
                    with open(o.temp, "rb") as fh:
                        sys.stdout.flush()
                        shutil.copyfileobj(fh, sys.stdout.buffer)
                        sys.stdout.buffer.flush()
                    o.temp.unlink(missing_ok=True)
                else:
                    os.replace(o.temp, o.resolved)
                self.written.append((o.flag, o.target))
        except BaseException:
            for o in items:
                o.temp.unlink(missing_ok=True)
            raise
        return list(self.written)

    def discard(self) -> None:
        """Delete every temporary file; nothing of this set is written (a ``direct``
        output, which the command wrote itself, whole, stays)."""
        for o in self._items:
            if o.temp is not None:
                o.temp.unlink(missing_ok=True)
        self._items = []

    def __enter__(self) -> Outputs:
        return self

    def finish(self) -> None:
        """:meth:`commit`, then print the :meth:`later` messages."""
        stream = sys.stderr if self.uses_stdout else sys.stdout
        self.commit()
        messages, self._later = self._later, []
        for message in messages:
            print(message, file=stream)

    def __exit__(self, exc_type, *_exc_info) -> None:
        if exc_type is None:
            try:
                self.finish()
            except BaseException:  # e.g. Ctrl-C before the renames: none of them
                self.discard()
                raise
        else:
            self.discard()
            self._later = []

    def report(self, labels: dict[str, str] | None = None) -> str:
        """``wrote <label> <path>`` lines of what was written (labels by flag)."""
        labels = labels or {}
        width = max((len(labels.get(f, f.lstrip("-"))) for f, _ in self.written), default=0)
        return "\n".join(f"wrote {labels.get(f, f.lstrip('-')):<{width}} "
                         f"{'standard output' if p == STDOUT else p}"
                         for f, p in self.written)
