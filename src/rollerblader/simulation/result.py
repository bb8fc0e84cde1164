"""The result of a simulation: labelled samples, contact events and a summary."""

from __future__ import annotations

import enum
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from ..frames import body_from_world
from ..gaits.gait import Gait
from ..model.robot import Robot
from ..modes import MODES
from ..trajectory import Trajectory


@dataclass(frozen=True)
class ContactChange:
    """One instantaneous event of a run: the start, a touchdown or a liftoff, a join (a
    jump of the prescribed shape rate, e.g. between the segments of a gait sequence, with
    no contact change), or (with friction, docs/slip.md) a blade that starts to slip or
    sticks again. Where several happen at one instant, the law of the instant acts once
    (docs/conventions.md) and the last of them carries its jump: the others log the state
    before it on both sides.

    Attributes
    ----------
    t : float
        Time [s].
    kind : str
        ``"start"``, ``"touchdown"``, ``"liftoff"``, ``"join"``, ``"slip"`` or
        ``"stick"``.
    blade : int or None
        0 (left, blade 1) or 1 (right, blade 2); None for the start.
    mode_before, mode_after : str
        Contact modes (``both``, ``left``, ``right``, ``none``).
    energy_before, energy_after : float
        Kinetic energy just before and just after [J].
    qdot_before, qdot_after : tuple of 7 floats
        Generalised velocities just before and after.
    momenta_before, momenta_after : tuple of floats
        Generalised momenta along the model's basis of S_q of the mode before / after.
    singular : bool
        Whether the event happens at a singular configuration (the velocities after it
        are then the limit t -> t_event+).
    """

    t: float
    kind: str
    blade: int | None
    mode_before: str
    mode_after: str
    energy_before: float
    energy_after: float
    qdot_before: tuple[float, ...]
    qdot_after: tuple[float, ...]
    momenta_before: tuple[float, ...]
    momenta_after: tuple[float, ...]
    singular: bool = False

    @property
    def impulsive(self) -> bool:
        """Whether the kinetic energy jumps (beyond round-off: 1e-12 J + 1e-9 relative)."""
        scale = max(abs(self.energy_before), abs(self.energy_after))
        return abs(self.energy_change) > 1e-12 + 1e-9 * scale

    @property
    def energy_change(self) -> float:
        """energy_after - energy_before [J] (negative: lost)."""
        return self.energy_after - self.energy_before

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["blade"] = None if self.blade is None else ("left", "right")[self.blade]
        d["energy_change"] = self.energy_change
        for k in ("qdot_before", "qdot_after", "momenta_before", "momenta_after"):
            d[k] = [float(v) for v in d[k]]
        return d


class RunStatus(enum.IntEnum):
    """How a run ended; ``label`` is the word the sweep and batch tables use."""

    OK = 0
    INVALID_INPUT = 1  # a robot, gait or option the validators refused
    SINGULAR = 2  # a singular configuration the shape velocities cannot pass
    SOLVER_FAILED = 3  # the integrator could not proceed
    ERROR = 4  # anything else (a bug: please report it)

    @property
    def label(self) -> str:
        return "ok" if self is RunStatus.OK else "failed"


# slip, stick: docs/slip.md; join: a jump of the prescribed shape rate with no contact change
_KINDS = ("start", "touchdown", "liftoff", "slip", "stick", "join")
# Columns of one event in the log: t, a code packing the kind, blade, modes, singular flag
# and the number of momenta before and after (see _pack), energy before, energy after,
# qdot before (7), qdot after (7), momenta before (3), momenta after (3).
_EV_COLS = 4 + 14 + 6
_CODE_BASES = (6, 3, 4, 4, 2, 4, 4)  # kind, blade + 1, modes, singular, momenta counts


def _pack(values) -> float:
    """The small whole numbers ``values`` as one exact float (mixed radix _CODE_BASES)."""
    code, scale = 0, 1
    for v, base in zip(values, _CODE_BASES, strict=True):
        code += int(v) * scale
        scale *= base
    return float(code)


