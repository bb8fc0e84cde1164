"""The hybrid simulator: a robot and a gait in, a trajectory out.

The run is cut into pieces at every contact change, every knot of the shape path and
every cycle boundary. On each piece the contact mode is fixed and the compiled integrator
advances either formulation; at a contact change the transition laws of
:mod:`rollerblader.dynamics.transitions` act (liftoffs before touchdowns at one instant).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite
from ..dynamics import transitions as tr
from ..dynamics.common import MODE_NAMES, N_OBS, fibre_dim, mode_index
from ..gaits.gait import Gait
from ..gaits.path import ShapePath
from ..model.robot import Robot
from . import integrator as ig
from . import singular
from .result import ContactChange, SimResult
from .singular import SingularConfigurationError, SingularInstants

FORMULATIONS = ("reduced", "full")
# Largest sideways slip [m/s] (per unit of the largest velocity component) tolerated in a
# user's initial velocity: what nine typed digits can reach, far below any physical slip.
VELOCITY_TOL = 1e-7


class SimulationError(RollerbladerError):
    """The integration could not proceed (time and cause in the message)."""


@dataclass(frozen=True)
class SolverOptions:
    """Integrator settings.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerances of the adaptive DOP853 integrator.
    max_step : float
        Largest step [s].
    window : float
        Half-width [s] of the interval around a singular instant in which the reduced
        right-hand side is interpolated rather than evaluated (error O(window^4)).
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_step: float = 0.1
    window: float = 1e-3

    def __post_init__(self):
        finite("options.rtol", self.rtol, low=1e-14, high=1e-2)
        finite("options.atol", self.atol, low=0.0, low_open=True, high=1.0)
        finite("options.max_step", self.max_step, low=0.0, low_open=True)
        finite("options.window", self.window, low=1e-6, high=0.05)


def _knots(path: ShapePath, t_end: float) -> list[float]:
    """Times in (0, t_end) where some shape variable changes piece (r'' may jump)."""
    out: set[float] = set()
    for period, segs in zip(path.periods, path.segments, strict=True):
        if not math.isfinite(period):
            starts = [s.start for s in segs]
            out.update(t for t in starts if 0 < t < t_end)
            continue
        smooth_wrap = (len(segs) == 1 and segs[0].poly[1:] == (0.0, 0.0, 0.0)
                       and abs(math.remainder(segs[0].omega * period, 2 * math.pi)) < 1e-12)
        if smooth_wrap:
            continue
        k = 0
        while k * period < t_end:
            for s in segs:
                t = k * period + s.start
                if 0 < t < t_end:
                    out.add(round(t, 12))
            k += 1
    return sorted(out)


def _sample_times(t_end: float, rate: float) -> np.ndarray:
    n = int(math.floor(t_end * rate + 1e-9))
    t = np.arange(n + 1) / rate
    if t_end - t[-1] > 1e-12 * max(1.0, t_end):
        t = np.append(t, t_end)
    else:
        t[-1] = min(t[-1], t_end)
    return t


