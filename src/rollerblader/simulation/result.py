"""The result of a simulation: labelled samples, contact events and a summary."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from ..gaits.gait import Gait
from ..model.robot import Robot
from ..trajectory import Trajectory


@dataclass(frozen=True)
class ContactChange:
    """One instantaneous event of a run: the start, a touchdown or a liftoff.

    Attributes
    ----------
    t : float
        Time [s].
    kind : str
        ``"start"``, ``"touchdown"`` or ``"liftoff"``.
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


@dataclass
class SimResult:
    """What :func:`~rollerblader.simulation.simulate` returns.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times [s]: 0, 1/rate, 2/rate, ... and the final time.
    q, qdot : ndarray (n, 7)
        Configuration and its rate (x, y, theta, gamma1, d1, gamma2, d2).
    momenta : ndarray (n, 3)
        Generalised momenta along the model's basis of S_q of the current mode (paper
        Eq. 10); NaN past the mode's dimension.
    energy : ndarray (n,)
        Kinetic energy [J].
    residual : ndarray (n,)
        Largest constraint violation |omega_i qdot| over the blades down [m/s].
    contacts : ndarray of bool (n, 2)
        Whether each blade is down.
    events : list of ContactChange
        The start and every contact change, in order.
    robot, gait : Robot, Gait
        What was simulated.
    formulation : str
        ``"reduced"`` or ``"full"``.
    cycles : float
        Number of gait cycles simulated.
    status : int
        0 on success.
    message : str
        What happened.
    nfev : int
        Right-hand-side evaluations.
    nsteps : int
        Accepted integrator steps.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    momenta: np.ndarray
    energy: np.ndarray
    residual: np.ndarray
    contacts: np.ndarray
    events: list[ContactChange]
    robot: Robot
    gait: Gait
    formulation: str
    cycles: float
    status: int = 0
    message: str = "ok"
    nfev: int = 0
    nsteps: int = 0
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == 0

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
        """The samples as a pandas DataFrame indexed by t (needs pandas)."""
        import pandas as pd

        tr = self.trajectory
        return pd.DataFrame({c: tr.column(c) for c in tr.columns}).set_index("t")

    # -- periodic pattern ------------------------------------------------------------------
    def cycle_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose and body velocity at each cycle boundary t = k T, k = 0..floor(cycles):
        (times (K,), poses (K, 3), body velocities (K, 3)); a state at a boundary is the
        one just after any contact change there."""
        T = self.gait.period
        K = int(math.floor(self.cycles + 1e-9))
        times = np.arange(K + 1) * T
        idx = np.searchsorted(self.t, times - 1e-9)
        ok = (idx < len(self.t)) & (np.abs(self.t[np.minimum(idx, len(self.t) - 1)] - times)
                                    < 1e-9)
        xi = self.body_velocity
        if ok.all():
            return times, self.q[idx, :3], xi[idx]
        poses = np.column_stack([np.interp(times, self.t, self.q[:, i]) for i in range(3)])
        vel = np.column_stack([np.interp(times, self.t, xi[:, i]) for i in range(3)])
        return times, poses, vel

    def periodicity(self, rtol: float = 1e-6) -> dict[str, Any]:
        """Whether and when the motion settled into a periodic pattern.

        Cycle k is settled when the body velocity at its start and its displacement (in
        the body frame of its start) agree with those of every later cycle to ``rtol``
        (relative to their size, plus 1e-9 absolute). Returns ``settled``,
        ``after_cycles`` (the first settled cycle) and the settled
        ``displacement_per_cycle`` (body frame of the cycle start: x forward, y left).
        """
        times, poses, vel = self.cycle_states()
        K = len(times) - 1
        if K < 2:
            return {"settled": False, "after_cycles": None, "reason": "fewer than two whole "
                    "cycles", "displacement_per_cycle": None}
        rel = []
        for k in range(K):
            dx, dy = poses[k + 1, :2] - poses[k, :2]
            c, s_ = math.cos(poses[k, 2]), math.sin(poses[k, 2])
            rel.append([c * dx + s_ * dy, -s_ * dx + c * dy, poses[k + 1, 2] - poses[k, 2]])
        rel = np.array(rel)
        sig = np.hstack([vel[:K], rel])  # what must repeat, one row per cycle
        scale = np.abs(sig).max(axis=0) + 1e-12
        settled_from = None
        for k in range(K - 1):
            if np.all(np.abs(sig[k:] - sig[-1]) <= rtol * scale + 1e-9):
                settled_from = k
                break
        if settled_from is None:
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
        touch = [e for e in self.events if e.kind == "touchdown"]
        lost = 0.0 - float(sum(e.energy_change for e in touch))  # +0.0 when none
        start = self.start
        per_cycle = {"x": (x - x0) / n, "y": (y - y0) / n, "theta": (th - th0) / n,
                     "distance": math.hypot(x - x0, y - y0) / n}
        out: dict[str, Any] = {
            "gait": self.gait.name,
            "formulation": self.formulation,
            "cycles": self.cycles,
            "period": self.gait.period,
            "duration": float(self.t[-1]),
            "robot": self.robot.to_dict(),
            "final_pose": {"x": x, "y": y, "theta": th},
            "displacement_per_cycle": per_cycle,
            "max_constraint_residual": float(np.nanmax(self.residual)),
            "energy": {
                "start_before": start.energy_before,
                "start_after": start.energy_after,
                "impulsive_start": start.impulsive,
                "final": float(self.energy[-1]),
                "min": float(np.min(self.energy)),
                "max": float(np.max(self.energy)),
                "touchdown_loss_total": lost,
                "touchdown_loss_per_cycle": lost / n,
            },
            "periodic": self.periodicity(),
            "events": [e.to_dict() for e in self.events],
            "status": self.status,
            "message": self.message,
            "nfev": self.nfev,
            "nsteps": self.nsteps,
        }
        return out

    def text_summary(self) -> str:
        """A few lines for the terminal."""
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
        return "\n".join(lines)

    # -- files -----------------------------------------------------------------------------
    def save_csv(self, path: str | Path) -> None:
        """Write the samples atomically; the first line is the header
        ``t,x,y,theta,gamma1,d1,gamma2,d2,xdot,ydot,thetadot,...`` (what was simulated is
        in the JSON summary)."""
        self.trajectory.to_csv(path)

    def save_json(self, path: str | Path) -> None:
        """Write :meth:`summary` as JSON atomically."""
        write_text_atomic(path, json.dumps(self.summary(), indent=2, default=_json_default))

    def plot(self, path: str | Path | None = None, **kwargs):
        """The overview figure (path with the robot drawn, theta(t), body velocity); saved
        to ``path`` (PNG, SVG, PDF) when given. Returns the matplotlib figure."""
        from ..analysis.plots import plot_result

        return plot_result(self, path, **kwargs)

    def animate(self, path: str | Path, **kwargs) -> None:
        """An animation of the robot moving, as GIF or MP4."""
        from ..analysis.animation import animate_result

        animate_result(self, path, **kwargs)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)
