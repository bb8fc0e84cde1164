"""The hybrid simulator: a robot and a gait in, a trajectory out.

The run is cut into pieces at every contact change, every knot of the shape path and
every cycle boundary. On each piece the contact mode is fixed and the compiled integrator
advances either formulation; at a contact change the transition laws of
:mod:`rollerblader.dynamics.transitions` act (liftoffs before touchdowns at one instant).
"""

from __future__ import annotations

import math
import sys
import time
from array import array
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from .._progress import progress_bar
from .._validation import ParameterError, RollerbladerError, finite
from ..dynamics import transitions as tr
from ..dynamics.common import MODE_NAMES, N_OBS, fibre_dim, kinetic_energy, mode_index
from ..frames import body_from_world
from ..gaits.gait import Gait
from ..gaits.path import ContactEvent, ShapePath
from ..model.kernels import shape_eval_many
from ..model.robot import Robot
from . import dop853, rhs, singular
from .result import ContactChange, EventLog, RunStatus, SimResult
from .samples import Keeper, SampleChunk, SampleSink
from .singular import SingularConfigurationError, SingularInstants

FORMULATIONS = ("reduced", "full")
# Largest sideways slip [m/s] (per unit of the largest velocity component) tolerated in a
# user's initial velocity: what nine typed digits can reach, far below any physical slip.
VELOCITY_TOL = 1e-7
# Fastest shape rates a gait may ask for [rad/s, m/s]: over ten times what hobby servos of
# the prototype's class reach (the HS-805BB: about 7.5 rad/s at 6 V). Faster gaits are
# refused: no robot follows them, and their impulses are numerically meaningless.
MAX_JOINT_RATE = 100.0
MAX_REACH_RATE = 10.0
# A run whose first cycle says it will take longer than this [s] announces its estimate.
LONG_RUN_S = 20.0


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


def _knots(path: ShapePath, w0: float, w1: float) -> list[float]:
    """Times in (w0, w1) where some shape variable changes piece (r'' may jump)."""
    out: set[float] = set()
    for period, segs in zip(path.periods, path.segments, strict=True):
        if not math.isfinite(period):
            out.update(s.start for s in segs if w0 < s.start < w1)
            continue
        smooth_wrap = (len(segs) == 1 and segs[0].poly[1:] == (0.0, 0.0, 0.0)
                       and abs(math.remainder(segs[0].omega * period, 2 * math.pi)) < 1e-12)
        if smooth_wrap:
            continue
        for k in range(math.floor(w0 / period), math.ceil(w1 / period) + 1):
            for s in segs:
                t = k * period + s.start
                if w0 < t < w1:
                    out.add(round(t, 12))
    return sorted(out)


class _SampleClock:
    """The output times 0, 1/rate, 2/rate, ... and the final time, a window at a time."""

    def __init__(self, t_end: float, rate: float):
        self.t_end, self.rate = t_end, rate
        self.n_grid = int(math.floor(t_end * rate + 1e-9))
        self.extra = t_end - self.n_grid / rate > 1e-12 * max(1.0, t_end)
        self.total = self.n_grid + 1 + int(self.extra)

    def between(self, w0: float, w1: float, last: bool) -> np.ndarray:
        """The times in [w0, w1) ([w0, t_end] for the last window)."""
        lo = max(0, int(math.floor(w0 * self.rate)) - 1)
        hi = min(self.n_grid, int(math.ceil(w1 * self.rate)) + 1)
        t = np.arange(lo, hi + 1) / self.rate
        if last:
            if self.extra:
                t = np.append(t, self.t_end)
            else:
                t[-1] = min(t[-1], self.t_end)
        sel = (t >= w0 - 1e-12) & ((t < w1 - 1e-12) | last)
        return t[sel]


