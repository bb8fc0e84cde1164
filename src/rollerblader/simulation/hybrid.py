"""The one hybrid run: a plant's model advanced window by window through its contact
changes, shape-path knots and cycle boundaries, with one law at every cut
(docs/engine.md).

:class:`HybridRun` holds a run while it goes; :func:`rollerblader.simulation.simulate`
drives it (and the slip plant's own loop, :mod:`rollerblader.simulation.slipping`, takes
its start from it). :class:`Start` is the public start state, :class:`SolverOptions` the
integrator's settings, :class:`SampleClock` the output times and :func:`shape_knots` the
cuts a shape path needs.
"""

from __future__ import annotations

import math
from array import array
from collections import deque
from dataclasses import dataclass

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite
from ..dynamics import transitions as tr
from ..dynamics.common import MODE_NAMES, N_OBS, fibre_dim, kinetic_energy, mode_index
from ..gaits.path import ContactEvent, ShapePath
from ..model.kernels import shape_eval_many
from . import dop853, rhs
from .result import ContactChange, EventLog
from .samples import SampleChunk
from .singular import SingularInstants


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


def shape_knots(path: ShapePath, w0: float, w1: float) -> list[float]:
    """Times in (w0, w1) where some shape variable changes piece (r'' may jump).

    Parameters
    ----------
    path : ShapePath
        The shape path.
    w0, w1 : float
        The interval [s].
    """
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


class SampleClock:
    """The output times 0, 1/rate, 2/rate, ... and the final time, a window at a time.

    Parameters
    ----------
    t_end : float
        The run's end [s].
    rate : float
        Samples per second [Hz].
    """

    def __init__(self, t_end: float, rate: float):
        self.t_end, self.rate = t_end, rate
        self.n_grid = int(math.floor(t_end * rate + 1e-9))
        self.extra = t_end - self.n_grid / rate > 1e-12 * max(1.0, t_end)
        self.total = self.n_grid + 1 + int(self.extra)

    def between(self, w0: float, w1: float, last: bool) -> np.ndarray:
        """The times in [w0, w1) ([w0, t_end] for the last window).

        Parameters
        ----------
        w0, w1 : float
            The window [s].
        last : bool
            Whether the window is the run's last (its end included).
        """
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


@dataclass(frozen=True)
class Start:
    """The state a run starts from.

    Parameters
    ----------
    t : float
        Time [s] of the start: the result's clock (samples, events, cycle boundaries)
        reads ``t`` at the gait's t = 0.
    pose : (float, float, float)
        (x [m], y [m], theta [rad]) in the world frame.
    velocity : (float, float, float) or None
        Body velocity just before the start (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]),
        body frame at O; None: from rest (zero momentum along S_q, docs/conventions.md).
    law : {"exact", "touchdown"}
        ``"exact"``: ``velocity`` must already satisfy the constraints of the blades down
        at t = 0 with the gait's shape rate (else an error says by how much it would
        slide, and the nearest velocity that does not). ``"touchdown"``: the blades take
        the touchdown impulse of docs/conventions.md (Contact transitions) from ``velocity`` (the momentum along every
        direction of S_q after the start is conserved), e.g. a cycle that starts where
        another gait ended.
    shape_rate : sequence of floats, optional
        With ``law="touchdown"``: the shape rate just before the start (the previous
        gait's at its end) [rad/s, m/s]; default: the gait's own at t = 0 (no jump).
    """

    t: float = 0.0
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] | None = None
    law: str = "exact"
    shape_rate: tuple[float, ...] | None = None

    def __post_init__(self):
        finite("start.t", self.t, low=-1e9, high=1e9)
        pose = _three("start.pose", self.pose, ("x", "y", "theta"))
        object.__setattr__(self, "pose", pose)
        if self.velocity is not None:
            object.__setattr__(self, "velocity", _three("start.velocity", self.velocity,
                                                        ("xi_x", "xi_y", "xi_theta")))
        if self.law not in START_LAWS:
            raise ParameterError("start.law", self.law, f"one of {list(START_LAWS)}")
        if self.shape_rate is not None:
            if self.law != "touchdown":
                raise ParameterError("start.shape_rate", self.shape_rate,
                                     "None unless law='touchdown' (an exact start takes "
                                     "the gait's shape rate)")
            rd = tuple(finite(f"start.shape_rate[{i}]", v)
                       for i, v in enumerate(np.asarray(self.shape_rate, float).ravel()))
            object.__setattr__(self, "shape_rate", rd)