def _unpack(code: float) -> list[int]:
    out, c = [], int(code)
    for base in _CODE_BASES:
        out.append(c % base)
        c //= base
    return out

# Events listed one by one in the JSON summary; past this only their totals are given.
SUMMARY_EVENTS = 10_000
# Segments of a gait sequence listed in the text report (the JSON lists every one).
SUMMARY_SEGMENT_LINES = 20


class EventLog:
    """The start and every contact change of a run, stored compactly (one row of floats
    per event, so that a run of 100,000 cycles keeps its 400,000 events in ~100 MB).

    Behaves as a read-only sequence of :class:`ContactChange`."""

    _BLOCK = 4096  # rows per full storage block: a long log grows by blocks, never copied

    def __init__(self) -> None:
        self._blocks: list[np.ndarray] = [np.empty((16, _EV_COLS))]
        self._n = 0

    def _row(self, i: int) -> np.ndarray:
        b, k = divmod(i, self._BLOCK)
        return self._blocks[b][k]

    def _used(self):
        """(block, rows used in it) for every block."""
        for b, blk in enumerate(self._blocks):
            yield blk, max(0, min(len(blk), self._n - b * self._BLOCK))

    def trim(self) -> None:
        """Release the unused rows of the last block (at the end of a run)."""
        blk, used = list(self._used())[-1]
        self._blocks[-1] = blk[:used].copy()

    def append(self, e: ContactChange) -> None:
        """Add one event (in time order).

        Parameters
        ----------
        e : ContactChange
            The event.
        """
        b, k = divmod(self._n, self._BLOCK)
        if b == len(self._blocks):
            self._blocks.append(np.empty((16, _EV_COLS)))
        last = self._blocks[b]
        if k == len(last):  # a small block: double it, up to a full block
            grown = np.empty((min(2 * len(last), self._BLOCK), _EV_COLS))
            grown[:k] = last[:k]
            self._blocks[b] = last = grown
        row = last[k]
        nb, na = len(e.momenta_before), len(e.momenta_after)
        row[:4] = (e.t, _pack((_KINDS.index(e.kind), 0 if e.blade is None else e.blade + 1,
                               MODES.index(e.mode_before), MODES.index(e.mode_after),
                               e.singular, nb, na)), e.energy_before, e.energy_after)
        row[4:11], row[11:18] = e.qdot_before, e.qdot_after
        row[18:18 + nb] = e.momenta_before
        row[21:21 + na] = e.momenta_after
        self._n += 1

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self._n))]
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError("event index out of range")
        r = self._row(i)
        kind, blade, kb, ka, sing, nb, na = _unpack(r[1])
        return ContactChange(
            float(r[0]), _KINDS[kind], None if blade == 0 else blade - 1, MODES[kb], MODES[ka],
            float(r[2]), float(r[3]), tuple(float(v) for v in r[4:11]),
            tuple(float(v) for v in r[11:18]), tuple(float(v) for v in r[18:18 + nb]),
            tuple(float(v) for v in r[21:21 + na]), bool(sing))

    def __iter__(self):
        return (self[i] for i in range(self._n))

    def energy_change(self, kind: str) -> float:
        """Sum of the energy changes of all events of ``kind`` [J].

        Parameters
        ----------
        kind : str
            Event kind (``"touchdown"``, ``"liftoff"``, ``"start"``).
        """
        k = _KINDS.index(kind)
        total = 0.0
        for blk, used in self._used():
            r = blk[:used]
            sel = r[:, 1].astype(np.int64) % _CODE_BASES[0] == k
            total += float(np.sum(r[sel, 3] - r[sel, 2]))
        return total

    def count(self, kind: str) -> int:
        """Number of events of ``kind``.

        Parameters
        ----------
        kind : str
            Event kind (``"touchdown"``, ``"liftoff"``, ``"start"``).
        """
        k = _KINDS.index(kind)
        return sum(int(np.sum(blk[:used, 1].astype(np.int64) % _CODE_BASES[0] == k))
                   for blk, used in self._used())