class _HybridRun:
    """The state of one simulation while it runs, and the steps that advance it.

    The run goes window by window (one gait cycle each), so its cost is linear in the
    number of cycles and its memory bounded by one window: within a window it is cut into
    pieces at every contact change and every knot of the shape path; on each piece the
    contact mode is fixed and the compiled integrator advances the chosen formulation.
    """

    def __init__(self, robot: Robot, gait: Gait, formulation: str, options: SolverOptions,
                 cycles: float, rate: float, initial_velocity: np.ndarray | None):
        self.robot = robot
        self.gait = gait
        self.initial_velocity = initial_velocity
        self.kind = rhs.REDUCED if formulation == "reduced" else rhs.FULL
        self.opt = options
        self.P = robot.params
        self.path = gait.path
        self.table = self.path.table()
        self.t_end = t_end = cycles * gait.period
        self.whole_cycles = abs(cycles - round(cycles)) < 1e-9
        self.clock = _SampleClock(t_end, rate)
        self.nfev = self.nsteps = self.nrejected = 0
        self.h_next = 0.0
        self.log = EventLog()
        self.pending: deque = deque()
        # the contact state and integration state, set by start()
        self.contacts = gait.contacts(0.0)
        self.mode = mode_index(self.contacts)
        self.y = np.zeros(3)
        self.sign = 1.0
        self.sing = SingularInstants(np.empty(0), np.ones(1))
        self.prev = (0.0, 0.0)
        self.sing_times = np.empty(0)
        self.sing_flips = np.empty(0)
        T = gait.period
        self.repeats = all(math.isfinite(p) and abs(T / p - round(T / p)) < 1e-9
                           for p in self.path.periods)
        self._cycle_plan = None
        self._checked: set[tuple[int, int]] = set()
        self.cycle_t = array("d")  # compact: a long run has one entry per cycle
        self.cycle_q = array("d")
        self.cycle_gd = array("d")  # world-frame velocities

    # -- evaluation helpers ------------------------------------------------------------
    def problem(self, mode: int, sing: SingularInstants, ta: float, tb: float) -> rhs.Problem:
        rows, first, periods = self.table
        return rhs.Problem(self.kind, mode, rows, first, periods, self.P, sing.times,
                           sing.signs, self.opt.window, ta, tb)

    def observe(self, t: float, piece: tuple[float, float] | None = None) -> np.ndarray:
        """The observation (see ``OBS_NAMES``) of the current state at ``t`` on ``piece``
        (default: the last piece integrated), singular instants treated."""
        ta, tb = piece or self.prev
        dy = np.empty(len(self.y))
        obs = np.empty(N_OBS)
        rhs.evaluate(self.problem(self.mode, self.sing, ta, tb), t, self.y, dy, obs)
        return obs

    def velocities(self, t: float):
        """(qdot (7,), obs) of the current state at ``t`` on the last piece."""
        obs = self.observe(t)
        return np.concatenate([obs[:3], self.path(t).rdot]), obs

    def right_limit(self, fn, t: float):
        """lim_{s -> t+} fn(s) by cubic extrapolation from t + w, ..., t + 4w."""
        w = self.opt.window
        nodes = t + w * np.arange(1, 5)
        weights = np.empty(4)
        rhs.lagrange_weights(nodes, t, weights)
        return weights @ np.array([fn(s) for s in nodes])

    def plan(self, w0: float, w1: float) -> tuple[list, list[float]]:
        """Prepare the window [w0, w1]: its singular instants (and basis flips) into
        ``sing_times``/``sing_flips``; returns its contact events and shape-path knots.

        When the whole gait repeats with its period T (every shape variable's period
        divides T), one cycle's plan serves every whole cycle, shifted by k T."""
        T = self.gait.period
        whole = abs((w1 - w0) - T) <= 1e-12 * T
        if not (self.repeats and whole):
            self.sing_times, self.sing_flips = singular.scan(self.path, w0, w1, self.P,
                                                             self.opt.window)
            return (self.gait.contact_events(w0, w1), _knots(self.path, w0, w1))
        if self._cycle_plan is None:
            times, flips = singular.scan(self.path, 0.0, T, self.P, self.opt.window)
            self._cycle_plan = (times, flips, self.gait.contact_events(0.0, T),
                                _knots(self.path, 0.0, T))
        times, flips, events, knots = self._cycle_plan
        self.sing_times, self.sing_flips = times + w0, flips
        return ([ContactEvent(e.t + w0, e.blade, e.kind) for e in events],
                [k + w0 for k in knots])

    def singular(self, mode: int, ta: float, tb: float) -> SingularInstants:
        """The singular instants of the piece [ta, tb] (two-blade mode only), checked, with
        the basis sign on each sub-piece starting from the carried ``self.sign``."""
        if mode != 0:
            return SingularInstants(np.empty(0), np.array([self.sign]))
        sel = (self.sing_times >= ta - 1e-12) & (self.sing_times <= tb + 1e-12)
        times, flips = self.sing_times[sel], self.sing_flips[sel]
        key = (round((ta % self.gait.period) * 1e9), round((tb - ta) * 1e9))
        if not (self.repeats and key in self._checked):
            singular.check_piece(self.path, ta, tb, times, self.P, self.gait.name)
            self._checked.add(key)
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
        if self.kind == rhs.FULL:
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

    def start(self, tb: float) -> None:
        """Set the state at t = 0+ (the first piece ending at ``tb``): from rest, or from
        the given body velocity (both are a touchdown onto the constraints from the state
        before)."""
        robot, initial_velocity = self.robot, self.initial_velocity
        sample0 = self.gait.shape(0.0)
        self.sing = self.singular(self.mode, 0.0, tb)
        singular_start = bool(len(self.sing.times) and self.sing.times[0] == 0.0)
        if initial_velocity is None:
            gd0, rd_before, e_before = np.zeros(3), np.zeros(4), 0.0
        else:
            _check_initial_velocity(robot, sample0, self.contacts, initial_velocity)
            gd0 = tr.world_velocity(0.0, initial_velocity)
            rd_before = sample0.rdot
            e_before = kinetic_energy(robot.params, sample0.r, initial_velocity,
                                      sample0.rdot)
        self.y = self.state_after(self.mode, 0.0, np.zeros(3), gd0, rd_before, True,
                                  singular_start)
        self.prev = (0.0, tb)
        qd_after, obs_after = self.velocities(0.0)
        self.log.append(ContactChange(
            0.0, "start", None, MODE_NAMES[self.mode], MODE_NAMES[self.mode], e_before,
            float(obs_after[6]), tuple(np.concatenate([gd0, rd_before])), tuple(qd_after),
            (), _momenta(obs_after, self.mode), singular_start))

    def apply_events(self, ta: float, tb: float):
        """Apply the scheduled contact changes due at ta (liftoffs first); the next piece is
        [ta, tb]. Returns the observation after the last one (or None)."""
        obs_a = None
        while self.pending and self.pending[0].t <= ta + 1e-12:
            ev = self.pending.popleft()
            new_contacts = list(self.contacts)
            new_contacts[ev.blade] = ev.kind == "touchdown"
            new_mode = mode_index(tuple(new_contacts))
            qd_b, obs_b = self.velocities(ta)
            rd_minus = self.path.before(ta).rdot
            if ev.kind == "touchdown":
                qd_b[3:] = rd_minus
            self.sign = 1.0
            self.sing = self.singular(new_mode, ta, tb)
            sstart = bool(len(self.sing.times) and self.sing.times[0] == ta)
            old_mode = self.mode
            self.y = self.state_after(new_mode, ta, self.y[:3].copy(), qd_b[:3], rd_minus,
                                      ev.kind == "touchdown", sstart)
            self.mode, self.contacts = new_mode, tuple(new_contacts)
            self.prev = (ta, tb)
            qd_a, obs_a = self.velocities(ta)
            self.log.append(ContactChange(
                ta, ev.kind, ev.blade, MODE_NAMES[old_mode], MODE_NAMES[new_mode],
                float(obs_b[6]), float(obs_a[6]), tuple(qd_b), tuple(qd_a),
                _momenta(obs_b, old_mode), _momenta(obs_a, new_mode), sstart))
        return obs_a

    def record_boundary(self, t: float, pose: np.ndarray, obs: np.ndarray) -> None:
        """Keep the pose and the body velocity (from the observation ``obs``) at the cycle
        boundary ``t``, after its events."""
        self.cycle_t.append(t)
        self.cycle_q.extend((float(pose[0]), float(pose[1]), float(pose[2])))
        self.cycle_gd.extend((float(obs[0]), float(obs[1]), float(obs[2])))

    def integrate(self, ta: float, tb: float, t_out: np.ndarray, same_mode: bool):
        """Integrate one piece in the current mode; a piece that continues the previous one
        in the same mode (no contact change between) starts with its last step size.
        Returns the states and observations at ``t_out``."""
        ctl = dop853.StepControl(self.opt.rtol, self.opt.atol, self.opt.max_step,
                                 self.h_next if same_mode else 0.0)
        sol = dop853.solve(self.problem(self.mode, self.sing, ta, tb), self.y, t_out, ctl,
                           N_OBS)
        self.h_next = sol.last_step if sol.last_step > 0 else self.h_next
        self.nfev += sol.nfev
        self.nsteps += sol.nsteps
        self.nrejected += sol.nrejected
        if sol.status != dop853.STATUS_OK:
            r = self.path(sol.t).r
            cause = ("the connection is singular there" if sol.status ==
                     dop853.STATUS_NOT_FINITE else sol.message)
            raise SimulationError(
                f"{self.gait.name}: integration stopped at t = {sol.t:.6g} s in mode "
                f"{MODE_NAMES[self.mode]} at shape gamma1 = {r[0]:.4g}, d1 = {r[1]:.4g}, "
                f"gamma2 = {r[2]:.4g}, d2 = {r[3]:.4g}: {cause}")
        self.y = sol.y
        self.prev = (ta, tb)
        if len(self.sing.signs):
            self.sign = float(self.sing.signs[-1])
        return sol.y_out, sol.obs_out

    # -- one window ----------------------------------------------------------------------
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
            n_before = len(self.log)
            if first and ia == 0:
                self.start(tb)
            else:
                self.apply_events(ta, tb)
                self.sing = self.singular(self.mode, ta, tb)
            same_mode = not (first and ia == 0) and len(self.log) == n_before
            end_piece = last and ia == len(cuts) - 2
            sel = (t_w >= ta - 1e-12) & ((t_w < tb - 1e-12) | end_piece)
            idx = np.nonzero(sel)[0]
            t_out = np.clip(t_w[idx], ta, tb)
            # the cycle boundary's state comes with the piece's outputs
            extra = ia == 0 and not (len(t_out) and t_out[0] == ta)
            if extra:
                t_out = np.concatenate([[ta], t_out])
            y_start = self.y[:3].copy()
            out_y, out_obs = self.integrate(ta, tb, t_out, same_mode)
            if ia == 0:
                self.record_boundary(ta, y_start, out_obs[0])
            if extra:
                out_y, out_obs = out_y[1:], out_obs[1:]
            Q[idx, :3] = out_y[:, :3]
            QD[idx, :3] = out_obs[:, :3]
            OBS[idx] = out_obs
            CON[idx] = self.contacts
        if last:
            # contact changes at the final instant act on the last sample (right-continuous)
            obs_end = self.apply_events(self.t_end, self.t_end)
            if obs_end is not None and n and abs(t_w[-1] - self.t_end) < 1e-12:
                QD[-1, :3] = obs_end[:3]
                OBS[-1] = obs_end
                CON[-1] = self.contacts
            if self.whole_cycles:
                obs = obs_end if obs_end is not None else self.observe(self.t_end)
                self.record_boundary(self.t_end, self.y[:3], obs)
        bad = ~np.isfinite(OBS[:, :3])
        if bad.any():
            k = int(np.argmax(bad.any(axis=1)))
            raise SimulationError(f"{self.gait.name}: velocities are not finite at t = "
                                  f"{t_w[k]:.6g} s (a singular configuration the "
                                  "simulator did not detect)")
        shape = np.empty((3, n, 4))
        shape_eval_many(*self.table, t_w, shape)
        Q[:, 3:] = shape[0]
        QD[:, 3:] = shape[1]
        return SampleChunk(t_w, Q, QD, OBS[:, 3:6], OBS[:, 6], OBS[:, 7], CON)