class _Run:
    """State of one simulation while it runs (internal)."""

    def __init__(self, robot: Robot, gait: Gait, formulation: str, options: SolverOptions,
                 t_end: float):
        self.gait = gait
        self.form = ig.REDUCED if formulation == "reduced" else ig.FULL
        self.opt = options
        self.P = robot.params
        self.path = gait.path
        self.rows, self.first, self.periods = self.path.table()
        self.nfev = 0
        self.nsteps = 0
        self.sign = 1.0
        self.h_next = 0.0
        self.sing_times, self.sing_flips = singular.scan(self.path, 0.0, t_end, self.P,
                                                         options.window)

    # -- evaluation helpers ------------------------------------------------------------
    def velocities(self, mode: int, t: float, y: np.ndarray, sing: SingularInstants,
                   ta: float, tb: float):
        """(qdot (7,), obs) at (t, y) in ``mode`` on the piece [ta, tb], singular instants
        treated."""
        dy = np.empty(len(y))
        obs = np.empty(N_OBS)
        ig.evaluate(self.form, mode, t, y, self.rows, self.first, self.periods, self.P,
                    sing.times, sing.signs, self.opt.window, ta, tb, dy, obs)
        rd = self.path(t).rdot
        return np.concatenate([obs[:3], rd]), obs

    def right_limit(self, fn, t: float):
        """lim_{s -> t+} fn(s) by cubic extrapolation from t + w, ..., t + 4w."""
        w = self.opt.window
        nodes = t + w * np.arange(1, 5)
        vals = np.array([fn(s) for s in nodes])
        weights = np.array([np.prod([(t - nodes[j]) / (nodes[i] - nodes[j])
                                     for j in range(4) if j != i]) for i in range(4)])
        return weights @ vals

    def singular(self, mode: int, ta: float, tb: float) -> SingularInstants:
        """The singular instants of the piece [ta, tb] (two-blade mode only), checked, with
        the basis sign on each sub-piece starting from the carried ``self.sign``."""
        if mode != 0:
            return SingularInstants(np.empty(0), np.array([self.sign]))
        sel = (self.sing_times >= ta - 1e-12) & (self.sing_times <= tb + 1e-12)
        times, flips = self.sing_times[sel], self.sing_flips[sel]
        singular.check_piece(self.path, ta, tb, times, self.P, self.gait.name)
        signs = [self.sign]
        for ts, fl in zip(times, flips, strict=True):
            signs.append(signs[-1] * (fl if ts > ta + 1e-12 else 1.0))
        return SingularInstants(times, np.array(signs))

    # -- states ------------------------------------------------------------------------
    def state_after(self, mode: int, t: float, g: np.ndarray, gd_minus: np.ndarray,
                    rd_minus: np.ndarray, impulsive: bool, singular_start: bool) -> np.ndarray:
        """The integration state just after an impulsive change (start or touchdown) or a
        liftoff (``impulsive`` False: velocities continuous) into ``mode`` at time t."""
        theta = float(g[2])
        if self.form == ig.FULL:
            def fn(s):
                r = self.path(s)
                if not impulsive:
                    return gd_minus
                return tr.full_impulse(mode, np.concatenate([g, r.r]), gd_minus, rd_minus,
                                       r.rdot, self.P)
            gd = self.right_limit(fn, t) if singular_start else fn(t)
            return np.concatenate([g, gd])
        xi_minus = tr.body_velocity(theta, gd_minus)

        def fn_u(s):
            r = self.path(s)
            rd_m = rd_minus if impulsive else r.rdot
            mu = tr.body_momentum(r.r, xi_minus, rd_m, self.P)
            return tr.reduced_momenta(mode, r.r, r.rdot, mu, self.P, self.sign)
        u = self.right_limit(fn_u, t) if singular_start else fn_u(t)
        return np.concatenate([g, u])

    def integrate(self, mode: int, y0: np.ndarray, ta: float, tb: float, t_out: np.ndarray,
                  sing: SingularInstants, same_mode: bool):
        """Integrate one piece; a piece that continues the previous one in the same mode
        (no contact change between) starts with the previous piece's step size."""
        n_out = len(t_out)
        out_y = np.zeros((n_out, len(y0)))
        out_obs = np.zeros((n_out, N_OBS))
        stats = np.zeros(5)
        A, B, C, E3, E5, D, A_extra, C_extra = ig.COEFFS
        status, t, y = ig.integrate(
            self.form, mode, np.ascontiguousarray(y0, dtype=np.float64), ta, tb,
            np.ascontiguousarray(t_out, dtype=np.float64), self.opt.rtol, self.opt.atol,
            self.opt.max_step, self.h_next if same_mode else 0.0, self.rows, self.first,
            self.periods, self.P, sing.times, sing.signs, self.opt.window, A, B, C, E3, E5, D, A_extra, C_extra,
            out_y, out_obs, stats)
        self.h_next = float(stats[4]) if stats[4] > 0 else self.h_next
        self.nfev += int(stats[0])
        self.nsteps += int(stats[1])
        if status != ig.STATUS_OK:
            tf = float(stats[3])
            r = self.path(tf).r
            cause = {ig.STATUS_SMALL_STEP: "the step size fell below the resolution of t",
                     ig.STATUS_SINGULAR: "the connection is singular there",
                     }.get(status, f"status {status}")
            raise SimulationError(
                f"{self.gait.name}: integration stopped at t = {tf:.6g} s in mode "
                f"{MODE_NAMES[mode]} at shape gamma1 = {r[0]:.4g}, d1 = {r[1]:.4g}, "
                f"gamma2 = {r[2]:.4g}, d2 = {r[3]:.4g}: {cause}")
        return y, out_y, out_obs


