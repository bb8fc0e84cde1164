"""Experiment files: a tracked (or simulated) path as ``t, x, y, theta`` with metadata.

File layout (what :func:`write_experiment` produces)::

    # format: rollerblader.experiment
    # frame_rate: 10
    # calibration: camera; 266.7 px/m at the image centre
    # marker_side: 0.08
    t,x,y,theta,frame
    0,0.512,0.204,0.0312,0
    0.1,0.514,0.203,0.0320,1
    ...

Units: s, m, rad; ``theta`` is unwrapped (continuous, no jump at +-pi). Metadata are
``# key: value`` lines before the header, or a side file ``NAME.meta.json`` /
``NAME.meta.toml`` next to ``NAME.csv`` (the header lines win where both give a key).

:func:`read_experiment` takes the real world's mess: rows with missing values (dropped
frames) are left out and counted, a truncated last line is ignored, times may be unevenly
spaced, angles may be wrapped to (-pi, pi] or in degrees, lengths in mm or cm (say so with
``# angle_unit: deg`` / ``# length_unit: mm``, or in the header as ``theta [deg]``),
columns may be separated by commas, semicolons or tabs, and a Trajectory CSV of the
simulator reads as well. Anything it cannot use is a one-line error naming the line.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write
from .._validation import ParameterError, RollerbladerError, read_text, read_toml, show

FORMAT = "rollerblader.experiment"
REQUIRED = ("t", "x", "y", "theta")
ALIASES = {"time": "t", "timestamp": "t", "heading": "theta", "yaw": "theta"}
LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
TIME_UNITS = {"s": 1.0, "ms": 0.001}
MISSING = {"", "nan", "na", "n/a", "none", "null", "-", "?"}


@dataclass(frozen=True, eq=False)
class Experiment:
    """A planar path: times and poses, plus what is known about how they were measured.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Increasing sample times [s], possibly unevenly spaced.
    x, y : ndarray, shape (n,)
        Position of the platform centre on the floor [m].
    theta : ndarray, shape (n,)
        Heading [rad], unwrapped.
    meta : dict of str to str
        Metadata (frame rate, calibration, marker, source, ...).
    extra : dict of str to ndarray
        Further columns (``frame``, ``visible``, a simulation's shape columns, ...).
    dropped : int
        Rows left out when reading (missing values, duplicates, a truncated last line).
    source : str
        Where it was read from.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    meta: dict[str, str] = field(default_factory=dict)
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    dropped: int = 0
    source: str = ""

    def __post_init__(self) -> None:
        arrs = []
        for name in REQUIRED:
            a = np.array(getattr(self, name), dtype=float).ravel()
            a.setflags(write=False)
            arrs.append(a)
            object.__setattr__(self, name, a)
        n = arrs[0].size
        if any(a.size != n for a in arrs):
            raise RollerbladerError("experiment: t, x, y and theta differ in length "
                                    f"({[a.size for a in arrs]})")
        if n < 2:
            raise RollerbladerError(f"experiment{self._where()}: {n} usable sample(s); at "
                                    "least 2 are needed")
        if not all(np.all(np.isfinite(a)) for a in arrs):
            raise RollerbladerError(f"experiment{self._where()}: non-finite values")
        if np.any(np.diff(arrs[0]) <= 0):
            k = int(np.argmax(np.diff(arrs[0]) <= 0))
            raise RollerbladerError(f"experiment{self._where()}: times must increase "
                                    f"(sample {k + 1} at {arrs[0][k + 1]!r} s follows "
                                    f"{arrs[0][k]!r} s)")
        extra = {}
        for k, v in self.extra.items():
            a = np.array(v, dtype=float).ravel()
            if a.size != n:
                raise RollerbladerError(f"experiment: column {k!r} has {a.size} values, "
                                        f"t has {n}")
            a.setflags(write=False)
            extra[k] = a
        object.__setattr__(self, "extra", extra)
        object.__setattr__(self, "meta", {str(k): str(v) for k, v in self.meta.items()})

    def _where(self) -> str:
        return f" {self.source!r}" if self.source else ""

    def __len__(self) -> int:
        return self.t.size

    # -- derived -------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def sample_interval(self) -> float:
        """Median time between samples [s]."""
        return float(np.median(np.diff(self.t)))

    def gaps(self, factor: float = 1.5) -> list[tuple[float, float]]:
        """Intervals (start, end) [s] longer than ``factor`` times the median interval.

        Parameters
        ----------
        factor : float, optional
            How many median intervals make a gap (default 1.5).
        """
        dt = np.diff(self.t)
        k = np.nonzero(dt > factor * self.sample_interval)[0]
        return [(float(self.t[i]), float(self.t[i + 1])) for i in k]

    @property
    def poses(self) -> np.ndarray:
        """(n, 3) array of (x, y, theta)."""
        return np.column_stack([self.x, self.y, self.theta])

    def at(self, t: Any, *, max_gap: float | None = None) -> np.ndarray:
        """Poses (m, 3) at times ``t`` by linear interpolation [m, rad].

        Times outside the samples, or inside a gap longer than ``max_gap`` [s], give NaN
        (nothing is invented across a long gap).

        Parameters
        ----------
        t : array_like, shape (m,)
            Times [s].
        max_gap : float, optional
            Longest gap to interpolate across [s]; no limit when None.
        """
        tq = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.column_stack([np.interp(tq, self.t, c) for c in (self.x, self.y, self.theta)])
        bad = (tq < self.t[0] - 1e-12) | (tq > self.t[-1] + 1e-12)
        if max_gap is not None:
            i = np.clip(np.searchsorted(self.t, tq), 1, self.t.size - 1)
            span = self.t[i] - self.t[i - 1]
            exact = np.isclose(tq, self.t[i]) | np.isclose(tq, self.t[i - 1])
            bad |= (span > max_gap) & ~exact
        out[bad] = np.nan
        return out

    # -- transformations -----------------------------------------------------------------
    def transformed(self, x0: float, y0: float, phi: float) -> Experiment:
        """The path moved rigidly: rotated by ``phi`` [rad] about the origin, then shifted
        by (x0, y0) [m].

        Parameters
        ----------
        x0, y0 : float
            The shift [m].
        phi : float
            The rotation [rad].
        """
        c, s = math.cos(phi), math.sin(phi)
        return Experiment(self.t, x0 + c * self.x - s * self.y, y0 + s * self.x + c * self.y,
                          self.theta + phi, dict(self.meta), dict(self.extra), self.dropped,
                          self.source)

    def shifted(self, dt: float) -> Experiment:
        """The same samples, ``dt`` [s] later.

        Parameters
        ----------
        dt : float
            How much later [s].
        """
        return Experiment(self.t + dt, self.x, self.y, self.theta, dict(self.meta),
                          dict(self.extra), self.dropped, self.source)

    def select(self, keep: np.ndarray) -> Experiment:
        """The samples where ``keep`` (boolean mask) is true.

        Parameters
        ----------
        keep : numpy.ndarray of bool, shape (n,)
            Which samples to keep.
        """
        keep = np.asarray(keep, dtype=bool)
        return Experiment(self.t[keep], self.x[keep], self.y[keep], self.theta[keep],
                          dict(self.meta), {k: v[keep] for k, v in self.extra.items()},
                          self.dropped, self.source)

    @classmethod
    def from_trajectory(cls, traj: Any, meta: Mapping[str, Any] | None = None) -> Experiment:
        """The (t, x, y, theta) part of a :class:`~rollerblader.trajectory.Trajectory`.

        Parameters
        ----------
        traj : Trajectory
            A simulated trajectory.
        meta : mapping, optional
            Metadata of the experiment.
        """
        t = np.asarray(traj.t, dtype=float)
        q = np.asarray(traj.q, dtype=float)
        # a simulation may repeat the time of a contact event (before / after): keep the
        # later sample of each time
        keep = np.append(np.diff(t) > 0, True)
        t, q = t[keep], q[keep]
        extra = {name: q[:, i] for i, name in enumerate(("gamma1", "d1", "gamma2", "d2"),
                                                         start=3)}
        return cls(t, q[:, 0], q[:, 1], np.unwrap(q[:, 2]), dict(meta or {}), extra)

    # -- files ---------------------------------------------------------------------------
    def to_csv(self, path: str | os.PathLike, *, extra: bool = True) -> None:
        """Write to ``path`` atomically (layout in the module docstring); ``extra`` also
        writes the further columns.

        Parameters
        ----------
        path : str or os.PathLike
            The CSV file.
        extra : bool, optional
            Also write the further columns (default True).
        """
        write_experiment(path, self, extra=extra)


def write_experiment(path: str | os.PathLike, exp: Experiment, *, extra: bool = True) -> None:
    """Write an experiment as CSV with ``# key: value`` metadata lines.

    Parameters
    ----------
    path : str or path
        File to write; written through a temporary file, so a failure leaves none.
    exp : Experiment
        What to write.
    extra : bool
        Also write the further columns (``frame``, ``visible``, ...).
    """
    path = Path(path)
    meta = {"format": FORMAT}
    meta.update(exp.meta)
    meta.setdefault("units", "t [s], x [m], y [m], theta [rad]")
    if np.all(np.abs(np.diff(exp.theta)) < math.pi):
        meta.setdefault("theta", "unwrapped")
    cols = list(REQUIRED) + (list(exp.extra) if extra else [])
    data = np.column_stack([exp.t, exp.x, exp.y, exp.theta]
                           + ([exp.extra[k] for k in exp.extra] if extra else []))
    buf = io.StringIO()
    for k, v in meta.items():
        key = re.sub(r"[\s:]+", "_", str(k).strip())
        buf.write(f"# {key}: {' '.join(str(v).split())}\n")
    buf.write(",".join(cols) + "\n")
    fmt = ["%.9g"] * len(cols)
    for i, c in enumerate(cols):
        if c == "frame":
            fmt[i] = "%d"
    np.savetxt(buf, data, delimiter=",", fmt=fmt)
    atomic_write(path, lambda fh: fh.write(buf.getvalue()), "experiment CSV", newline="")


def side_file(path: str | os.PathLike) -> Path | None:
    """The metadata side file of an experiment CSV, if there is one.

    Parameters
    ----------
    path : str or os.PathLike
        The experiment CSV.
    """
    p = Path(path)
    for suffix in (".meta.json", ".meta.toml"):
        cand = p.with_name(p.stem + suffix)
        if cand.is_file():
            return cand
    return None


def _read_side(p: Path) -> dict[str, str]:
    if p.suffix == ".toml":
        data = read_toml(p, "metadata")
    else:
        try:
            data = json.loads(p.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise RollerbladerError(f"metadata file {str(p)!r}: not valid JSON ({exc})") \
                from None
    if not isinstance(data, dict):
        raise RollerbladerError(f"metadata file {str(p)!r}: expected a table of key: value")
    return {str(k): (json.dumps(v) if isinstance(v, (dict, list)) else str(v))
            for k, v in data.items()}


_UNIT_RE = re.compile(r"^\s*([^\[\(]*?)\s*(?:[\[\(]\s*([^\]\)]*?)\s*[\]\)])?\s*$")


def _unit(kind: str, name: str, table: dict[str, float]) -> float:
    key = name.strip().lower()
    key = {"degree": "deg", "degrees": "deg", "radian": "rad", "radians": "rad",
           "metre": "m", "meter": "m", "metres": "m", "meters": "m", "sec": "s",
           "seconds": "s"}.get(key, key)
    if key not in table:
        raise ParameterError(f"{kind}_unit", name, f"one of {sorted(table)}")
    return table[key]


def _unwrap_if_wrapped(theta: np.ndarray, meta: dict[str, str]) -> np.ndarray:
    """Unwrap theta if it was written wrapped (all values within one turn, with jumps of
    more than pi between samples). A file that says it is unwrapped, or whose values span
    more than a turn, is left alone: a real turn of more than pi across a long gap must not
    be undone."""
    if meta.get("theta", "").strip().lower().startswith("unwrapped"):
        return theta
    if np.ptp(theta) > 2.0 * math.pi + 1e-6:
        return theta
    return np.unwrap(theta)


def read_experiment(path: str | os.PathLike, *, angle_unit: str | None = None,
                    length_unit: str | None = None, time_unit: str | None = None,
                    meta_file: str | os.PathLike | None = None) -> Experiment:
    """Read an experiment (or any t, x, y, theta) CSV; see the module docstring.

    Parameters
    ----------
    path : str or path
        The CSV file.
    angle_unit, length_unit, time_unit : str, optional
        Units of theta (``rad``/``deg``), x and y (``m``/``cm``/``mm``) and t
        (``s``/``ms``), overriding the file's metadata.
    meta_file : str or path, optional
        Metadata side file; by default ``NAME.meta.json`` or ``NAME.meta.toml`` if present.

    Returns
    -------
    Experiment
        In s, m and rad, theta unwrapped; ``dropped`` counts the rows left out and
        ``meta['read_notes']`` says why.
    """
    p = Path(path)
    where = f"experiment file {str(p)!r}"
    text = read_text(p, "experiment", "CSV text with a header line naming t,x,y,theta")
    meta: dict[str, str] = {}
    side = Path(meta_file) if meta_file is not None else side_file(p)
    if side is not None:
        if not side.is_file():
            raise RollerbladerError(f"metadata file {str(side)!r}: no such file")
        meta.update(_read_side(side))
    lines = text.splitlines()
    body: list[tuple[int, str]] = []
    for no, line in enumerate(lines, start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = re.match(r"#\s*([^:]+?)\s*:\s*(.*)$", s)
            if m and not body:
                meta[m.group(1)] = m.group(2).strip()
            continue
        body.append((no, line))
    if not body:
        raise RollerbladerError(f"{where}: no header line and no data")
    head_no, head = body[0]
    delim = ","
    if "," not in head:
        for d in (";", "\t"):
            if d in head:
                delim = d
                break
        else:
            if len(head.split()) > 1:
                delim = " "
    def split(line: str) -> list[str]:
        if delim == " ":
            return line.split()
        return next(csv.reader([line], delimiter=delim))
    header_raw = [h.strip() for h in split(head)]
    names: list[str] = []
    header_units: dict[str, str] = {}
    for h in header_raw:
        m = _UNIT_RE.match(h)
        base = (m.group(1) if m else h).strip().lower()
        base = ALIASES.get(base, base)
        if m and m.group(2):
            header_units[base] = m.group(2)
        names.append(base)
    try:
        float(header_raw[0])
        numeric = True
    except ValueError:
        numeric = False
    if numeric:
        raise RollerbladerError(f"{where}: line {head_no} is numbers, not a header naming "
                                f"the columns {', '.join(REQUIRED)}")
    missing = [c for c in REQUIRED if c not in names]
    if missing:
        raise RollerbladerError(f"{where}: no column {missing[0]!r} in the header (line "
                                f"{head_no}: {header_raw}); it needs {', '.join(REQUIRED)}")
    dup = {c for c in names if names.count(c) > 1}
    if dup:
        raise RollerbladerError(f"{where}: column {sorted(dup)[0]!r} appears twice")

    def unit(kind: str, col: str, arg: str | None, table: dict[str, float]) -> float:
        choices = []
        if arg is not None:
            return _unit(kind, arg, table)
        if col in header_units:
            choices.append(header_units[col])
        if f"{kind}_unit" in meta:
            choices.append(meta[f"{kind}_unit"])
        factors = {(_unit(kind, c, table)) for c in choices}
        if len(factors) > 1:
            raise RollerbladerError(f"{where}: the header and the metadata give different "
                                    f"{kind} units ({choices})")
        return factors.pop() if factors else 1.0

    ft = unit("time", "t", time_unit, TIME_UNITS)
    fl = {c: unit("length", c, length_unit, LENGTH_UNITS) for c in ("x", "y")}
    fa = unit("angle", "theta", angle_unit, ANGLE_UNITS)

    ncol = len(names)
    rows: list[list[float]] = []
    row_lines: list[int] = []
    notes: list[str] = []
    n_missing = 0
    for k, (no, line) in enumerate(body[1:]):
        fields = [f.strip() for f in split(line)]
        if len(fields) != ncol:
            if k == len(body) - 2 and len(fields) < ncol:
                notes.append(f"truncated last line {no} ignored")
                continue
            raise RollerbladerError(f"{where}: line {no} has {len(fields)} values, the "
                                    f"header has {ncol}")
        vals = []
        missing_here = False
        for name, f in zip(names, fields, strict=True):
            if f.lower() in MISSING:
                vals.append(math.nan)
                if name in REQUIRED:
                    missing_here = True
                continue
            try:
                vals.append(float(f))
            except ValueError:
                if name in REQUIRED:
                    raise RollerbladerError(f"{where}: line {no}, column {name!r}: {f!r} is "
                                            "not a number") from None
                vals.append(math.nan)
        if missing_here or not all(math.isfinite(vals[names.index(c)]) for c in REQUIRED):
            n_missing += 1
            continue
        rows.append(vals)
        row_lines.append(no)
    if n_missing:
        notes.append(f"{n_missing} row(s) with missing values left out")
    if not rows:
        raise RollerbladerError(f"{where}: no row has all of {', '.join(REQUIRED)}")
    data = np.array(rows, dtype=float)
    col = {c: data[:, i] for i, c in enumerate(names)}
    t = col["t"] * ft
    # Repeated times: an exact repeat is dropped; a repeat with the same pose but other
    # columns changed (a simulation writes the states just before and just after a contact
    # event) keeps the later row. A different pose at the same time, or time going
    # backwards, is an error.
    keep = np.ones(t.size, dtype=bool)
    pose_cols = [names.index(c) for c in REQUIRED]
    n_dup = n_event = 0
    last = 0
    for i in range(1, t.size):
        j = last
        if t[i] > t[j]:
            last = i
            continue
        if t[i] == t[j] and np.array_equal(data[i], data[j], equal_nan=True):
            keep[i] = False
            n_dup += 1
            continue
        if t[i] == t[j] and np.allclose(data[i, pose_cols], data[j, pose_cols], rtol=1e-9,
                                        atol=1e-9):
            keep[j] = False
            n_event += 1
            last = i
            continue
        raise RollerbladerError(f"{where}: line {row_lines[i]}: time {show(col['t'][i])} is "
                                f"not after the time {show(col['t'][j])} of line "
                                f"{row_lines[j]}"
                                + (" (and the pose differs)" if t[i] == t[j] else ""))
    if n_dup:
        notes.append(f"{n_dup} repeated row(s) left out")
    if n_event:
        notes.append(f"{n_event} repeated time(s) with the same pose (events) kept once, "
                     "the later row")
    data = data[keep]
    col = {c: data[:, i] for i, c in enumerate(names)}
    theta = _unwrap_if_wrapped(col["theta"] * fa, meta)
    if notes:
        meta["read_notes"] = "; ".join(notes)
    extra = {c: col[c] for c in names if c not in REQUIRED}
    dropped = n_missing + n_dup + sum(1 for n in notes if n.startswith("truncated"))
    return Experiment(col["t"] * ft, col["x"] * fl["x"], col["y"] * fl["y"], theta, meta,
                      extra, dropped, str(p))
