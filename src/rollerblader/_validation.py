"""Input checking at the boundary, in one place.

Every public constructor (robot, gait, options) validates its fields here, once, so the
numerical code inside can trust its inputs. Errors name the field, the value received and
what is allowed, e.g. ``robot.M: got -1.0, expected a finite number > 0``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any


class RollerbladerError(ValueError):
    """Base class of the errors this package raises for bad input or impossible requests."""


class ParameterError(RollerbladerError):
    """A field of a robot, gait or option has a value outside its allowed range."""

    def __init__(self, field: str, value: Any, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: got {value!r}, expected {allowed}")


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
    """Refuse unknown keys (typos) and missing required keys of a TOML table."""
    for key in table:
        if key not in allowed:
            raise ParameterError(f"{where}.{key}", table[key],
                                 f"one of the known fields {sorted(allowed)}")
    for key in required:
        if key not in table:
            raise ParameterError(f"{where}.{key}", None, "this field to be present")


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Read a TOML file, turning I/O and syntax problems into one-line errors."""
    p = Path(path)
    if not p.is_file():
        raise RollerbladerError(f"{what} file {str(p)!r}: no such file")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise RollerbladerError(f"{what} file {str(p)!r}: not valid TOML ({exc})") from None
