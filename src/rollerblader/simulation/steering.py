"""The hybrid run of the robot with steerable blades (docs/steering.md).

:func:`~rollerblader.simulation.simulate` runs this when the gait steers its blades
(``gait.steering`` is not None) or the blades have a rotational inertia (``robot.Ib > 0``).
It is the exact simulator's run with the steerable model's mechanics
(:mod:`rollerblader.dynamics.steered`): the run is cut into pieces at every contact change,
shape-path knot and cycle boundary; on each piece the contact mode is fixed and SciPy's
DOP853 (``solve_ivp``) advances the chosen formulation; at a contact change the same laws
act as in the fixed-blade simulator (docs/conventions.md, Contact transitions): a
touchdown conserves the momentum along the new S_q (paper Eq. 16), a liftoff keeps the
velocities, liftoffs before touchdowns, a start from rest is a touchdown from rest.

Singular configurations: with both blades down the two-blade basis of S_q (the cross
product of the constraint rows' group parts) vanishes where the two steered axle lines
coincide. The instants where the path reaches one are found before each window, the shape
velocities there are checked against what the constraints can accept (else a
:class:`~rollerblader.simulation.singular.SingularConfigurationError` with time and
cause: the gait would need an infinite velocity), and within ``options.window`` of each the
right-hand side is interpolated in t from four points outside the window, as the
fixed-blade simulator does (:mod:`rollerblader.simulation.rhs`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from .._progress import progress_bar
from .._validation import ParameterError
from ..dynamics import steered as D
from ..dynamics.common import MODE_NAMES, N_OBS, fibre_dim, mode_index
from ..frames import body_from_world, world_from_body
from ..gaits.gait import Gait
from ..gaits.path import ShapeSample
from ..gaits.steering import Steering
from ..model.robot import Robot
from ..trajectory import Trajectory
from .result import ContactChange, EventLog, RunStatus, SimResult
from .samples import Keeper, SampleChunk
from .singular import COMPATIBILITY_TOL, SINGULAR_SIN, SingularConfigurationError

# Largest steering rate a gait may ask for [rad/s] (the leg joints' limit, MAX_JOINT_RATE).
MAX_STEER_RATE = 100.0


@dataclass
class SteerResult(SimResult):
    """A :class:`~rollerblader.simulation.result.SimResult` of the steerable robot.

    Attributes
    ----------
    t, q, qdot, momenta, energy, residual, contacts, event_log, cycle_t, cycle_q, \