@dataclass
class SimResult:
    """What :func:`~rollerblader.simulation.simulate` returns.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times [s]: 0, 1/rate, 2/rate, ... and the final time (every
        ``sample_stride``-th of them when the run kept only some, see ``max_samples``).
    q, qdot : ndarray (n, 7)
        Configuration and its rate (x, y, theta, gamma1, d1, gamma2, d2) [m, rad, m/s,
        rad/s].
    momenta : ndarray (n, 3)
        Generalised momenta along the model's basis of S_q of the current mode (paper
        Eq. 10); NaN past the mode's dimension.
    energy : ndarray (n,)
        Kinetic energy [J].
    residual : ndarray (n,)
        Largest constraint violation |omega_i qdot| over the blades down [m/s].
    contacts : ndarray of bool (n, 2)
        Whether each blade is down.
    event_log : EventLog
        The start and every contact change, in order (also as :attr:`events`).
    cycle_t : ndarray (K,)
        The cycle boundaries t = k T reached, k = 0, 1, ... [s].
    cycle_q : ndarray (K, 3)
        Pose (x, y, theta) at each boundary [m, rad].
    cycle_xi : ndarray (K, 3)
        Body velocity (xi_x, xi_y, xi_theta) just after any contact change at each
        boundary [m/s, rad/s].
    robot, gait : Robot, Gait
        What was simulated.
    formulation : str
        ``"reduced"`` or ``"full"``.
    cycles : float
        Number of gait cycles simulated.
    status : RunStatus
        ``RunStatus.OK`` (0) for a run that finished.
    message : str
        What happened.
    nfev, nsteps, nrejected : int
        Right-hand-side evaluations, accepted and rejected integrator steps.
    sample_stride : int
        1 when every sample was kept, else k: every k-th (and the last) was kept.
    n_samples : int
        Number of samples the run made (all of them went to the run's output sinks).
    extremes : dict
        ``energy_min``, ``energy_max`` [J] and ``residual_max`` [m/s] over all samples.
    options : dict
        The solver options, output rate [Hz] and wall time [s] of the run.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    momenta: np.ndarray
    energy: np.ndarray
    residual: np.ndarray
    contacts: np.ndarray
    event_log: EventLog
    cycle_t: np.ndarray
    cycle_q: np.ndarray
    cycle_xi: np.ndarray
    robot: Robot
    gait: Gait
    formulation: str
    cycles: float
    status: RunStatus = RunStatus.OK
    message: str = "ok"
    nfev: int = 0
    nsteps: int = 0
    nrejected: int = 0
    sample_stride: int = 1
    n_samples: int = 0
    extremes: dict[str, float] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the run finished (status 0)."""
        return self.status == 0

    @property
    def events(self) -> EventLog:
        """The start and every contact change (:class:`ContactChange`), in order."""
        return self.event_log

    # -- views -----------------------------------------------------------------------------
    @property
    def trajectory(self) -> Trajectory:
        """The samples as a :class:`~rollerblader.trajectory.Trajectory`."""
        extra = {"p1": self.momenta[:, 0], "p2": self.momenta[:, 1], "p3": self.momenta[:, 2],
                 "energy": self.energy, "residual": self.residual}
        return Trajectory(self.t, self.q, self.qdot, self.contacts, extra)

    @property
    def body_velocity(self) -> np.ndarray:
        """xi = (xi_x, xi_y, xi_theta) at O in the body frame [m/s, rad/s], (n, 3)."""
        return self.trajectory.body_velocity

    @property
    def start(self) -> ContactChange:
        """The start event (impulsive when the energy jumps from 0)."""
        return self.events[0]

    def to_pandas(self):
        """The samples as a pandas DataFrame indexed by ``t``, one column per CSV column
        (needs pandas: the ``data`` extra)."""
        import pandas as pd

        tr = self.trajectory
        return pd.DataFrame({c: tr.column(c) for c in tr.columns}).set_index("t")

    # -- periodic pattern ------------------------------------------------------------------
    def cycle_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose and body velocity at each cycle boundary t = k T reached: (times (K,),
        poses (K, 3), body velocities (K, 3)); a state at a boundary is the one just after
        any contact change there."""
        return self.cycle_t, self.cycle_q, self.cycle_xi

    def cycle_displacements(self) -> np.ndarray:
        """(dx, dy, dtheta) of each whole cycle, (x, y) in the body frame at the cycle's
        start (x forward, y left) [m, m, rad], shape (K - 1, 3)."""
        poses = self.cycle_q
        return body_from_world(poses[:-1, 2], np.diff(poses, axis=0))

    def periodicity(self, rtol: float = 1e-6) -> dict[str, Any]:
        """Whether and when the motion settled into a periodic pattern.

        Cycle k is settled when the body velocity at its start and its displacement (in
        the body frame of its start) agree with those of every later cycle to ``rtol``
        (relative to their size, plus 1e-9 absolute). Returns ``settled``,
        ``after_cycles`` (the first settled cycle) and the settled
        ``displacement_per_cycle`` (body frame of the cycle start: x forward, y left).

        Parameters
        ----------
        rtol : float, optional
            Relative tolerance of the comparison (default 1e-6).
        """
        K = len(self.cycle_t) - 1
        if K < 2:
            return {"settled": False, "after_cycles": None, "reason": "fewer than two whole "
                    "cycles", "displacement_per_cycle": None}
        rel = self.cycle_displacements()
        sig = np.hstack([self.cycle_xi[:K], rel])  # what must repeat, one row per cycle
        scale = np.abs(sig).max(axis=0) + 1e-12
        ok = np.abs(sig - sig[-1]) <= rtol * scale + 1e-9
        bad = np.nonzero(~ok.all(axis=1))[0]
        settled_from = 0 if len(bad) == 0 else int(bad[-1]) + 1
        if settled_from > K - 2:
            return {"settled": False, "after_cycles": None,
                    "reason": f"cycles still differ after {K} cycles",
                    "displacement_per_cycle": None}
        d = rel[-1]
        return {"settled": True, "after_cycles": settled_from, "reason": None,
                "displacement_per_cycle": {"x": float(d[0]), "y": float(d[1]),
                                           "theta": float(d[2]),
                                           "distance": float(math.hypot(d[0], d[1]))}}

    # -- summary ---------------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """The JSON summary (see ``docs/results.md`` for every key)."""
        x, y, th = (float(v) for v in self.q[-1, :3])
        x0, y0, th0 = (float(v) for v in self.q[0, :3])
        n = self.cycles if self.cycles > 0 else 1.0
        log = self.event_log
        lost = 0.0 - log.energy_change("touchdown")  # +0.0 when none
        start = self.start
        per_cycle = {"x": (x - x0) / n, "y": (y - y0) / n, "theta": (th - th0) / n,
                     "distance": math.hypot(x - x0, y - y0) / n}
        listed = log[:SUMMARY_EVENTS]
        out: dict[str, Any] = {
            "gait": self.gait.name,
            "formulation": self.formulation,
            "plant": self.options.get("plant", "fixed"),
            "cycles": self.cycles,
            "period": self.gait.period,
            "duration": float(self.t[-1] - self.t[0]),
            "robot": self.robot.to_dict(),
            "final_pose": {"x": x, "y": y, "theta": th},
            "displacement_per_cycle": per_cycle,
            "max_constraint_residual": self.extremes["residual_max"],
            "energy": {
                "start_before": start.energy_before,
                "start_after": start.energy_after,
                "impulsive_start": start.impulsive,
                "final": float(self.energy[-1]),
                "min": self.extremes["energy_min"],
                "max": self.extremes["energy_max"],
                "touchdown_loss_total": lost,
                "touchdown_loss_per_cycle": lost / n,
            },
            "periodic": self.periodicity(),
            "events": [e.to_dict() for e in listed],
            "events_total": len(log),
            "status": int(self.status),
            "message": self.message,
            "nfev": self.nfev,
            "nsteps": self.nsteps,
            "samples": self.n_samples,
        }
        segments = getattr(self.gait, "segment_summary", None)  # gait sequences only
        if segments is not None:
            out["segments"] = segments(self)
        return out

    def report(self) -> str:
        """A few lines for the terminal (also ``str(result)``)."""
        s = self.summary()
        fp, dp = s["final_pose"], s["displacement_per_cycle"]
        e = s["energy"]
        lines = [
            f"gait {s['gait']} ({s['formulation']} formulation), {s['cycles']:g} cycle(s) "
            f"of {s['period']:g} s",
            f"final pose      x = {fp['x']:+.6f} m, y = {fp['y']:+.6f} m, "
            f"theta = {fp['theta']:+.6f} rad",
            f"per cycle       dx = {dp['x']:+.6f} m, dy = {dp['y']:+.6f} m, "
            f"dtheta = {dp['theta']:+.6f} rad",
            f"energy          start {e['start_before']:.4g} -> {e['start_after']:.4g} J"
            f"{' (impulsive start)' if e['impulsive_start'] else ''}, "
            f"final {e['final']:.4g} J",
            f"max residual    {s['max_constraint_residual']:.3g} m/s",
        ]
        if e["touchdown_loss_total"]:
            lines.append(f"touchdown loss  {e['touchdown_loss_per_cycle']:.4g} J per cycle")
        per = s["periodic"]
        if per["settled"]:
            d = per["displacement_per_cycle"]
            lines.append(f"periodic        from cycle {per['after_cycles']}: per cycle "
                         f"{d['x']:+.6f} m forward, {d['y']:+.6f} m left, "
                         f"{d['theta']:+.6f} rad (body frame)")
        else:
            lines.append(f"periodic        not settled ({per['reason']})")
        for seg in s.get("segments", [])[:SUMMARY_SEGMENT_LINES]:
            d = seg["displacement"]
            rep = f" pass {seg['repeat'] + 1}" if seg["repeat"] else ""
            lines.append(f"segment[{seg['index']}]{rep}  {seg['gait']} x {seg['cycles']}: "
                         f"dx = {d['x']:+.6f} m, "
                         f"dy = {d['y']:+.6f} m, dtheta = {d['theta']:+.6f} rad"
                         f"{'' if seg['complete'] else ' (cut short)'}")
        if len(s.get("segments", [])) > SUMMARY_SEGMENT_LINES:
            lines.append(f"segments        {len(s['segments'])} in all (the JSON lists each)")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    # -- files -----------------------------------------------------------------------------
    def to_csv(self, path: str | Path) -> None:
        """Write the samples kept atomically; the first line is the header
        ``t,x,y,theta,gamma1,d1,gamma2,d2,xdot,ydot,thetadot,...`` (what was simulated is
        in the JSON summary).

        Parameters
        ----------
        path : str or pathlib.Path
            The CSV file.
        """
        self.trajectory.to_csv(path)

    def to_json(self, path: str | Path) -> None:
        """Write :meth:`summary` as JSON atomically.

        Parameters
        ----------
        path : str or pathlib.Path
            The JSON file.
        """
        write_text_atomic(path, self.to_json_text())

    def to_json_text(self) -> str:
        """:meth:`summary` as JSON text."""
        return json.dumps(self.summary(), indent=2, default=_json_default)

    def plot(self, path: str | Path | None = None, **kwargs):
        """The overview figure (path with the robot drawn, theta(t), body velocity); saved
        to ``path`` (PNG, SVG, PDF) when given. Returns the matplotlib figure.

        Parameters
        ----------
        path : str or pathlib.Path, optional
            Where to save the figure (PNG, SVG, PDF); not saved when None.
        **kwargs
            Passed to :func:`rollerblader.analysis.plots.plot_result` (``robot_every``,
            ``title``, ``dpi``, ``figsize``).
        """
        from ..analysis.plots import plot_result

        return plot_result(self, path, **kwargs)

    def animate(self, path: str | Path, **kwargs) -> None:
        """An animation of the robot moving, as GIF or MP4.

        Parameters
        ----------
        path : str or pathlib.Path
            The GIF or MP4 file.
        **kwargs
            Passed to :func:`rollerblader.analysis.animation.animate_result` (e.g. ``fps``).
        """
        from ..analysis.animation import animate_result

        animate_result(self, path, **kwargs)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)