def simulate(robot: Robot, gait: Gait, *, cycles: float = 1.0, formulation: str = "reduced",
             rate: float = 100.0, initial_velocity=None, options: SolverOptions | None = None,
             progress: bool = False, **tolerances) -> SimResult:
    """Simulate ``gait`` on ``robot`` for ``cycles`` cycles, starting at the origin.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    gait : Gait
        Prescribed shape path and contact schedule.
    cycles : float
        Duration in gait cycles (> 0); the run lasts ``cycles * gait.period`` seconds.
    formulation : {"reduced", "full"}
        Lagrangian reduction (momenta on S_q, the paper's way) or the full
        Lagrange-d'Alembert equations with multipliers.
    rate : float
        Output sampling rate [Hz]: samples at t = 0, 1/rate, ... and the final time.
    initial_velocity : sequence of 3 floats, optional
        Body velocity xi0 = (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]) at t = 0, body
        frame at O. It must satisfy the constraints of the blades down at t = 0 with the
        gait's shape rate. Default: start from rest (zero momentum along S_q).
    options : SolverOptions, optional
        Integrator settings; ``rtol=...``, ``atol=...`` etc. may be given directly.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    SimResult
    """
    if not isinstance(robot, Robot):
        raise ParameterError("robot", robot, "a rollerblader.Robot")
    if not isinstance(gait, Gait):
        raise ParameterError("gait", gait, "a rollerblader.Gait")
    cycles = finite("cycles", cycles, low=0.0, low_open=True, high=1e5)
    rate = finite("rate", rate, low=0.0, low_open=True, high=1e5)
    if formulation not in FORMULATIONS:
        raise ParameterError("formulation", formulation, f"one of {list(FORMULATIONS)}")
    if options is None:
        options = SolverOptions(**tolerances)
    elif tolerances:
        options = SolverOptions(**{**asdict(options), **tolerances})
    if initial_velocity is not None:
        try:
            iv = None if isinstance(initial_velocity, str) else \
                list(np.asarray(initial_velocity, dtype=float).reshape(-1))
        except (TypeError, ValueError):
            iv = None
        if iv is None or len(iv) != 3:
            raise ParameterError("initial_velocity", initial_velocity,
                                 "three numbers xi_x, xi_y, xi_theta")
        for name, v in zip(("xi_x", "xi_y", "xi_theta"), iv, strict=True):
            finite(f"initial_velocity.{name}", v)
        initial_velocity = np.array(iv)

    T = gait.period
    t_end = cycles * T
    run = _Run(robot, gait, formulation, options, t_end)
    t_samples = _sample_times(t_end, rate)
    events = gait.contact_events(0.0, t_end)
    event_times = sorted({e.t for e in events})
    cuts = sorted({0.0, t_end, *event_times, *_knots(gait.path, t_end),
                   *[k * T for k in range(1, int(math.ceil(cycles)) + 1) if k * T < t_end]})
    cuts = [c for i, c in enumerate(cuts) if i == 0 or c - cuts[i - 1] > 1e-12]

    contacts = gait.contacts(0.0)
    mode = mode_index(contacts)
    g = np.zeros(3)
    sample0 = gait.shape(0.0)
    wall0 = time.perf_counter()

    # -- the start: from rest, or from a given body velocity ------------------------------
    sing = run.singular(mode, 0.0, cuts[1])
    singular_start = bool(len(sing.times) and sing.times[0] == 0.0)
    # both are a "touchdown" onto the constraints at t = 0+ (from rest: from zero velocity)
    if initial_velocity is None:
        gd0, rd_before, e_before = np.zeros(3), np.zeros(4), 0.0
    else:
        _check_initial_velocity(robot, sample0, contacts, initial_velocity)
        gd0 = tr.world_velocity(0.0, initial_velocity)
        rd_before = sample0.rdot
        e_before = _energy(robot, sample0.r, initial_velocity, sample0.rdot)
    y = run.state_after(mode, 0.0, g, gd0, rd_before, True, singular_start)
    qd_after, obs_after = run.velocities(mode, 0.0, y, sing, 0.0, cuts[1])
    start = ContactChange(0.0, "start", None, MODE_NAMES[mode], MODE_NAMES[mode], e_before,
                          float(obs_after[6]), tuple(np.concatenate([gd0, rd_before])),
                          tuple(qd_after), (), _momenta(obs_after, mode), singular_start)
    changes: list[ContactChange] = [start]

    n = len(t_samples)
    Q = np.zeros((n, 7))
    QD = np.zeros((n, 7))
    OBS = np.zeros((n, N_OBS))
    CON = np.zeros((n, 2), dtype=bool)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=t_end, unit="s", desc=f"simulate {gait.name}", leave=False, delay=0.5,
                   bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s [{elapsed}<{remaining}]")
    ev_index = 0
    prev = (0.0, cuts[1])

    def apply_events(ta: float, tb: float):
        """Apply the scheduled contact changes at ta (liftoffs first); the next piece is
        [ta, tb]. Returns the observation after the last one (or None)."""
        nonlocal ev_index, y, mode, contacts, sing, prev
        obs_a = None
        while ev_index < len(events) and events[ev_index].t <= ta + 1e-12:
            ev = events[ev_index]
            ev_index += 1
            new_contacts = list(contacts)
            new_contacts[ev.blade] = ev.kind == "touchdown"
            new_mode = mode_index(tuple(new_contacts))
            qd_b, obs_b = run.velocities(mode, ta, y, sing, prev[0], prev[1])
            rd_minus = gait.path.before(ta).rdot
            if ev.kind == "touchdown":
                qd_b[3:] = rd_minus
            run.sign = 1.0
            sing = run.singular(new_mode, ta, tb)
            sstart = bool(len(sing.times) and sing.times[0] == ta)
            y = run.state_after(new_mode, ta, y[:3].copy(), qd_b[:3], rd_minus,
                                ev.kind == "touchdown", sstart)
            qd_a, obs_a = run.velocities(new_mode, ta, y, sing, ta, tb)
            prev = (ta, tb)
            changes.append(ContactChange(
                ta, ev.kind, ev.blade, MODE_NAMES[mode], MODE_NAMES[new_mode],
                float(obs_b[6]), float(obs_a[6]), tuple(qd_b), tuple(qd_a),
                _momenta(obs_b, mode), _momenta(obs_a, new_mode), sstart))
            contacts, mode = tuple(new_contacts), new_mode
        return obs_a

    try:
        for ia in range(len(cuts) - 1):
            ta, tb = cuts[ia], cuts[ia + 1]
            n_changes = len(changes)
            if ia > 0:
                apply_events(ta, tb)
                sing = run.singular(mode, ta, tb)
            same_mode = ia > 0 and len(changes) == n_changes
            last = ia == len(cuts) - 2
            sel = (t_samples >= ta - 1e-12) & ((t_samples < tb - 1e-12) | last)
            idx = np.nonzero(sel)[0]
            t_out = np.clip(t_samples[idx], ta, tb)
            y, out_y, out_obs = run.integrate(mode, y, ta, tb, t_out, sing, same_mode)
            prev = (ta, tb)
            if len(sing.signs):
                run.sign = float(sing.signs[-1])
            Q[idx, :3] = out_y[:, :3]
            QD[idx, :3] = out_obs[:, :3]
            OBS[idx] = out_obs
            CON[idx] = contacts
            if bar is not None:
                bar.update(tb - ta)
        # contact changes at the final instant act on the last sample (right-continuous)
        obs_end = apply_events(t_end, t_end)
        if obs_end is not None and abs(t_samples[-1] - t_end) < 1e-12:
            QD[-1, :3] = obs_end[:3]
            OBS[-1] = obs_end
            CON[-1] = contacts
    finally:
        if bar is not None:
            bar.close()
    shape = gait.shape(t_samples)
    Q[:, 3:] = shape.r
    QD[:, 3:] = shape.rdot
    bad = ~np.isfinite(OBS[:, :3])
    if bad.any():
        k = int(np.argmax(bad.any(axis=1)))
        raise SimulationError(f"{gait.name}: velocities are not finite at t = "
                              f"{t_samples[k]:.6g} s (a singular configuration the "
                              "simulator did not detect)")
    wall = time.perf_counter() - wall0
    return SimResult(
        t=t_samples, q=Q, qdot=QD, momenta=OBS[:, 3:6], energy=OBS[:, 6],
        residual=OBS[:, 7], contacts=CON, events=changes, robot=robot, gait=gait,
        formulation=formulation, cycles=cycles, status=0,
        message="ok", nfev=run.nfev, nsteps=run.nsteps,
        options={"solver": asdict(options), "rate": rate, "wall_time": wall})