START_LAWS = ("exact", "touchdown")


def _three(name: str, value, parts) -> tuple[float, float, float]:
    try:
        v = None if isinstance(value, str) else list(np.asarray(value, float).reshape(-1))
    except (TypeError, ValueError):
        v = None
    if v is None or len(v) != 3:
        raise ParameterError(name, value, f"three numbers {', '.join(parts)}")
    return tuple(finite(f"{name}.{p}", c) for p, c in zip(parts, v, strict=True))


class HybridRun:
    """The state of one simulation while it runs, and the steps that advance it.

    The run goes window by window (one gait cycle each), so its cost is linear in the
    number of cycles and its memory bounded by one window: within a window it is cut into
    pieces at every contact change and every knot of the shape path; on each piece the
    contact mode is fixed and the compiled integrator advances the chosen formulation of
    the plant's model. At a cut the law of docs/conventions.md (Contact transitions) acts once for everything that
    happens there (contact changes and a jump of the shape rate together).

    Parameters
    ----------
    plant : FixedBlades
        The plant (:mod:`rollerblader.simulation.plants`): its model, path and scan.
    formulation : {"reduced", "full"}
        The formulation.
    options : SolverOptions
        Integrator settings.
    cycles : float
        Duration in gait cycles.
    rate : float
        Output sampling rate [Hz].
    start : Start
        The start state.
    """

    def __init__(self, plant, formulation: str, options: SolverOptions, cycles: float,
                 rate: float, start: Start):
        self.plant = plant
        self.robot = plant.robot
        self.gait = gait = plant.gait
        self.start_state = start
        self.t0 = float(start.t)
        self.kind = rhs.REDUCED if formulation == "reduced" else rhs.FULL
        self.opt = options
        self.P = plant.P
        self.path = plant.path
        self.table = self.path.table()
        self.t_end = t_end = cycles * gait.period
        self.whole_cycles = abs(cycles - round(cycles)) < 1e-9
        self.clock = SampleClock(t_end, rate)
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
        self._jumps: dict[int, bool] = {}  # shape-rate jump at a cut, by its cycle offset
        self.cycle_t = array("d")  # compact: a long run has one entry per cycle
        self.cycle_q = array("d")
        self.cycle_gd = array("d")  # world-frame velocities

    # -- evaluation helpers ------------------------------------------------------------
    def problem(self, mode: int, sing: SingularInstants, ta: float, tb: float) -> rhs.Problem:
        """The compiled problem of the piece [ta, tb] in ``mode``.

        Parameters
        ----------
        mode : int
            Contact mode index.
        sing : SingularInstants
            The piece's singular instants and basis signs.
        ta, tb : float
            The piece [s].
        """
        rows, first, periods = self.table
        return rhs.Problem(self.kind, mode, rows, first, periods, self.P, sing.times,
                           sing.signs, self.opt.window, ta, tb)

    def observe(self, t: float, piece: tuple[float, float] | None = None) -> np.ndarray:
        """The observation (see ``OBS_NAMES``) of the current state at ``t`` on ``piece``
        (default: the last piece integrated), singular instants treated.

        Parameters
        ----------
        t : float
            Time [s].
        piece : (float, float), optional
            The piece [s] (default: the last one integrated).
        """
        ta, tb = piece or self.prev
        dy = np.empty(len(self.y))
        obs = np.empty(N_OBS)
        rhs.evaluate(self.problem(self.mode, self.sing, ta, tb), t, self.y, dy, obs)
        return obs

    def velocities(self, t: float):
        """(qdot, obs) of the current state at ``t`` on the last piece.

        Parameters
        ----------
        t : float
            Time [s].
        """
        obs = self.observe(t)
        return np.concatenate([obs[:3], self.path(t).rdot]), obs

    def velocities_before(self, t: float):
        """(qdot, obs) of the current state just before ``t`` (the end of the last piece):
        the shape rate is its left limit there, and so is the group velocity it implies.

        Parameters
        ----------
        t : float
            Time [s], the end of the last piece.
        """
        obs = self.observe(float(np.nextafter(t, -np.inf)))
        return np.concatenate([obs[:3], self.path.before(t).rdot]), obs

    def right_limit(self, fn, t: float):
        """lim_{s -> t+} fn(s) by cubic extrapolation from t + w, ..., t + 4w.

        Parameters
        ----------
        fn : callable
            A function of time [s] returning an array.
        t : float
            Where the limit is taken [s].
        """
        w = self.opt.window
        nodes = t + w * np.arange(1, 5)
        weights = np.empty(4)
        rhs.lagrange_weights(nodes, t, weights)
        return weights @ np.array([fn(s) for s in nodes])

    def plan(self, w0: float, w1: float) -> tuple[list, list[float]]:
        """Prepare the window [w0, w1]: its singular instants (and basis flips) into
        ``sing_times``/``sing_flips``; returns its contact events and shape-path knots.

        When the whole gait repeats with its period T (every shape variable's period
        divides T), one cycle's plan serves every whole cycle, shifted by k T.

        Parameters
        ----------
        w0, w1 : float
            The window [s].
        """
        T = self.gait.period
        whole = abs((w1 - w0) - T) <= 1e-12 * T
        if not (self.repeats and whole):
            self.sing_times, self.sing_flips = self.plant.scan(w0, w1, self.opt.window)
            return (self.gait.contact_events(w0, w1), shape_knots(self.path, w0, w1))
        if self._cycle_plan is None:
            times, flips = self.plant.scan(0.0, T, self.opt.window)
            self._cycle_plan = (times, flips, self.gait.contact_events(0.0, T),
                                shape_knots(self.path, 0.0, T))
        times, flips, events, knots = self._cycle_plan
        self.sing_times, self.sing_flips = times + w0, flips
        return ([ContactEvent(e.t + w0, e.blade, e.kind) for e in events],
                [k + w0 for k in knots])

    def singular(self, mode: int, ta: float, tb: float) -> SingularInstants:
        """The singular instants of the piece [ta, tb] (two-blade mode only), checked, with
        the basis sign on each sub-piece starting from the carried ``self.sign``.

        Parameters
        ----------
        mode : int
            Contact mode index.
        ta, tb : float
            The piece [s].
        """
        if mode != 0:
            return SingularInstants(np.empty(0), np.array([self.sign]))
        sel = (self.sing_times >= ta - 1e-12) & (self.sing_times <= tb + 1e-12)
        times, flips = self.sing_times[sel], self.sing_flips[sel]
        key = (round((ta % self.gait.period) * 1e9), round((tb - ta) * 1e9))
        if not (self.repeats and key in self._checked):
            self.plant.check_piece(ta, tb, times)
            self._checked.add(key)
        signs = [self.sign]
        for ts, fl in zip(times, flips, strict=True):
            signs.append(signs[-1] * (fl if ts > ta + 1e-12 else 1.0))
        return SingularInstants(times, np.array(signs))

    # -- states ------------------------------------------------------------------------
    def state_after(self, mode: int, t: float, g: np.ndarray, gd_minus: np.ndarray,
                    rd_minus: np.ndarray, impulsive: bool, singular_start: bool) -> np.ndarray:
        """The integration state just after an impulsive change at time t into ``mode``
        (a start, a touchdown, a jump of the shape rate: the law of docs/conventions.md, from the group
        velocity ``gd_minus`` and shape rate ``rd_minus`` just before), or after a liftoff
        with a continuous shape rate (``impulsive`` False: velocities continuous).

        Parameters
        ----------
        mode : int
            Contact mode index after the change.
        t : float
            Time of the change [s].
        g : numpy.ndarray
            Group position (x, y, theta) [m, m, rad].
        gd_minus : numpy.ndarray
            Group velocity just before [m/s, m/s, rad/s].
        rd_minus : numpy.ndarray
            Shape rate just before.
        impulsive : bool
            Whether the law's impulse acts (False: a liftoff with a continuous shape rate).
        singular_start : bool
            Whether t is a singular instant that starts the piece (the state is then the limit t -> t+).
        """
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
        before).

        Parameters
        ----------
        tb : float
            End of the first piece [s].
        """
        st = self.start_state
        sample0 = self.path(0.0)
        self.sing = self.singular(self.mode, 0.0, tb)
        singular_start = bool(len(self.sing.times) and self.sing.times[0] == 0.0)
        pose = np.array(st.pose, float)
        if st.velocity is None:
            gd0, rd_before, e_before = np.zeros(3), np.zeros(len(sample0.rdot)), 0.0
        else:
            xi0 = np.array(st.velocity, float)
            if st.law == "exact":
                self.plant.check_velocity(sample0, self.contacts, xi0)
                rd_before = sample0.rdot
            elif st.shape_rate is None:
                rd_before = sample0.rdot
            else:
                rd_before = np.asarray(st.shape_rate, float)
                if rd_before.shape != sample0.rdot.shape:
                    raise ParameterError(
                        "start.shape_rate", st.shape_rate,
                        f"{len(sample0.rdot)} shape rates (this plant's shape variables)")
            gd0 = tr.world_velocity(float(pose[2]), xi0)
            e_before = kinetic_energy(self.P, sample0.r, xi0, rd_before)
        self.y = self.state_after(self.mode, 0.0, pose, gd0, rd_before, True,
                                  singular_start)
        self.prev = (0.0, tb)
        qd_after, obs_after = self.velocities(0.0)
        self.log.append(ContactChange(
            self.t0, "start", None, MODE_NAMES[self.mode], MODE_NAMES[self.mode], e_before,
            float(obs_after[6]), _q7(np.concatenate([gd0, rd_before])), _q7(qd_after),
            (), _momenta(obs_after, self.mode), singular_start))

    def jump(self, ta: float, tb: float):
        """At the cut ``ta`` (the next piece is [ta, tb]): apply the scheduled contact
        changes due there and any jump of the prescribed shape rate, by the one law of
        docs/conventions.md, once (liftoffs first, then touchdowns; the constraints are those of
        the blades down after the instant). Returns the observation after it (None when
        nothing happens at ta).

        Parameters
        ----------
        ta : float
            The cut [s].
        tb : float
            End of the piece that starts there [s].
        """
        events = []
        while self.pending and self.pending[0].t <= ta + 1e-12:
            events.append(self.pending.popleft())
        # whether the shape rate jumps at ta: once per cut of the cycle when the gait
        # repeats (a cut at a cycle boundary of a smooth gait costs nothing then)
        key = round((ta % self.gait.period) * 1e9) if self.repeats else None
        rate_jump = self._jumps.get(key) if key is not None else None
        if rate_jump is None or events or rate_jump:
            rd_minus = self.path.before(ta).rdot if ta > 0.0 else self.path(ta).rdot
            rd_plus = self.path(ta).rdot
            scale = max(1.0, float(np.abs(rd_plus).max()), float(np.abs(rd_minus).max()))
            rate_jump = float(np.abs(rd_plus - rd_minus).max()) > 1e-12 * scale
            if key is not None and ta > 0.0:
                self._jumps[key] = rate_jump
        if not events and not rate_jump:
            return None
        qd_b, obs_b = self.velocities_before(ta)
        old_mode = self.mode
        contacts = list(self.contacts)
        steps = []  # (event, mode before, mode after)
        for ev in events:
            before = mode_index(tuple(contacts))
            contacts[ev.blade] = ev.kind == "touchdown"
            steps.append((ev, before, mode_index(tuple(contacts))))
        new_mode = mode_index(tuple(contacts))
        if new_mode != old_mode:
            self.sign = 1.0
        self.sing = self.singular(new_mode, ta, tb)
        sstart = bool(len(self.sing.times) and self.sing.times[0] == ta)
        impulsive = rate_jump or any(ev.kind == "touchdown" for ev in events)
        if events or self.kind == rhs.FULL:
            self.y = self.state_after(new_mode, ta, self.y[:3].copy(), qd_b[:3], rd_minus,
                                      impulsive, sstart)
        # else: a jump of the shape rate alone conserves the momenta along S_q, which are
        # the reduced state itself: it stays as it is (exactly the law)
        self.mode, self.contacts = new_mode, tuple(contacts)
        self.prev = (ta, tb)
        qd_a, obs_a = self.velocities(ta)
        e_b, e_a = float(obs_b[6]), float(obs_a[6])
        if not steps:
            steps = [(ContactEvent(ta, None, "join"), old_mode, old_mode)]
        t_log = ta + self.t0
        for k, (ev, mb, ma) in enumerate(steps):
            last = k == len(steps) - 1
            # the last change at the instant carries its jump; the others see none
            self.log.append(ContactChange(
                t_log, ev.kind, ev.blade, MODE_NAMES[mb], MODE_NAMES[ma], e_b,
                e_a if last else e_b, _q7(qd_b), _q7(qd_a if last else qd_b),
                _momenta(obs_b, old_mode) if k == 0 else (),
                _momenta(obs_a, new_mode) if last else (), sstart and last))
        return obs_a

    def record_boundary(self, t: float, pose: np.ndarray, obs: np.ndarray) -> None:
        """Keep the pose and the body velocity (from the observation ``obs``) at the cycle
        boundary ``t``, after its events.

        Parameters
        ----------
        t : float
            The boundary [s] (the gait's time).
        pose : numpy.ndarray
            (x, y, theta) there [m, m, rad].
        obs : numpy.ndarray
            The observation there (its first three entries the world velocity).
        """
        self.cycle_t.append(t + self.t0)
        self.cycle_q.extend((float(pose[0]), float(pose[1]), float(pose[2])))
        self.cycle_gd.extend((float(obs[0]), float(obs[1]), float(obs[2])))

    def integrate(self, ta: float, tb: float, t_out: np.ndarray, same_mode: bool):
        """Integrate one piece in the current mode; a piece that continues the previous one
        in the same mode (no contact change between) starts with its last step size.
        Returns the states and observations at ``t_out``.

        Parameters
        ----------
        ta, tb : float
            The piece [s].
        t_out : numpy.ndarray
            Output times within it [s].
        same_mode : bool
            Whether the piece continues the previous one in the same mode.
        """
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
                f"{self.gait.name}: integration stopped at t = {sol.t + self.t0:.6g} s in "
                f"mode {MODE_NAMES[self.mode]} at shape gamma1 = {r[0]:.4g}, d1 = "
                f"{r[1]:.4g}, gamma2 = {r[2]:.4g}, d2 = {r[3]:.4g}: {cause}")
        self.y = sol.y
        self.prev = (ta, tb)
        if len(self.sing.signs):
            self.sign = float(self.sing.signs[-1])
        return sol.y_out, sol.obs_out

    # -- one window ----------------------------------------------------------------------
    def window(self, w0: float, w1: float, last: bool, first: bool) -> SampleChunk:
        """Advance through [w0, w1] and return its samples.

        Parameters
        ----------
        w0, w1 : float
            The window [s].
        last : bool
            Whether it is the run's last window.
        first : bool
            Whether it is the first (the start happens in it).
        """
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
            elif self.jump(ta, tb) is None:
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
            obs_end = self.jump_at_end()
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
                                  f"{t_w[k] + self.t0:.6g} s (a singular configuration "
                                  "the simulator did not detect)")
        shape = np.empty((3, n, len(self.path.periods)))
        shape_eval_many(*self.table, t_w, shape)
        Q[:, 3:] = shape[0][:, :4]
        QD[:, 3:] = shape[1][:, :4]
        return SampleChunk(t_w + self.t0, Q, QD, OBS[:, 3:6], OBS[:, 6], OBS[:, 7], CON)

    def jump_at_end(self):
        """The contact changes scheduled at the run's final instant (the shape rate there
        is the last piece's: the run ends before any later jump)."""
        if not (self.pending and self.pending[0].t <= self.t_end + 1e-12):
            return None
        end = self.t_end
        saved = self.path
        try:
            # at the end only the contact changes act: the shape rate stays the left limit
            self.path = _LeftLimit(saved, end)
            return self.jump(end, end)
        finally:
            self.path = saved


class _LeftLimit:
    """A shape path seen as its left limit at ``t_end`` (the run's last instant)."""

    def __init__(self, path, t_end: float):
        self._path, self._t = path, t_end
        self.periods = path.periods

    def __call__(self, t):
        return self._path.before(self._t) if t == self._t else self._path(t)

    def before(self, t):
        return self._path.before(t)


def _momenta(obs: np.ndarray, mode: int) -> tuple[float, ...]:
    return tuple(float(v) for v in obs[3:3 + fibre_dim(mode)])


def _q7(qd) -> tuple[float, ...]:
    """The seven velocities of the fixed-blade coordinates (the event log's layout)."""
    return tuple(float(v) for v in qd[:7])


__all__ = ["START_LAWS", "HybridRun", "SampleClock", "SimulationError", "SolverOptions",
           "Start", "shape_knots"]
