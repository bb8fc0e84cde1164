"""One progress bar for every long job of the package (simulations, batches, videos).

The bar is tqdm's, on standard error, and appears only once the job has run for
``delay`` seconds, so short jobs print nothing. It is disabled automatically when
standard error is not a terminal unless ``show=True`` is asked for explicitly.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any

DELAY = 0.5  # seconds before a bar appears


class _NoBar:
    """What :func:`progress_bar` returns when no bar is shown: accepts the same calls."""

    n = 0

    def update(self, n: float = 1) -> None:
        self.n += n

    def set_postfix_str(self, *args: Any, **kwargs: Any) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> _NoBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def progress_bar(total: float | None, desc: str, unit: str = "it", *,
                 show: bool | None = True, seconds: bool = False,
                 iterable: Iterable | None = None, delay: float = DELAY) -> Any:
    """A progress bar on standard error (tqdm), or a stand-in that does nothing.

    Parameters
    ----------
    total : float or None
        The amount of work [in ``unit``], None when unknown.
    desc : str
        Short label shown before the bar, e.g. ``"simulate gait1"``.
    unit : str
        Unit of ``total`` and of :meth:`update` ("s", "frame", "run", ...).
    show : bool or None
        False: never show a bar. True: show it (after :data:`DELAY` seconds) even when
        standard error is not a terminal. None: show it only on a terminal.
    seconds : bool
        Format the counts with two decimals (for ``unit="s"`` of simulated time).
    iterable : iterable, optional
        Wrap this iterable (``for x in progress_bar(..., iterable=xs)``).
    delay : float
        Seconds before the bar appears [s] (0 for a job already known to be long).

    Returns
    -------
    tqdm or stand-in
        An object with ``update(n)``, ``close()``, ``set_postfix_str(text)`` and use as a
        context manager; iterable when ``iterable`` was given.
    """
    if show is False or (show is None and not sys.stderr.isatty()):
        return iterable if iterable is not None else _NoBar()
    from tqdm import tqdm

    fmt = ("{l_bar}{bar}| {n:.2f}/{total:.2f} " + unit + " [{elapsed}<{remaining}]"
           if seconds and total is not None else None)
    return tqdm(iterable, total=total, desc=desc, unit=unit, leave=False, delay=delay,
                file=sys.stderr, dynamic_ncols=True, bar_format=fmt)