cycle_xi, robot, gait, formulation, cycles, status, message, nfev, nsteps, nrejected, \
sample_stride, n_samples, extremes, options
        As in :class:`~rollerblader.simulation.result.SimResult`: ``q`` and ``qdot`` hold
        the seven coordinates of the fixed-blade model, ``residual`` the largest
        |v_Bi . a_i| over the blades down [m/s], ``momenta`` those along the steerable
        model's basis of S_q.
    steering : ndarray (n, 2)
        The steering angles (delta1, delta2) at the samples [rad].
    steering_rate : ndarray (n, 2)
        Their rates [rad/s].
    """

    steering: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    steering_rate: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    @property
    def trajectory(self) -> Trajectory:
        """The samples as a :class:`~rollerblader.trajectory.Trajectory`, with the
        steering as four more columns after :class:`SimResult`'s: ``delta1``, ``delta2``
        [rad] and ``delta1dot``, ``delta2dot`` [rad/s]."""
        tr = super().trajectory
        extra = dict(tr.extra)
        for i in range(2):
            extra[f"delta{i + 1}"] = self.steering[:, i]
        for i in range(2):
            extra[f"delta{i + 1}dot"] = self.steering_rate[:, i]
        return replace(tr, extra=extra)

    def summary(self) -> dict[str, Any]:
        """The JSON summary of :class:`SimResult` plus the steering's range [rad] and
        largest rate [rad/s] per blade, and Ib [kg m^2]."""
        out = super().summary()
        out["plant"] = "steering"
        st = self.steering
        out["steering"] = {
            "delta_min": [float(v) for v in st.min(axis=0)] if len(st) else [],
            "delta_max": [float(v) for v in st.max(axis=0)] if len(st) else [],
            "max_rate": [float(v) for v in np.abs(self.steering_rate).max(axis=0)]
            if len(st) else [],
            "Ib": float(self.robot.Ib)}
        return out


class SteerPath:
    """The shape path r(t) = (gamma1, d1, gamma2, d2, delta1, delta2): the gait's legs
    and its steering.

    Parameters
    ----------
    gait : Gait
        The gait (``steering`` None: delta = 0).
    """

    def __init__(self, gait: Gait):
        self.legs = gait.path
        self.steering = gait.steering if gait.steering is not None else Steering()
        self.period = gait.period

    def _join(self, base: ShapeSample, t) -> ShapeSample:
        d = self.steering(t, self.period)
        return ShapeSample(*(np.concatenate([b, s], axis=-1) for b, s in
                             zip(base, d, strict=True)))

    def __call__(self, t) -> ShapeSample:
        """r, r', r'' at ``t`` [rad, m, per s, per s^2], arrays (..., 6).

        Parameters
        ----------
        t : float or numpy.ndarray
            Time [s].
        """
        return self._join(self.legs(t), t)

    def before(self, t: float) -> ShapeSample:
        """The left limit at ``t`` (the steering is smooth).

        Parameters
        ----------
        t : float
            Time [s], > 0.
        """
        return self._join(self.legs.before(t), t)


# -- singular configurations --------------------------------------------------------------

def _weights(P):
    return np.array([1.0 / P[4] ** 2, 1.0 / P[4] ** 2, 1.0])


def _zw(path: SteerPath, t: float, P) -> np.ndarray:
    """The two-blade basis at t, scaled to be dimensionless (linear parts / b)."""
    Z, _ = D.raw_basis(0, path(t).r, P)
    return Z[:, 0] * np.sqrt(_weights(P))


def _f(path: SteerPath, t: float, P) -> float:
    z = _zw(path, t, P)
    return float(z @ z)


def _time_scale(legs) -> float | None:
    """The time [s] over which the scan takes 512 samples: the shortest of the legs'
    variables' periods (per piece) and of their sinusoids' own periods (with steering
    the reaches matter too: an axle line can meet the other off gamma = 0)."""
    scales = []
    for k in range(4):
        period, segs = legs.periods[k], legs.segments[k]
        if math.isfinite(period):
            scales.append(period / max(1, len({s.start for s in segs})))
        scales += [2 * math.pi / abs(s.omega) for s in segs if s.amplitude and s.omega]
    return min(scales) if scales else None


def scan(path: SteerPath, t0: float, t1: float, P, window: float):
    """The instants in [t0, t1] where both steered axle lines coincide (the two-blade
    basis of S_q vanishes), and the factor (+1 or -1) by which the basis direction flips
    across each.

    Parameters
    ----------
    path : SteerPath
        The shape path.
    t0, t1 : float
        The interval [s].
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    window : float
        Distance either side of an instant at which the basis is compared [s].
    """
    scales = [_time_scale(path.legs) or (t1 - t0)]
    for blade in (path.steering.left, path.steering.right):
        if blade.amplitude:
            scales.append(path.period / blade.harmonic)
    n = max(16, int(math.ceil(512 * (t1 - t0) / min(scales))) + 1)
    grid = np.linspace(t0, t1, n)
    f = np.array([_f(path, t, P) for t in grid])
    thr = 4.0 * SINGULAR_SIN**2
    left = np.concatenate([[np.inf], f[:-1]])
    right = np.concatenate([f[1:], [np.inf]])
    found: list[float] = []
    for i in np.nonzero((f <= left) & (f <= right) & (f <= 1e-4))[0]:
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
        if f[i] == 0.0:
            ts = float(grid[i])
        else:
            za, zb = _zw(path, lo, P), _zw(path, hi, P)
            cross = [k for k in range(3) if za[k] * zb[k] < 0]
            if cross:
                k = max(cross, key=lambda c: abs(zb[c] - za[c]))
                ts = brentq(lambda t, k=k: float(_zw(path, t, P)[k]), lo, hi, xtol=1e-15)
            else:
                res = minimize_scalar(lambda t: _f(path, t, P), bounds=(lo, hi),
                                      method="bounded", options={"xatol": 1e-14})
                ts = float(res.x)
                if _f(path, t0, P) < thr and abs(ts - t0) < 2 * (grid[1] - grid[0]):
                    ts = t0
        if _f(path, ts, P) >= thr or (found and abs(ts - found[-1]) < 1e-9):
            continue
        found.append(ts)
    times = np.array(sorted(found))
    flips = np.ones(len(times))
    w = _weights(P)
    for k, ts in enumerate(times):
        za = D.raw_basis(0, path(ts - window).r, P)[0][:, 0]
        zb = D.raw_basis(0, path(ts + window).r, P)[0][:, 0]
        flips[k] = -1.0 if float(np.sum(w * za * zb)) < 0 else 1.0
    return times, flips


def check_piece(path: SteerPath, ta: float, tb: float, times, P, name: str) -> None:
    """Raise :class:`SingularConfigurationError` if a two-blade piece stays singular
    throughout, or reaches a singular configuration with shape velocities the
    constraints cannot accept there (the platform would need an infinite velocity).

    Parameters
    ----------
    path : SteerPath
        The shape path.
    ta, tb : float
        The piece [s].
    times : numpy.ndarray
        Its singular instants [s].
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    name : str
        The gait's name, for messages.
    """
    if tb - ta > 1e-9 and all(_f(path, t, P) < 4.0 * SINGULAR_SIN**2
                              for t in np.linspace(ta, tb, 9)):
        raise SingularConfigurationError(
            f"{name}: both blades are down with their axle lines on one line for the "
            f"whole interval {ta:.4g}..{tb:.4g} s; the constraints then leave two "
            "directions free and the two-blade mode is undefined: steer a blade off that "
            "line or lift it")
    for ts in times:
        s = path(float(ts))
        _, Ab = D.body_terms(s.r, P)
        U, _, _ = np.linalg.svd(Ab[:, :3])
        demand = float(U[:, -1] @ (Ab[:, 3:] @ s.rdot))
        if abs(demand) > COMPATIBILITY_TOL:
            g1, d1, g2, d2, e1, e2 = s.r
            raise SingularConfigurationError(
                f"{name}: at t = {ts:.6g} s the configuration is singular (gamma1 = "
                f"{g1:.3g}, gamma2 = {g2:.3g}, delta1 = {e1:.3g}, delta2 = {e2:.3g} rad: "
                "both steered axle lines lie on one line, so both blades constrain the "
                "same velocity of the platform) and the shape velocities disagree about "
                f"it by {demand:.4g} m/s: the platform would need an infinite velocity "
                "(the blades cannot follow without sliding). Change the shape rates there "
                "or avoid the configuration with both blades down")


# -- the run ------------------------------------------------------------------------------

class _SteerRun:
    """One run of the steerable robot: its state and the steps that advance it."""

    def __init__(self, robot: Robot, gait: Gait, formulation: str, options, cycles: float,
                 rate: float, initial_velocity):
        from .simulate import _SampleClock

        self.robot, self.gait, self.opt = robot, gait, options
        self.full = formulation == "full"
        self.P = D.steer_params(robot)
        self.path = SteerPath(gait)
        self.t_end = cycles * gait.period
        self.whole_cycles = abs(cycles - round(cycles)) < 1e-9
        self.clock = _SampleClock(self.t_end, rate)
        self.initial_velocity = initial_velocity
        self.log = EventLog()
        self.contacts = tuple(gait.contacts(0.0))
        self.mode = mode_index(self.contacts)
        self.y = np.zeros(3)
        self.sign = 1.0
        self.sing_times, self.sing_flips = np.empty(0), np.empty(0)
        self.sing, self.signs = np.empty(0), np.ones(1)
        self.piece = (0.0, 0.0)
        self.pending: list = []
        self.nfev = self.nsteps = 0
        self.cycle_t: list[float] = []
        self.cycle_q: list[np.ndarray] = []
        self.cycle_gd: list[np.ndarray] = []

    # -- evaluation ------------------------------------------------------------------------
    def shape(self, t: float) -> ShapeSample:
        """The shape at t within the current piece (its left limit at the piece's end)."""
        ta, tb = self.piece
        if tb > ta and t >= tb:
            return self.path.before(tb)
        return self.path(t)

    def eval_at(self, t: float, y: np.ndarray, sgn: float, obs: bool):
        s = self.shape(t)
        q = np.concatenate([y[:3], s.r])
        if self.full:
            qd = np.concatenate([y[3:6], s.rdot])
            dy, xi = D.full_rhs(self.mode, q, qd, s.rddot, self.P)
        else:
            dy, xi = D.reduced_rhs(self.mode, q, s.rdot, y, self.P, sgn)
        return dy, (D.observe(self.mode, q, s.rdot, xi, self.P) if obs else None)

    def evaluate(self, t: float, y: np.ndarray, obs: bool = False):
        """(dy, obs) at (t, y), interpolated within the window of a singular instant."""
        sing, signs, w = self.sing, self.signs, self.opt.window
        idx, near = 0, -1
        for k, ts in enumerate(sing):
            if t >= ts:
                idx = k + 1
            if abs(t - ts) < w:
                near = k
        if near < 0:
            return self.eval_at(t, y, signs[idx], obs)
        ts = sing[near]
        ta, tb = self.piece
        if ts - 2 * w >= ta and ts + 2 * w <= tb:
            nodes = ts + w * np.array([-2.0, -1.0, 1.0, 2.0])
        elif ts + 4 * w <= tb:
            nodes = ts + w * np.arange(1.0, 5.0)
        else:
            nodes = ts - w * np.arange(4.0, 0.0, -1.0)
        wts = _lagrange(nodes, t)
        dy, ob = 0.0, 0.0
        for wt, s in zip(wts, nodes, strict=True):
            f, o = self.eval_at(s, y, signs[near] if s < ts else signs[near + 1], obs)
            dy = dy + wt * f
            if obs:
                ob = ob + wt * o
        return dy, (ob if obs else None)

    def observe(self, t: float) -> np.ndarray:
        return self.evaluate(t, self.y, obs=True)[1]

    def velocities(self, t: float):
        """(qdot (9,), obs) of the current state at t."""
        obs = self.observe(t)
        return np.concatenate([obs[:3], self.shape(t).rdot]), obs

    def right_limit(self, fn, t: float):
        nodes = t + self.opt.window * np.arange(1.0, 5.0)
        return _lagrange(nodes, t) @ np.array([fn(s) for s in nodes])

    # -- planning --------------------------------------------------------------------------
    def plan(self, w0: float, w1: float):
        from .simulate import _knots

        self.sing_times, self.sing_flips = scan(self.path, w0, w1, self.P, self.opt.window)
        return self.gait.contact_events(w0, w1), _knots(self.path.legs, w0, w1)

    def set_piece(self, ta: float, tb: float) -> None:
        """The piece [ta, tb] in the current mode: its singular instants and signs."""
        self.piece = (ta, tb)
        if self.mode != 0:
            self.sing, self.signs = np.empty(0), np.array([self.sign])
            return
        sel = (self.sing_times >= ta - 1e-12) & (self.sing_times <= tb + 1e-12)
        times, flips = self.sing_times[sel], self.sing_flips[sel]
        check_piece(self.path, ta, tb, times, self.P, self.gait.name)
        signs = [self.sign]
        for ts, fl in zip(times, flips, strict=True):
            signs.append(signs[-1] * (fl if ts > ta + 1e-12 else 1.0))
        self.sing, self.signs = times, np.array(signs)

    # -- transitions -----------------------------------------------------------------------
    def state_after(self, mode, t, g, gd_minus, rd_minus, impulsive, singular_start):
        if self.full:
            def fn(s):
                r = self.path(s)
                if not impulsive:
                    return gd_minus
                return D.full_impulse(mode, np.concatenate([g, r.r]), gd_minus, rd_minus,
                                      r.rdot, self.P)
            gd = self.right_limit(fn, t) if singular_start else fn(t)
            return np.concatenate([g, gd])
        xi_minus = body_from_world(float(g[2]), gd_minus)

        def fn_u(s):
            r = self.path(s)
            rd_m = rd_minus if impulsive else r.rdot
            mu = D.body_momentum(r.r, xi_minus, rd_m, self.P)
            return D.reduced_momenta(mode, r.r, r.rdot, mu, self.P, self.sign)
        u = self.right_limit(fn_u, t) if singular_start else fn_u(t)
        return np.concatenate([g, u])

    def start(self, tb: float) -> None:
        s0 = self.path(0.0)
        self.sign = 1.0
        self.set_piece(0.0, tb)
        singular_start = bool(len(self.sing) and self.sing[0] == 0.0)
        if self.initial_velocity is None:
            gd0, rd_before, e_before = np.zeros(3), np.zeros(6), 0.0
        else:
            xi0 = np.asarray(self.initial_velocity, float)
            _check_initial_velocity(self.P, s0, self.contacts, xi0)
            gd0 = world_from_body(0.0, xi0)
            rd_before = s0.rdot
            e_before = D.kinetic_energy(self.P, s0.r, xi0, s0.rdot)
        self.y = self.state_after(self.mode, 0.0, np.zeros(3), gd0, rd_before, True,
                                  singular_start)
        qd_a, obs_a = self.velocities(0.0)
        self.log.append(ContactChange(
            0.0, "start", None, MODE_NAMES[self.mode], MODE_NAMES[self.mode], e_before,
            float(obs_a[6]), tuple(np.concatenate([gd0, rd_before[:4]])), _q7(qd_a), (),
            _momenta(obs_a, self.mode), singular_start))

    def apply_events(self, ta: float, tb: float):
        """The scheduled contact changes due at ta (liftoffs first); the next piece is
        [ta, tb]. Returns the observation after the last one (or None)."""
        obs_a = None
        while self.pending and self.pending[0].t <= ta + 1e-12:
            ev = self.pending.pop(0)
            new = list(self.contacts)
            new[ev.blade] = ev.kind == "touchdown"
            new_mode = mode_index(tuple(new))
            qd_b, obs_b = self.velocities(ta)
            rd_minus = self.path.before(ta).rdot if ta > 0 else self.path(ta).rdot
            if ev.kind == "touchdown":
                qd_b[3:] = rd_minus
            old_mode = self.mode
            self.mode, self.contacts = new_mode, tuple(new)
            self.sign = 1.0
            self.set_piece(ta, tb)
            sstart = bool(len(self.sing) and self.sing[0] == ta)
            self.y = self.state_after(new_mode, ta, self.y[:3].copy(), qd_b[:3], rd_minus,
                                      ev.kind == "touchdown", sstart)
            qd_a, obs_a = self.velocities(ta)
            self.log.append(ContactChange(
                ta, ev.kind, ev.blade, MODE_NAMES[old_mode], MODE_NAMES[new_mode],
                float(obs_b[6]), float(obs_a[6]), _q7(qd_b), _q7(qd_a),
                _momenta(obs_b, old_mode), _momenta(obs_a, new_mode), sstart))
        return obs_a

    def integrate(self, ta: float, tb: float, t_out: np.ndarray):
        """Advance over the piece; the observations at ``t_out``."""
        sol = solve_ivp(lambda t, y: self.evaluate(t, y)[0], (ta, tb), self.y,
                        method="DOP853", rtol=self.opt.rtol, atol=self.opt.atol,
                        max_step=self.opt.max_step, dense_output=True)
        self.nfev += sol.nfev
        self.nsteps += len(sol.t) - 1
        if sol.status < 0:
            from .simulate import SimulationError

            r = self.path(float(sol.t[-1])).r
            raise SimulationError(
                f"{self.gait.name}: integration stopped at t = {sol.t[-1]:.6g} s in mode "
                f"{MODE_NAMES[self.mode]} at shape {np.round(r, 4).tolist()}: {sol.message}")
        ys = [sol.sol(t) if t < tb else sol.y[:, -1] for t in t_out]
        obs = []
        for t, yk in zip(t_out, ys, strict=True):
            obs.append(self.evaluate(float(t), yk, obs=True)[1])
        self.y = sol.y[:, -1].copy()
        if len(self.signs):
            self.sign = float(self.signs[-1])
        return np.array(ys).reshape(len(t_out), -1), np.array(obs).reshape(len(t_out), N_OBS)

    def record_boundary(self, t: float, pose, obs) -> None:
        self.cycle_t.append(t)
        self.cycle_q.append(np.array(pose[:3], float))
        self.cycle_gd.append(np.array(obs[:3], float))

    def window(self, w0: float, w1: float, last: bool, first: bool) -> SampleChunk:
        """Advance through [w0, w1] and return its samples."""
        events, knots = self.plan(w0, w1)
        self.pending.extend(events)
        cuts = sorted({w0, w1, *(e.t for e in events), *knots})
        cuts = [c for i, c in enumerate(cuts) if i == 0 or c - cuts[i - 1] > 1e-12]
        if cuts[-1] != w1 and len(cuts) > 1:
            cuts[-1] = w1
        t_w = self.clock.between(w0, w1, last)
        n = len(t_w)
        Q, QD = np.zeros((n, 7)), np.zeros((n, 7))
        OBS = np.zeros((n, N_OBS))
        CON = np.zeros((n, 2), dtype=bool)
        for ia in range(len(cuts) - 1):
            ta, tb = cuts[ia], cuts[ia + 1]
            if first and ia == 0:
                self.start(tb)
            else:
                self.apply_events(ta, tb)
                self.set_piece(ta, tb)
            end_piece = last and ia == len(cuts) - 2
            sel = (t_w >= ta - 1e-12) & ((t_w < tb - 1e-12) | end_piece)
            idx = np.nonzero(sel)[0]
            t_out = np.clip(t_w[idx], ta, tb)
            extra = ia == 0 and not (len(t_out) and t_out[0] == ta)
            if extra:
                t_out = np.concatenate([[ta], t_out])
            y0 = self.y[:3].copy()
            out_y, out_obs = self.integrate(ta, tb, t_out)
            if ia == 0:
                self.record_boundary(ta, y0, out_obs[0])
            if extra:
                out_y, out_obs = out_y[1:], out_obs[1:]
            Q[idx, :3] = out_y[:, :3]
            QD[idx, :3] = out_obs[:, :3]
            OBS[idx] = out_obs
            CON[idx] = self.contacts
        if last:
            obs_end = self.apply_events(self.t_end, self.t_end)
            if obs_end is not None and n and abs(t_w[-1] - self.t_end) < 1e-12:
                QD[-1, :3] = obs_end[:3]
                OBS[-1] = obs_end
                CON[-1] = self.contacts
            if self.whole_cycles:
                obs = obs_end if obs_end is not None else self.observe(self.t_end)
                self.record_boundary(self.t_end, self.y[:3], obs)
        shape = self.gait.path(t_w)
        Q[:, 3:] = shape.r
        QD[:, 3:] = shape.rdot
        return SampleChunk(t_w, Q, QD, OBS[:, 3:6], OBS[:, 6], OBS[:, 7], CON)


def _lagrange(nodes: np.ndarray, t: float) -> np.ndarray:
    out = np.ones(4)
    for i in range(4):
        for j in range(4):
            if j != i:
                out[i] *= (t - nodes[j]) / (nodes[i] - nodes[j])
    return out


def _q7(qd9) -> tuple[float, ...]:
    return tuple(float(v) for v in qd9[:7])


def _momenta(obs: np.ndarray, mode: int) -> tuple[float, ...]:
    return tuple(float(v) for v in obs[3:3 + fibre_dim(mode)])


def _check_initial_velocity(P, sample, contacts, xi) -> None:
    from .simulate import VELOCITY_TOL

    _, Ab = D.body_terms(sample.r, P)
    v = np.concatenate([xi, sample.rdot])
    for blade in (0, 1):
        if not contacts[blade]:
            continue
        slip = float(Ab[blade] @ v)
        if abs(slip) > VELOCITY_TOL * max(1.0, float(np.abs(v).max())):
            raise ParameterError(
                "initial_velocity", tuple(float(a) for a in xi),
                f"a body velocity the {('left', 'right')[blade]} blade can roll with (it "
                f"would slide along its steered axle at {slip:+.4g} m/s)")


def check_steering_rates(gait: Gait) -> None:
    """Refuse steering rates no servo could follow (above ``MAX_STEER_RATE``).

    Parameters
    ----------
    gait : Gait
        The gait.
    """
    st = gait.steering
    if st is None:
        return
    for name, blade in (("left", st.left), ("right", st.right)):
        rate = blade.peak_rate(gait.period)
        if rate > MAX_STEER_RATE:
            raise ParameterError(
                f"gait.steering.{name}.amplitude", blade.amplitude,
                f"a steering rate a servo can follow: it needs {rate:.3g} rad/s at period "
                f"{gait.period:g} s, above {MAX_STEER_RATE:g} rad/s")


def simulate_steering(robot: Robot, gait: Gait, *, cycles: float, formulation: str,
                      rate: float, initial_velocity, options, progress, sinks,
                      max_samples) -> SteerResult:
    """Run the steerable robot (called by :func:`~rollerblader.simulation.simulate`, which
    has checked the arguments).

    Parameters
    ----------
    robot : Robot
        The robot (ideal blades: the slip plant does not steer).
    gait : Gait
        The gait, with or without ``steering``.
    cycles : float
        Duration in gait cycles.
    formulation : {"reduced", "full"}
        The formulation.
    rate : float
        Output sampling rate [Hz].
    initial_velocity : numpy.ndarray or None
        Body velocity at t = 0 [m/s, m/s, rad/s], or None (from rest).
    options : SolverOptions
        Tolerances (SciPy's DOP853: ``rtol``, ``atol``, ``max_step``) and the singular
        window [s].
    progress : bool or None
        Whether to show a progress bar.
    sinks : list of SampleSink
        Where every sample goes as it is made.
    max_samples : int or None
        Keep at most about this many samples.

    Returns
    -------
    SteerResult
    """
    if not robot.ideal:
        raise ParameterError("robot.mu", robot.mu, "inf and no losses with steerable "
                             "blades or Ib > 0 (the slip plant has fixed blades)")
    check_steering_rates(gait)
    run = _SteerRun(robot, gait, formulation, options, cycles, rate, initial_velocity)
    T = gait.period
    keeper = Keeper(run.clock.total, max_samples)
    sinks = [keeper, *sinks]
    n_windows = max(1, math.ceil(cycles - 1e-9))
    wall0 = time.perf_counter()
    bar = progress_bar(run.t_end, f"simulate {gait.name}", "s", show=progress, seconds=True)
    try:
        for k in range(n_windows):
            last = k == n_windows - 1
            w0, w1 = k * T, (run.t_end if last else (k + 1) * T)
            chunk = run.window(w0, w1, last, k == 0)
            if not np.all(np.isfinite(chunk.qdot)):
                from .simulate import SimulationError

                bad = int(np.argmax(~np.isfinite(chunk.qdot).all(axis=1)))
                raise SimulationError(f"{gait.name}: velocities are not finite at t = "
                                      f"{chunk.t[bad]:.6g} s (a singular configuration "
                                      "the simulator did not detect)")
            for s in sinks:
                s.write(chunk)
            bar.update(w1 - w0)
    finally:
        bar.close()
    wall = time.perf_counter() - wall0
    kept = keeper.kept()
    run.log.trim()
    cycle_q = np.array(run.cycle_q).reshape(-1, 3)
    steer = run.path.steering(kept.t, T)
    return SteerResult(
        t=kept.t, q=kept.q, qdot=kept.qdot, momenta=kept.momenta, energy=kept.energy,
        residual=kept.residual, contacts=kept.contacts, event_log=run.log,
        cycle_t=np.array(run.cycle_t),
        cycle_q=cycle_q, cycle_xi=body_from_world(cycle_q[:, 2],
                                                  np.array(run.cycle_gd).reshape(-1, 3)),
        robot=robot, gait=gait, formulation=formulation, cycles=cycles,
        status=RunStatus.OK, message="ok", nfev=run.nfev, nsteps=run.nsteps, nrejected=0,
        sample_stride=keeper.stride, n_samples=keeper.total,
        extremes={"energy_min": keeper.energy_min, "energy_max": keeper.energy_max,
                  "residual_max": keeper.residual_max},
        options={"solver": {"rtol": options.rtol, "atol": options.atol,
                            "max_step": options.max_step, "window": options.window,
                            "integrator": "scipy DOP853"},
                 "rate": rate, "wall_time": wall},
        steering=steer[0].reshape(-1, 2), steering_rate=steer[1].reshape(-1, 2))
