"""What the Analyse panel's figures share: ``NAME=VALUE`` query items read as numbers, and
a figure that a package function writes to a file returned as PNG bytes.

The sweep plot (:mod:`.sweeps`) and the connection fields (:mod:`.connection`) both draw
with the package's own plotting functions, which write a file: :func:`render_png` gives
them a temporary folder outside the studio's folder and returns the bytes.
"""

from __future__ import annotations

import math
import tempfile
import threading
from collections.abc import Callable, Iterable
from pathlib import Path

from .._validation import ParameterError

# pyplot's figure registry is global: one figure is drawn at a time (the fields or rows
# behind it are computed outside this lock, in parallel)
_DRAW_LOCK = threading.Lock()


def parse_pairs(field: str, items: Iterable[str], key: str = "NAME") -> tuple[
        tuple[str, float], ...]:
    """Query items ``NAME=VALUE`` as (name, value) pairs.

    Parameters
    ----------
    field : str
        The query field, named in the error (``at``).
    items : iterable of str
        The items, each ``NAME=VALUE`` with a finite number VALUE [the named quantity's
        unit].
    key : str, optional
        What the name is called in the message (``PATH`` for a sweep's parameters).

    Returns
    -------
    tuple of (str, float)
        The pairs, in the order given.

    Raises
    ------
    ParameterError
        Naming ``field`` and the item, for an item without ``=``, without a name or whose
        value is not a finite number.
    """
    out = []
    for item in items:
        name, sep, value = item.rpartition("=")
        try:
            v = float(value)
        except ValueError:
            v = math.nan
        if not sep or not name.strip() or not math.isfinite(v):
            raise ParameterError(field, item, f"{key}=VALUE with a finite number VALUE")
        out.append((name.strip(), v))
    return tuple(out)


def render_png(draw: Callable[[Path], object]) -> bytes:
    """The PNG that ``draw(path)`` writes, as bytes, drawn in a temporary folder.

    Slow (a figure takes tens of milliseconds to a second): call it in a worker thread.
    Figures are drawn one at a time (pyplot is not thread-safe).

    Parameters
    ----------
    draw : callable
        Writes a PNG image to the path it is given (a ``.png`` file in a fresh temporary
        folder, outside the studio's folder, removed afterwards).

    Returns
    -------
    bytes
        The PNG file's bytes.
    """
    with tempfile.TemporaryDirectory(prefix="rollerblader-studio-") as tmp:
        out = Path(tmp) / "figure.png"
        with _DRAW_LOCK:
            draw(out)
        return out.read_bytes()
