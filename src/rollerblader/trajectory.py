"""A trajectory of the robot: what a simulation produces and what plots, hardware and
comparisons consume.

CSV layout (these seventeen columns come first, in this order; scripts depend on them)::

    t,x,y,theta,gamma1,d1,gamma2,d2,xdot,ydot,thetadot,gamma1dot,d1dot,gamma2dot,d2dot,
    contact1,contact2[,more columns]

Units: s, m, rad, m/s, rad/s; contact columns are 1 while the blade is down, 0 while up.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import atomic_write
from ._validation import RollerbladerError, read_text, show
from .frames import body_from_world, world_from_body

Q_NAMES = ("x", "y", "theta", "gamma1", "d1", "gamma2", "d2")
QDOT_NAMES = ("xdot", "ydot", "thetadot", "gamma1dot", "d1dot", "gamma2dot", "d2dot")
CONTACT_NAMES = ("contact1", "contact2")
CSV_HEADER = ("t",) + Q_NAMES + QDOT_NAMES + CONTACT_NAMES


def write_csv_rows(fh, data: np.ndarray) -> None:
    """Write the rows of ``data`` as CSV lines (12 significant digits), the one number
    format of every trajectory file the package writes (the same text as
    ``np.savetxt(fh, data, delimiter=",", fmt="%.12g")``, formatted in one call).

    Parameters
    ----------
    fh : file
        A text file open for writing.
    data : numpy.ndarray, shape (n, m)
        The rows.
    """
    data = np.asarray(data, dtype=float)
    if data.size == 0:
        return
    line = ",".join(["%.12g"] * data.shape[1]) + "\n"
    fh.write((line * data.shape[0]) % tuple(data.ravel().tolist()))


@dataclass
class Trajectory:
    """Sampled motion of the robot.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    q : ndarray, shape (n, 7)
        Configuration (x, y, theta, gamma1, d1, gamma2, d2) [m, rad].
    qdot : ndarray, shape (n, 7)
        Its time derivative [m/s, rad/s].
    contacts : ndarray of bool, shape (n, 2)
        Whether blade 1 (left) and blade 2 (right) are down.
    extra : dict of str to ndarray
        Further labelled columns (momenta, energy, ...), each of shape (n,).
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    contacts: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    def column(self, name: str) -> np.ndarray:
        """One column by its CSV name.

        Parameters
        ----------
        name : str
            The column's name in the CSV header (e.g. ``"x"`` or ``"gamma1"``).
        """
        if name == "t":
            return self.t
        if name in Q_NAMES:
            return self.q[:, Q_NAMES.index(name)]
        if name in QDOT_NAMES:
            return self.qdot[:, QDOT_NAMES.index(name)]
        if name in CONTACT_NAMES:
            return self.contacts[:, CONTACT_NAMES.index(name)]
        if name in self.extra:
            return self.extra[name]
        raise KeyError(f"trajectory has no column {name!r}; it has {self.columns}")

    @property
    def columns(self) -> list[str]:
        return list(CSV_HEADER) + list(self.extra)

    @property
    def body_velocity(self) -> np.ndarray:
        """Body velocity xi = (xi_x, xi_y, xi_theta) at O, body frame [m/s, rad/s]."""
        return body_from_world(self.q[:, 2], self.qdot[:, :3])

    def to_csv(self, path: str | Path, *, meta: dict[str, str] | None = None) -> None:
        """Write the CSV atomically (a failed write leaves no partial file).

        ``meta`` lines are written first as ``# key: value`` comments.

        Parameters
        ----------
        path : str or pathlib.Path
            The CSV file.
        meta : dict of str to str, optional
            Metadata written first, as comments.
        """
        cols = [self.column(c) for c in self.columns]
        data = np.column_stack([np.asarray(c, dtype=float) for c in cols])
        def write(fh):
            for k, v in (meta or {}).items():
                fh.write(f"# {k}: {v}\n")
            fh.write(",".join(self.columns) + "\n")
            write_csv_rows(fh, data)

        atomic_write(path, write, "trajectory CSV", newline="")

    @classmethod
    def from_csv(cls, path: str | Path) -> Trajectory:
        """Read a trajectory CSV written by :meth:`to_csv` (or by hand with the same header).

        Only ``t,x,y,theta`` are required; missing shape, velocity or contact columns are
        filled with NaN (velocities) or zeros (shape) and ``contacts`` with True.

        Parameters
        ----------
        path : str or pathlib.Path
            The CSV file.
        """
        path = Path(path)
        name = f"trajectory file {str(path)!r}"
        text = read_text(path, "trajectory", "CSV text with a header line naming t,x,y,theta")
        lines = [(no, ln) for no, ln in enumerate(text.splitlines(), start=1)
                 if ln.strip() and not ln.lstrip().startswith("#")]
        if not lines:
            raise RollerbladerError(f"{name}: empty (expected a header line t,x,y,theta,... "
                                    "and rows of numbers)")
        header = [h.strip() for h in next(csv.reader([lines[0][1]]))]
        for need in ("t", "x", "y", "theta"):
            if need not in header:
                raise RollerbladerError(f"{name}: the header (line {lines[0][0]}) has no column "
                                        f"{need!r}; it is {','.join(header)[:200]!r}")
        dup = sorted({h for h in header if header.count(h) > 1})
        if dup:
            raise RollerbladerError(f"{name}: column {dup[0]!r} appears twice in the header")
        if len(lines) < 2:
            raise RollerbladerError(f"{name}: a header but no rows of numbers")
        try:  # the fast path; the slow one below only to say what is wrong
            data = np.loadtxt([ln for _, ln in lines[1:]], delimiter=",", ndmin=2,
                              dtype=float)
        except ValueError:
            data = None
        if data is None or data.shape[1] != len(header):
            for no, ln in lines[1:]:
                vals = ln.split(",")
                if len(vals) != len(header):
                    raise RollerbladerError(f"{name}: line {no} has {len(vals)} values, the "
                                            f"header {len(header)}")
                for v in vals:
                    if not _is_number(v):
                        raise RollerbladerError(f"{name}: line {no}: {v.strip()[:40]!r} is not "
                                                "a number")
            raise RollerbladerError(f"{name}: not a table of numbers")  # pragma: no cover
        t = data[:, header.index("t")]
        if not np.all(np.isfinite(t)):
            k = int(np.flatnonzero(~np.isfinite(t))[0])
            raise RollerbladerError(f"{name}: line {lines[k + 1][0]}: time {show(t[k])} is not "
                                    "a finite number")
        if np.any(np.diff(t) < 0):
            k = int(np.flatnonzero(np.diff(t) < 0)[0]) + 1
            raise RollerbladerError(f"{name}: line {lines[k + 1][0]}: time {show(t[k])} is "
                                    f"before the previous one, {show(t[k - 1])} (times must "
                                    "not decrease)")
        col = {h: data[:, i] for i, h in enumerate(header)}
        n = data.shape[0]
        q = np.column_stack([col.get(k, np.zeros(n)) for k in Q_NAMES])
        qdot = np.column_stack([col.get(k, np.full(n, np.nan)) for k in QDOT_NAMES])
        contacts = np.column_stack([col.get(k, np.ones(n)) > 0.5 for k in CONTACT_NAMES])
        extra = {h: col[h] for h in header if h not in CSV_HEADER}
        return cls(col["t"], q, qdot, contacts, extra)


def place(traj: Trajectory, pose, t0: float) -> Trajectory:
    """``traj``, a run that starts at the origin, moved rigidly to start at ``pose`` and
    time ``t0``: every position turned by the pose's heading and shifted by its position,
    every heading increased by it, the world velocities turned with them (the body
    velocity, the shape and the contacts are unchanged; the dynamics do not depend on
    where the robot is, so one cycle simulated from the origin serves at any pose).

    Parameters
    ----------
    traj : Trajectory
        Samples of a run from the origin (x = y = theta = 0 at its start).
    pose : array_like, shape (3,)
        (x [m], y [m], theta [rad]) in the world frame to start from.
    t0 : float
        Start time [s], added to every sample time.

    Returns
    -------
    Trajectory
        A new trajectory (``traj`` is not changed); its extra columns are copied.
    """
    pose = np.asarray(pose, dtype=float)
    q, qd = traj.q.copy(), traj.qdot.copy()
    q[:, :2] = world_from_body(pose[2], traj.q[:, :2]) + pose[:2]
    q[:, 2] += pose[2]
    qd[:, :2] = world_from_body(pose[2], traj.qdot[:, :2])
    return Trajectory(traj.t + t0, q, qd, traj.contacts.copy(), dict(traj.extra))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
