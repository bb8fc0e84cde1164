"""Where a run's samples go as they are made: kept in memory (all, or every k-th), and
streamed to any number of sinks, such as a trajectory CSV being written.

A run hands its samples over one window (a gait cycle) at a time as a
:class:`SampleChunk`, so a run of any length needs memory for one cycle's samples plus
whatever the sinks keep. Running figures that the summary needs over every sample
(extremes of the energy, the largest constraint residual) are accumulated here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import IO, Protocol

import numpy as np

from ..trajectory import CSV_HEADER, write_csv_rows

# Columns after the seventeen of the trajectory CSV, in this order (docs/results.md).
EXTRA_COLUMNS = ("p1", "p2", "p3", "energy", "residual")


@dataclass(frozen=True)
class SampleChunk:
    """Consecutive samples of a run.

    Attributes
    ----------
    t : ndarray (n,)
        Times [s].
    q, qdot : ndarray (n, 7)
        Configuration and its rate [m, rad, m/s, rad/s].
    momenta : ndarray (n, 3)
        Generalised momenta along the model's basis of S_q (NaN past its dimension).
    energy : ndarray (n,)
        Kinetic energy [J].
    residual : ndarray (n,)
        Largest constraint violation over the blades down [m/s].
    contacts : ndarray of bool (n, 2)
        Whether each blade is down.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    momenta: np.ndarray
    energy: np.ndarray
    residual: np.ndarray
    contacts: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def table(self) -> np.ndarray:
        """The samples as the rows of the trajectory CSV (columns ``CSV_HEADER`` then
        ``EXTRA_COLUMNS``)."""
        return np.column_stack([self.t, self.q, self.qdot, self.contacts.astype(float),
                                self.momenta, self.energy, self.residual])

    @staticmethod
    def from_table(rows: np.ndarray) -> SampleChunk:
        """The inverse of :meth:`table`.

        Parameters
        ----------
        rows : ndarray (n, 22)
            Rows with the columns of ``CSV_HEADER`` then ``EXTRA_COLUMNS``.
        """
        rows = np.asarray(rows, dtype=float)
        return SampleChunk(rows[:, 0].copy(), rows[:, 1:8].copy(), rows[:, 8:15].copy(),
                           rows[:, 17:20].copy(), rows[:, 20].copy(), rows[:, 21].copy(),
                           rows[:, 15:17] > 0.5)

    @staticmethod
    def concatenate(chunks: list[SampleChunk]) -> SampleChunk:
        """One chunk of all the samples of ``chunks``, in order.

        Parameters
        ----------
        chunks : list of SampleChunk
            The chunks, in order.
        """
        if not chunks:
            return SampleChunk(np.empty(0), np.empty((0, 7)), np.empty((0, 7)),
                               np.empty((0, 3)), np.empty(0), np.empty(0),
                               np.empty((0, 2), dtype=bool))
        return SampleChunk(*(np.concatenate([getattr(c, f) for c in chunks])
                             for f in ("t", "q", "qdot", "momenta", "energy", "residual",
                                       "contacts")))


class SampleSink(Protocol):
    """Anything that takes a run's samples as they are made."""

    def write(self, chunk: SampleChunk) -> None:
        """Take the next samples (in time order).

        Parameters
        ----------
        chunk : SampleChunk
            The next samples.
        """


class CsvSink:
    """Write samples to an open text file as trajectory CSV rows, header first.

    The file's atomicity (a temporary file renamed when the whole run succeeded) is the
    caller's: see :mod:`rollerblader._io`.

    Parameters
    ----------
    fh : text file
        Open for writing (``newline=""``).
    meta : dict, optional
        Written first as ``# key: value`` comment lines.
    """

    def __init__(self, fh: IO[str], meta: dict[str, str] | None = None):
        self._fh = fh
        for k, v in (meta or {}).items():
            fh.write(f"# {k}: {v}\n")
        fh.write(",".join(CSV_HEADER + EXTRA_COLUMNS) + "\n")

    def write(self, chunk: SampleChunk) -> None:
        """Append the chunk's samples to the CSV file.

        Parameters
        ----------
        chunk : SampleChunk
            The next samples, in time order.
        """
        write_csv_rows(self._fh, chunk.table())


class Keeper:
    """What a result keeps of its samples: all of them, or every ``stride``-th one (and
    always the last), plus the running extremes over all.

    Parameters
    ----------
    total : int
        Number of samples the run will make.
    max_samples : int or None
        Keep at most about this many (None: keep all).
    """

    def __init__(self, total: int, max_samples: int | None):
        self.total = total
        self.stride = 1 if not max_samples or total <= max_samples else \
            math.ceil((total - 1) / (max_samples - 1))
        self._chunks: list[SampleChunk] = []
        self._table: np.ndarray | None = None  # the thinned samples, as table() rows
        self._n_kept = 0
        self._seen = 0
        self.energy_min = math.inf
        self.energy_max = -math.inf
        self.residual_max = 0.0

    def write(self, chunk: SampleChunk) -> None:
        """Keep the samples the result holds (all, or every ``stride``-th and the last) and
        update the running extremes of energy and residual.

        Parameters
        ----------
        chunk : SampleChunk
            The next samples, in time order.
        """
        n = len(chunk)
        if n == 0:
            return
        self.energy_min = min(self.energy_min, float(np.min(chunk.energy)))
        self.energy_max = max(self.energy_max, float(np.max(chunk.energy)))
        res = chunk.residual[np.isfinite(chunk.residual)]
        if res.size:
            self.residual_max = max(self.residual_max, float(res.max()))
        index = self._seen + np.arange(n)
        self._seen += n
        if self.stride == 1:
            self._chunks.append(chunk)
            return
        keep = (index % self.stride == 0) | (index == self.total - 1)
        if keep.any():
            # thinned samples go into one preallocated table (no per-chunk objects)
            rows = chunk.table()[keep]
            if self._table is None:
                self._table = np.empty((self.total // self.stride + 2, rows.shape[1]))
            self._table[self._n_kept:self._n_kept + len(rows)] = rows
            self._n_kept += len(rows)

    def kept(self) -> SampleChunk:
        """The samples kept, as one chunk."""
        if self.stride == 1:
            return SampleChunk.concatenate(self._chunks)
        return SampleChunk.from_table(self._table[:self._n_kept])
