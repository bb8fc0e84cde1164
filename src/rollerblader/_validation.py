"""Input checking at the boundary, in one place.

Every public constructor (robot, gait, options) validates its fields here, once, so the
numerical code inside can trust its inputs. Errors name the field, the value received and
what is allowed, e.g. ``robot.M: got -1.0, expected a finite number > 0``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any


class RollerbladerError(ValueError):
    """Base class of the errors this package raises for bad input or impossible requests."""


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()
"""The ``value`` of a :class:`ParameterError` for a field that was not given."""


def show(value: Any) -> str:
    """``value`` as a user writes it: plain numbers (``1.5``, ``nan``, not
    ``np.float64(1.5)``), ``true``/``false``, quoted text, lists of those; other objects
    by their kind ("a table", "a SinusoidalLeg")."""
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # numpy scalars
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, Path):
        return repr(str(value))
    if isinstance(value, Mapping):
        return "a table" + (f" (keys {', '.join(map(str, value))})" if value else " (empty)")
    if hasattr(value, "tolist") and hasattr(value, "shape"):  # numpy arrays
        if getattr(value, "size", 0) > 12:
            return f"an array of shape {tuple(value.shape)}"
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        if len(value) > 12:
            return f"a list of {len(value)} values"
        return "[" + ", ".join(show(v) for v in value) + "]"
    if value is None or value is MISSING:
        return "nothing"
    return "a " + type(value).__name__


class ParameterError(RollerbladerError):
    """A field of a robot, gait or option has a value outside its allowed range.

    Parameters
    ----------
    field : str
        The field as the user names it (``robot.M``, ``gait.left.gamma``, ``--cycles``).
    value : object
        What was given; :data:`MISSING` (or None) for a field that was not given.
    allowed : str
        What is allowed, e.g. "a finite number > 0".

    Notes
    -----
    The message reads ``robot.M: got -1.0, expected a finite number > 0`` (values shown
    by :func:`show`), or ``gait.left: missing, expected a table`` for a missing field.
    """

    def __init__(self, field: str, value: Any, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(self._text())

    def _text(self) -> str:
        got = "missing" if self.value is None or self.value is MISSING \
            else f"got {show(self.value)}"
        return _one_line(f"{self.field}: {got}, expected {self.allowed}")

    def renamed(self, field: str) -> ParameterError:
        """The same error with the field named ``field`` (e.g. an API field as its
        command-line flag).

        Parameters
        ----------
        field : str
            The new name, e.g. ``"--cycles"``.
        """
        return ParameterError(field, self.value, self.allowed)


def translate(error: ParameterError, names: Mapping[str, str]) -> ParameterError:
    """``error`` with its field renamed by ``names`` (API field -> the user's name for it,
    e.g. ``{"options.rtol": "--rtol"}``); unchanged if the field is not in ``names``."""
    return error.renamed(names[error.field]) if error.field in names else error


@contextmanager
def user_names(names: Mapping[str, str]) -> Iterator[None]:
    """Inside the block, a :class:`ParameterError` about a field of ``names`` is re-raised
    naming it as the user does (the CLI's flags), so the CLI does not re-check bounds."""
    try:
        yield
    except ParameterError as exc:
        if exc.field in names:
            raise translate(exc, names) from None
        raise


def check_fields(obj: Any, prefix: str,
                 bounds: Mapping[str, tuple[float | None, float | None]],
                 open_low: frozenset[str] | set[str] = frozenset()) -> None:
    """Check and convert the float fields of a frozen dataclass in ``__post_init__``.

    Parameters
    ----------
    obj : dataclass instance
        The object being built; each field of ``bounds`` is replaced by its float value.
    prefix : str
        Prefix of the field names in messages (``"effects"`` gives ``effects.noise``).
    bounds : mapping of str to (low, high)
        Closed bounds of each field (None: unbounded) [the field's unit].
    open_low : set of str
        Fields whose lower bound is excluded (``> low``).
    """
    for name, (low, high) in bounds.items():
        value = finite(f"{prefix}.{name}", getattr(obj, name), low=low, high=high,
                       low_open=name in open_low)
        object.__setattr__(obj, name, value)


def finite(field: str, value: Any, *, low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False) -> float:
    """Return ``value`` as a float, or raise :class:`ParameterError` naming ``field``.

    ``low``/``high`` bound the value (closed unless ``*_open``).
    """
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    allowed = "a finite number" + (" " + " and ".join(parts) if parts else "")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(field, value, allowed)
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(field, value, allowed)
    if low is not None and (v < low or (low_open and v == low)):
        raise ParameterError(field, value, allowed)
    if high is not None and (v > high or (high_open and v == high)):
        raise ParameterError(field, value, allowed)
    return v


def check_keys(where: str, table: Mapping[str, Any], allowed: set[str],
               required: set[str] = frozenset()) -> None:
    """Refuse unknown keys (typos) and missing required keys of a TOML table.

    Parameters
    ----------
    where : str
        The table's name in messages (``gait.left``); keys are named ``where.key``.
    table : mapping
        The parsed table.
    allowed, required : set of str
        The keys it may have, and those it must have.
    """
    if not isinstance(table, Mapping):
        raise ParameterError(where, table, "a table")
    for key in table:
        if key not in allowed:
            raise ParameterError(f"{where}.{key}", table[key],
                                 f"one of the known fields {', '.join(sorted(allowed))}")
    for key in sorted(required):
        if key not in table:
            raise ParameterError(f"{where}.{key}", MISSING, "this field to be present")


def _one_line(text: str) -> str:
    """``text`` with its control characters (a newline in a TOML key, say) escaped, so
    that a message stays one line."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                   for c in text)


# First bytes of common binary files, to say what a file that is not text seems to be.
_MAGIC = ((b"\x89PNG", "a PNG image"), (b"\xff\xd8\xff", "a JPEG image"),
          (b"GIF8", "a GIF image"), (b"%PDF", "a PDF document"), (b"PK\x03\x04", "a zip file"),
          (b"\x1f\x8b", "a gzip file"), (b"\x7fELF", "a program"), (b"RIFF", "a RIFF (AVI/WAV) file"),
          (b"\x1aE\xdf\xa3", "a Matroska/WebM video"))


def _kind_of(head: bytes) -> str:
    for magic, kind in _MAGIC:
        if head.startswith(magic):
            return kind
    if head[4:8] == b"ftyp":
        return "an MP4/MOV video"
    return "binary data"


def read_text(path: str | Path, what: str, expected: str) -> str:
    """The text of a UTF-8 file, or a one-line error naming the file and what it should be.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is to the user, e.g. ``"trajectory"`` ("trajectory file 'x.csv': ...").
    expected : str
        What its content should be, e.g. ``"CSV text with a header line t,x,y,theta"``.

    Raises
    ------
    RollerbladerError
        The path does not exist, is a folder, cannot be read, or is not UTF-8 text.
    """
    p = Path(path)
    name = f"{what} file {str(p)!r}"
    if p.is_dir():
        raise RollerbladerError(f"{name}: is a folder, expected a file of {expected}")
    if not p.exists():
        raise RollerbladerError(f"{name}: no such file")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise RollerbladerError(f"{name}: cannot be read ({exc.strerror or exc})") from None
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]  # a byte-order mark, as some spreadsheet programs write
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = None
    if text is None or "\x00" in text:
        raise RollerbladerError(f"{name}: not a text file (it looks like {_kind_of(data[:16])}); "
                                f"expected {expected}")
    return text


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Read a TOML file, turning I/O, encoding and syntax problems into one-line errors.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What it is ("robot", "gait", ...), for messages ("robot file 'r.toml': ...").
    """
    p = Path(path)
    text = read_text(p, what, "TOML text")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RollerbladerError(f"{what} file {str(p)!r}: not valid TOML ({exc})") from None


@contextmanager
def in_file(path: str | Path, what: str) -> Iterator[None]:
    """Inside the block, errors about the fields of a file's content name the file first:
    ``robot file 'r.toml': robot.M: got -1.0, expected ...``."""
    prefix = f"{what} file {str(Path(path))!r}"
    try:
        yield
    except ParameterError as exc:
        if exc.field.startswith(prefix):
            raise
        raise exc.renamed(f"{prefix}: {exc.field}") from None
    except RollerbladerError as exc:
        if str(exc).startswith(prefix):
            raise
        raise RollerbladerError(f"{prefix}: {exc}") from None
    except (TypeError, KeyError, AttributeError) as exc:  # wrong value types in the table
        raise RollerbladerError(f"{prefix}: {exc}") from None