def simulate(robot: Robot, gait: Gait, *, cycles: float = 1.0, formulation: str = "reduced",
             rate: float = 100.0, initial_velocity=None, options: SolverOptions | None = None,
             progress: bool | None = False, output: SampleSink | Sequence[SampleSink] = (),
             max_samples: int | None = None, **tolerances) -> SimResult:
    """Simulate ``gait`` on ``robot`` for ``cycles`` cycles, starting at the origin.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    gait : Gait
        Prescribed shape path and contact schedule.
    cycles : float
        Duration in gait cycles (> 0, at most 1e5); the run lasts ``cycles * gait.period``
        seconds.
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
    progress : bool or None
        True: show a progress bar on stderr; None: show it only when stderr is a terminal.
        Either way, a run whose first cycle shows that it will take longer than
        ``LONG_RUN_S`` says so on stderr, with its estimate. False: print nothing.
    output : SampleSink or sequence of SampleSink
        Where every sample goes as it is made, a cycle at a time (e.g.
        :class:`~rollerblader.simulation.samples.CsvSink`): a long run can be streamed to a
        file without holding it in memory.
    max_samples : int, optional
        Keep at most about this many samples in the result (every k-th, and the last);
        default: keep all. The summary's extremes and the cycle states are exact either way.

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
    if max_samples is not None:
        max_samples = int(finite("max_samples", max_samples, low=2))
    if options is None:
        options = SolverOptions(**tolerances)
    elif tolerances:
        options = SolverOptions(**{**asdict(options), **tolerances})
    if initial_velocity is not None:
        initial_velocity = _as_velocity(initial_velocity)
    sinks = [output] if hasattr(output, "write") else list(output)
    check_shape_rates(gait)

    if gait.steering is not None or robot.Ib > 0.0:  # steerable blades (docs/steering.md)
        from .steering import simulate_steering

        return simulate_steering(robot, gait, cycles=cycles, formulation=formulation,
                                 rate=rate, initial_velocity=initial_velocity,
                                 options=options, progress=progress, sinks=sinks,
                                 max_samples=max_samples)
    if not robot.ideal:  # finite friction or losses: the slip plant (docs/slip.md)
        from .slipping import simulate_slip

        return simulate_slip(robot, gait, cycles=cycles, rate=rate,
                             initial_velocity=initial_velocity, options=options,
                             progress=progress, sinks=sinks, max_samples=max_samples)
    T = gait.period
    t_end = cycles * T
    run = _HybridRun(robot, gait, formulation, options, cycles, rate, initial_velocity)
    keeper = Keeper(run.clock.total, max_samples)
    sinks.insert(0, keeper)
    n_windows = max(1, math.ceil(cycles - 1e-9))
    wall0 = time.perf_counter()
    bar = progress_bar(t_end, f"simulate {gait.name}", "s", show=progress, seconds=True)
    try:
        for k in range(n_windows):
            w0 = k * T
            last = k == n_windows - 1
            w1 = t_end if last else (k + 1) * T
            chunk = run.window(w0, w1, last, k == 0)
            for sink in sinks:
                sink.write(chunk)
            bar.update(w1 - w0)
            # the second cycle's wall time (the first one also loads the kernels)
            if k == 0:
                wall1 = time.perf_counter()
            elif k == 1 and progress is not False and n_windows > 2:
                _announce(gait, n_windows, time.perf_counter() - wall1)
    finally:
        bar.close()
    wall = time.perf_counter() - wall0
    kept = keeper.kept()
    run.log.trim()
    cycle_q = np.array(run.cycle_q).reshape(-1, 3)
    return SimResult(
        t=kept.t, q=kept.q, qdot=kept.qdot, momenta=kept.momenta, energy=kept.energy,
        residual=kept.residual, contacts=kept.contacts, event_log=run.log,
        cycle_t=np.array(run.cycle_t), cycle_q=cycle_q,
        cycle_xi=body_from_world(cycle_q[:, 2], np.array(run.cycle_gd).reshape(-1, 3)),
        robot=robot, gait=gait,
        formulation=formulation, cycles=cycles, status=RunStatus.OK, message="ok", nfev=run.nfev,
        nsteps=run.nsteps, nrejected=run.nrejected, sample_stride=keeper.stride,
        n_samples=keeper.total,
        extremes={"energy_min": keeper.energy_min, "energy_max": keeper.energy_max,
                  "residual_max": keeper.residual_max},
        options={"solver": asdict(options), "rate": rate, "wall_time": wall})


def _announce(gait: Gait, n_windows: int, cycle_wall: float) -> None:
    """Say up front when a run will take long (from one cycle's wall time [s])."""
    estimate = cycle_wall * n_windows
    if estimate > LONG_RUN_S:
        print(f"simulate {gait.name}: {n_windows} cycles will take about "
              f"{_duration(estimate)} ({1e3 * cycle_wall:.2g} ms per cycle)",
              file=sys.stderr)


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def check_shape_rates(gait: Gait) -> None:
    """Refuse a gait whose shape rates no servo could follow (see ``MAX_JOINT_RATE``).

    Parameters
    ----------
    gait : Gait
        The gait.

    Raises
    ------
    ParameterError
        Naming ``gait.period``, with the shortest period the gait's amplitudes allow.
    """
    joint, reach = gait.peak_shape_rates
    need = max(joint / MAX_JOINT_RATE, reach / MAX_REACH_RATE)
    if need > 1.0:
        raise ParameterError(
            "gait.period", gait.period,
            f"a period the legs can follow: at {gait.period:g} s this gait needs joint "
            f"rates up to {joint:.3g} rad/s and reach rates up to "
            f"{reach:.3g} m/s, beyond any servo (limits {MAX_JOINT_RATE:g} "
            f"rad/s and {MAX_REACH_RATE:g} m/s; the prototype's HS-805BB turns at most "
            f"about 7.5 rad/s); with these amplitudes the period must be at least "
            f"{gait.period * need:.3g} s")


def _as_velocity(initial_velocity) -> np.ndarray:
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
    return np.array(iv)


def _momenta(obs: np.ndarray, mode: int) -> tuple[float, ...]:
    return tuple(float(v) for v in obs[3:3 + fibre_dim(mode)])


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
           "check_shape_rates", "simulate"]
