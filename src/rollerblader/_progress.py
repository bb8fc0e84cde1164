"""One progress bar for every long job of the package (simulations, batches, videos).

On a terminal the bar is tqdm's, on standard error, and appears only once the job has run
for ``delay`` seconds, so short jobs print nothing. When standard error is not a terminal
(a log file, a pipe) and the bar was asked for only on a terminal (``show=None``, what the
commands ask for), it becomes plain lines instead, never a ``\r``: one every
:data:`LINE_EVERY` seconds of a job that runs that long, and one when it ends.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import Any

DELAY = 0.5  # seconds before a bar appears
LINE_EVERY = 10.0  # seconds between two plain progress lines (standard error not a terminal)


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


class _LineBar(_NoBar):
    """Progress as plain lines on standard error (no ``\r``), for logs and pipes: a line
    ``desc: n/total unit, t s`` at most every ``every`` seconds once the job has run that
    long, and a last one when it ends if any was printed."""

    def __init__(self, total: float | None, desc: str, unit: str, every: float,
                 iterable: Iterable | None = None, seconds: bool = False):
        self.total, self.desc, self.unit, self.every = total, desc, unit, every
        self.iterable, self.seconds = iterable, seconds
        self.n = 0
        self.postfix = ""
        self.t0 = self.last = time.monotonic()
        self.lines = 0

    def _line(self, now: float, done: bool = False) -> None:
        fmt = "{:.2f}" if self.seconds else "{:g}"
        count = fmt.format(self.n) + ("" if self.total is None else
                                      "/" + fmt.format(self.total))
        print(f"{self.desc}: {'done, ' if done else ''}{count} {self.unit}, "
              f"{now - self.t0:.0f} s" + (f" ({self.postfix})" if self.postfix else ""),
              file=sys.stderr, flush=True)
        self.last = now
        self.lines += 1

    def update(self, n: float = 1) -> None:
        """Count ``n`` more units done; print a line if one is due."""
        self.n += n
        now = time.monotonic()
        if now - self.last >= self.every:
            self._line(now)

    def set_postfix_str(self, text: str = "", *args: Any, **kwargs: Any) -> None:
        """Text shown after the count on the next line."""
        self.postfix = str(text)

    def close(self) -> None:
        """The last line (only if the job was long enough to print one before)."""
        if self.lines:
            self._line(time.monotonic(), done=True)
            self.lines = 0

    def __iter__(self) -> Iterator:
        for item in self.iterable or ():
            yield item
            self.update(1)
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
        standard error is not a terminal. None: show it on a terminal, and plain lines
        (every :data:`LINE_EVERY` seconds, no ``\r``) when it is not one.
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
    if show is False:
        return iterable if iterable is not None else _NoBar()
    if show is None and not sys.stderr.isatty():
        return _LineBar(total, desc, unit, LINE_EVERY, iterable, seconds)
    from tqdm import tqdm

    fmt = ("{l_bar}{bar}| {n:.2f}/{total:.2f} " + unit + " [{elapsed}<{remaining}]"
           if seconds and total is not None else None)
    return tqdm(iterable, total=total, desc=desc, unit=unit, leave=False, delay=delay,
                file=sys.stderr, dynamic_ncols=True, bar_format=fmt)