def _momenta(obs: np.ndarray, mode: int) -> tuple[float, ...]:
    return tuple(float(v) for v in obs[3:3 + fibre_dim(mode)])


def _energy(robot: Robot, r, xi, rd) -> float:
    from ..dynamics.common import kinetic_energy

    return kinetic_energy(robot.params, r, np.asarray(xi, float), np.asarray(rd, float))


def _check_initial_velocity(robot: Robot, sample, contacts, xi) -> None:
    from ..model.kernels import body_terms

    Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
    body_terms(sample.r, robot.params, Mb, Ab)
    v = np.concatenate([xi, sample.rdot])
    rows = [b for b in (0, 1) if contacts[b]]
    if not rows:
        return
    A = Ab[rows]
    # nearest velocity the blades accept (least squares), to tell the user
    nearest = xi - np.linalg.pinv(A[:, :3]) @ (A @ v)
    for blade in rows:
        slip = float(Ab[blade] @ v)
        if abs(slip) > VELOCITY_TOL * max(1.0, float(np.abs(v).max())):
            name = ("left", "right")[blade]
            raise ParameterError(
                "initial_velocity", tuple(float(a) for a in xi),
                f"a body velocity the {name} blade can roll with (it would slide "
                f"sideways at {slip:+.4g} m/s; the constraint is "
                f"{Ab[blade, 0] + 0.0:+.4g} xi_x {Ab[blade, 1] + 0.0:+.4g} xi_y "
                f"{Ab[blade, 2] + 0.0:+.4g} xi_theta + d{blade + 1}dot = 0; the nearest "
                f"velocity it accepts is {','.join(f'{c:.9g}' for c in nearest)})")


__all__ = ["FORMULATIONS", "SimulationError", "SingularConfigurationError", "SolverOptions",
           "simulate"]
