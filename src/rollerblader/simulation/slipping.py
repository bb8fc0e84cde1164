"""The hybrid run of the slip plant: blades that stick and slip, rolling and caster losses
(docs/slip.md).

:func:`~rollerblader.simulation.simulate` runs this when the robot has a finite friction
coefficient or any loss (``not robot.ideal``). The run is cut into pieces at every
scheduled contact change, shape-path knot and cycle boundary, as the exact simulator's;
within a piece the project's compiled DOP853 (:mod:`rollerblader.simulation.dop853`)
integrates the compiled right-hand side of :mod:`rollerblader.dynamics.slip` (the problem
kind ``rhs.SLIP``), and its compiled event functions locate, by root finding on the dense
output, each instant where

* a sticking blade's lateral force |lambda_i| reaches mu N_i (it starts to slip, in the
  direction the force can no longer prevent), or
* a slipping blade's lateral velocity returns to zero (it sticks again if the force
  needed to hold it is within mu N_i, else it slides on the other way).

After every such event (and every scheduled contact change) the blade states are
settled: a state is kept only if it is consistent (every sticking blade within its limit).

Touchdowns. With mu = inf a touchdown is the exact model's impulse (paper Eq. 16). With a
finite mu no finite friction force can deliver an impulse, so the velocities are
continuous: the blade lands slipping at the lateral velocity it has and Coulomb friction
brings it to stick in finite time; as mu -> inf this tends to the exact impulse (the
friction impulse acts along the constraint row, as the exact one does, until the
constraint holds). The start is the model's (docs/conventions.md, Contact transitions: zero momentum along S_q
of the blades that can hold, with its impulsive limit at a singular configuration).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._progress import progress_bar
from ..dynamics import slip as sp
from ..dynamics import transitions as tr
from ..dynamics.common import MODE_NAMES, fibre_dim, mode_index
from ..frames import body_from_world
from ..gaits.gait import Gait
from ..model.robot import Robot
from . import dop853, rhs
from .hybrid import HybridRun, SampleClock, SimulationError, Start, shape_knots
from .result import ContactChange, EventLog, RunStatus, SimResult
from .samples import Keeper, SampleChunk
from .slip_settle import best_states
from .steering import SteerResult

# Lateral velocity [m/s] below which a slipping blade counts as having stopped sliding.
STOP_TOL = 1e-9
# A sliding blade's stop is located where its velocity has passed zero by this [m/s] (so
# that the round-off of a slide that has just started is not taken for a stop).
STOP_OFFSET = 1e-12
# Most stick/slip events at one instant before the run is declared stuck (Zeno).
MAX_EVENTS_AT_ONCE = 8


class SlipSimulationError(Exception):
    """Raised through :class:`~rollerblader.simulation.simulate.SimulationError`."""


@dataclass
class SlipResult(SimResult):
    """A :class:`~rollerblader.simulation.result.SimResult` of the slip plant, with what
    friction adds.

    Attributes
    ----------
    t, q, qdot, momenta, energy, residual, contacts, event_log, cycle_t, cycle_q, \
cycle_xi, robot, gait, formulation, cycles, status, message, nfev, nsteps, nrejected, \
sample_stride, n_samples, extremes, options
        As in :class:`~rollerblader.simulation.result.SimResult` (``formulation`` is
        ``"full"``: the plant extends the full formulation); the event log also holds
        the ``slip`` and ``stick`` events.
    slip : ndarray of bool (n, 2)
        Whether each blade is sliding sideways (stick-slip: SLIP; smooth model: always
        while down).
    lateral_force : ndarray (n, 2)
        Each blade's lateral force along its axle w_i [N] (the multiplier while it
        sticks, the friction force while it slides, 0 while lifted).
    lateral_velocity : ndarray (n, 2)
        Each blade's velocity along its axle, v_Bi . w_i [m/s].
    energy_balance : dict
        Energies [J] over the run: ``start`` (kinetic energy at t = 0+), ``actuator_work``,
        ``slip_loss``, ``rolling_loss``, ``caster_loss``, ``touchdown_loss``, ``final``,
        ``residual`` (start + work - losses - final), ``scale`` (the largest of them).
    friction : dict
        The friction parameters used (``mu``, the normal loads ``N1``, ``N2``, ``N_caster``
        [N] and the loss coefficients).
    """

    slip: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=bool))
    lateral_force: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    lateral_velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    energy_balance: dict[str, float] = field(default_factory=dict)
    friction: dict[str, float] = field(default_factory=dict)

    def slip_intervals(self, blade: int) -> list[tuple[float, float]]:
        """The time intervals [s] in which ``blade`` slides, from the event log (exact
        times, not samples).

        Parameters
        ----------
        blade : int
            0 (left) or 1 (right).
        """
        out, start = [], None
        for e in self.event_log:
            if e.blade != blade:
                continue
            if e.kind == "slip" and start is None:
                start = e.t
            elif e.kind in ("stick", "liftoff") and start is not None:
                out.append((start, e.t))
                start = None
        if start is not None:
            out.append((start, float(self.t[-1])))
        return out

    def summary(self) -> dict[str, Any]:
        """The JSON summary of :class:`SimResult` plus ``energy_balance``, ``friction``,
        the largest lateral force [N] and slip speed [m/s] over the samples and the
        numbers of slip and stick events (``docs/slip.md``)."""
        out = super().summary()
        out["plant"] = "slip"
        out["energy_balance"] = dict(self.energy_balance)
        out["friction"] = {k: (None if math.isinf(v) else v) for k, v in self.friction.items()}
        out["max_lateral_force"] = float(np.max(np.abs(self.lateral_force), initial=0.0))
        out["max_slip_speed"] = float(np.max(np.abs(self.lateral_velocity) * self.slip,
                                             initial=0.0))
        out["slip_events"] = self.event_log.count("slip")
        out["stick_events"] = self.event_log.count("stick")
        return out

    def report(self) -> str:
        """The lines of :meth:`SimResult.report` plus the energy balance."""
        eb = self.energy_balance
        return super().report() + "\n" + (
            f"energy balance  work {eb['actuator_work']:.4g} J, lost to slip "
            f"{eb['slip_loss']:.4g}, rolling {eb['rolling_loss']:.4g}, casters "
            f"{eb['caster_loss']:.4g}, touchdowns {eb['touchdown_loss']:.4g} J "
            f"(residual {eb['residual']:.2g} J); "
            f"{self.event_log.count('slip')} slip events")


@dataclass
class SteerSlipResult(SlipResult, SteerResult):
    """A run of the slip plant with steerable blades: :class:`SlipResult`'s fields and
    :class:`~rollerblader.simulation.steering.SteerResult`'s ``steering`` and
    ``steering_rate`` (and its four CSV columns). The summary's ``plant`` is ``"slip"``
    and it carries the ``steering`` entry.

    Attributes
    ----------
    t, q, qdot, momenta, energy, residual, contacts, event_log, cycle_t, cycle_q, \
cycle_xi, robot, gait, formulation, cycles, status, message, nfev, nsteps, nrejected, \
sample_stride, n_samples, extremes, options, steering, steering_rate, slip, \
lateral_force, lateral_velocity, energy_balance, friction
        As in :class:`SlipResult` and :class:`~rollerblader.simulation.steering.SteerResult`.
    """


class _SlipRun:
    """The state of one slip-plant run and the steps that advance it."""

    def __init__(self, robot: Robot, gait: Gait, options, cycles: float, rate: float,
                 initial_velocity):
        from .plants import FixedBlades, SteeredBlades

        self.robot, self.gait, self.opt = robot, gait, options
        self.initial_velocity = initial_velocity
        # the blades' model: steerable (six shape variables) when the gait steers or the
        # blades have inertia; the exact plant of the same model gives the start
        self.steer = gait.steers or robot.Ib > 0.0
        ideal = Robot(**{k: getattr(robot, k) for k in ("M", "Ic", "Ip", "m", "b", "Ib")})
        self.exact_plant = (SteeredBlades if self.steer else FixedBlades)(ideal, gait)
        self.P = self.exact_plant.P
        self.F = sp.friction_vector(robot)
        self.mu = robot.mu
        self.smooth = robot.viscous_lateral > 0.0
        self.path = self.exact_plant.path
        self.table = self.path.table()
        self.t_end = cycles * gait.period
        self.cycles = cycles
        self.whole_cycles = abs(cycles - round(cycles)) < 1e-9
        self.clock = SampleClock(self.t_end, rate)
        self.log = EventLog()
        self.contacts = tuple(bool(c) for c in gait.contacts(0.0))
        self.st = np.zeros(2, dtype=np.int64)
        self.sgn = np.ones(2)
        self.y = np.zeros(sp.N_STATE)
        self.sing = np.empty(0)
        self.piece = (0.0, 0.0)
        self.nfev = self.nsteps = 0
        self.touchdown_loss = 0.0
        self.impulsive_work = 0.0
        self.cycle_t: list[float] = []
        self.cycle_q: list[np.ndarray] = []
        self.cycle_gd: list[np.ndarray] = []
        self._eval_problem: tuple[Any, rhs.Problem | None] = (None, None)
        self._mode: tuple[Any, int] = (None, 0)
        self._before: tuple[float | None, Any] = (None, None)
        self._static: tuple[Any, tuple, np.ndarray | None] = (None, (), None)
        self._event_cache: dict[tuple, tuple[dop853.Events, list[tuple[int, str]]]] = {}
        self._jumped = -math.inf  # the last cut where the shape rate's jump was applied

    # -- evaluation ------------------------------------------------------------------------
    def holds(self, blade: int) -> bool:
        """Whether a blade that is down can carry a lateral force (mu N_i > 0)."""
        return math.isinf(self.mu) or self.mu * self.F[1 + blade] > 0.0

    def limit(self, blade: int) -> float:
        """mu N_i [N] (inf for the ideal blade)."""
        return math.inf if math.isinf(self.mu) else self.mu * float(self.F[1 + blade])

    def down_state(self, blade: int) -> int:
        """The state a blade that is down starts in before it is settled."""
        if not self.holds(blade):
            return sp.FREE
        return sp.SMOOTH if self.smooth else sp.STICK

    def evaluate(self, t: float, y: np.ndarray, st=None, sgn=None):
        """(dy, aux) at (t, y) in the current piece, blade states ``st`` (default: the
        current ones)."""
        ta, tb = self.piece
        tt = min(t, np.nextafter(tb, -np.inf)) if tb > ta else t  # left limit at tb
        dy = np.empty(sp.N_STATE)
        aux = np.empty(sp.N_AUX)
        rows, first, periods = self.table
        sp.plant(tt, y, rows, first, periods, self.P, self.F,
                 self.st if st is None else st, self.sgn if sgn is None else sgn,
                 self.sing, self.opt.window, ta, tb, dy, aux)
        return dy, aux

    def stick_mode(self, st=None) -> int:
        st = self.st if st is None else st
        return mode_index((bool(st[0] == sp.STICK), bool(st[1] == sp.STICK)))

    def contact_mode(self) -> int:
        if self._mode[0] != self.contacts:
            self._mode = (self.contacts, mode_index(self.contacts))
        return self._mode[1]

    def before(self, t: float):
        """The shape path's left limit at t (``ShapePath.before``), kept for the last t:
        a cut asks for it several times."""
        if self._before[0] != t:
            self._before = (t, self.path.before(t))
        return self._before[1]

    def commit_velocity(self, t: float) -> None:
        """Make the state's group velocity the one projected onto the sticking
        constraints (as the exact simulator does at every event), so that dropping a
        constraint never releases the round-off drift the projection hid."""
        _, aux = self.evaluate(t, self.y)
        self.y[3:6] = aux[8:11]

    def eval_problem(self) -> rhs.Problem:
        """The current piece's problem for evaluations at one instant (its bounds and
        blade states are not read there), made once per piece and contact mode."""
        key = (self.piece, self.contact_mode(), id(self.sing))
        if self._eval_problem[0] != key:
            self._eval_problem = (key, self.problem(self.piece[0], self.piece[1]))
        return self._eval_problem[1]

    def snapshot(self, t: float):
        """(qdot (7,), obs (N_OBS,), aux (N_AUX,)) at t in the current blade states (as
        the samples: momenta along S_q of the contact mode, residual over
        the sticking blades; one compiled call)."""
        row = np.empty((1, rhs.SLIP_N_OBS))
        rhs.slip_observe_states(self.eval_problem(), t, self.y, self.st[None], self.sgn[None],
                                row)
        row = row[0]
        return (row[rhs.SLIP_QDOT:rhs.SLIP_QDOT + 7].copy(), row[rhs.SLIP_OBS:].copy(),
                row[:sp.N_AUX].copy())

    # -- blade states ----------------------------------------------------------------------
    def settle(self, t: float, rising=(), stopped=(), aux=None) -> list[tuple[int, str]]:
        """Choose consistent blade states at t; returns the changes (blade, "slip" or
        "stick"). The blades at zero lateral velocity (sticking, or sliding ones that
        have stopped) may each stick or slide either way; a choice is consistent when
        every sticking blade's force is within mu N_i and every sliding blade
        accelerates the way it slides (so friction opposes the motion that follows).
        The consistent choice with the most sticking blades, then the fewest changes,
        wins. The ``rising`` blades are at their limit with the force rising (their
        stick event fired): they cannot stay stuck; the ``stopped`` ones are sliding
        blades whose stop event fired (their velocity has just passed zero). ``aux``:
        the plant's outputs at (t, y) when the velocity has just been committed (so
        neither is done again)."""
        if aux is None:
            self.commit_velocity(t)
            _, aux = self.evaluate(t, self.y)
        cur_st = self.st.tolist()
        free = [i for i in range(2) if cur_st[i] == sp.STICK or
                (cur_st[i] == sp.SLIP and (abs(aux[2 + i]) <= STOP_TOL or i in stopped))]
        if not free:
            return []
        allow = [i not in rising for i in free]
        # (STICK, STICK) among the choices: may both blades hold without an impulse?
        both = all((i in free and allow[free.index(i)]) or
                   (i not in free and cur_st[i] == sp.STICK) for i in range(2))
        out_st, out_sgn = np.empty(2, dtype=np.int64), np.empty(2)
        best_states(self.eval_problem(), t, self.y, self.st.astype(np.int64),
                    self.sgn.astype(float), np.array(free, dtype=np.int64),
                    np.array(allow, dtype=np.bool_),
                    np.array([self.limit(0), self.limit(1)]),
                    (not both) or self.holds_through(t), out_st, out_sgn)
        st, sgn = out_st.tolist(), out_sgn.tolist()
        changes = []
        for i in free:
            if st[i] != cur_st[i]:
                changes.append((i, "stick" if st[i] == sp.STICK else "slip"))
        self.st[:], self.sgn[:] = st, sgn
        return changes

    def holds_through(self, t: float) -> bool:
        """Whether both blades can stick at t without an impulse: away from a singular
        instant always; at one (within the window), only if the group velocity already
        is the limit t -> t+ that both constraints imply (the exact model's jump there
        needs an unbounded force)."""
        w = self.opt.window
        if not np.any(np.abs(self.sing - t) < w) or math.isinf(self.mu):
            return True
        st = np.array([sp.STICK, sp.STICK], dtype=np.int64)
        nodes = t + w * np.arange(1, 5)
        vals = []
        dy, aux = np.empty(sp.N_STATE), np.empty(sp.N_AUX)
        rows, first, periods = self.table
        for s in nodes:
            sp.plant_at(s, self.y, rows, first, periods, self.P, self.F, st, self.sgn, dy,
                        aux)
            vals.append(aux[8:11].copy())
        weights = [np.prod([(t - nodes[j]) / (nodes[i] - nodes[j]) for j in range(4)
                            if j != i]) for i in range(4)]
        limit = sum(wt * v for wt, v in zip(weights, vals, strict=True))
        gap = float(np.max(np.abs(limit - self.y[3:6])))
        return gap <= 1e-6 * max(1e-3, float(np.max(np.abs(self.y[3:6]))))

    def log_changes(self, t: float, changes, qd_b, obs_b) -> None:
        if not changes:
            return
        qd_a, obs_a, _ = self.snapshot(t)
        mode = self.contact_mode()
        for blade, kind in changes:
            self.log.append(ContactChange(
                t, kind, blade, MODE_NAMES[mode], MODE_NAMES[mode], float(obs_b[6]),
                float(obs_a[6]), tuple(qd_b), tuple(qd_a), _momenta(obs_b, mode),
                _momenta(obs_a, mode), False))

    # -- start and scheduled events --------------------------------------------------------
    def start(self, tb: float) -> None:
        """The state at t = 0+: the exact model's start with the blades that hold
        impulsively (ideal blades, mu = inf); with finite friction no impulse acts across
        a blade (docs/slip.md): the start's impulse acts along the shape directions only,
        and a blade left with a lateral velocity slides from t = 0."""

        self.piece = (0.0, tb)
        holding = tuple(c and math.isinf(self.mu) and not self.smooth
                        for i, c in enumerate(self.contacts))
        start = self.initial_velocity
        if not isinstance(start, Start):
            start = Start(velocity=None if start is None else tuple(start))
        exact = HybridRun(self.exact_plant, "full", self.opt, self.cycles,
                           self.clock.rate, start)
        exact.contacts, exact.mode = holding, mode_index(holding)
        exact.plan(0.0, min(self.gait.period, self.t_end))
        exact.start(tb)
        e0 = exact.log[0]
        for i in range(2):
            self.st[i] = self.down_state(i) if self.contacts[i] else sp.UP
        self.y[:6] = exact.y[:6]
        self.y[6:] = 0.0
        self.set_singular(0.0, tb)
        self.slide_where_moving(0.0)
        rising = []
        if not self.holds_through(0.0):
            # a singular start: the blades would need the exact model's impulse to stick
            # (its velocity is the limit t -> 0+), which finite friction cannot give; they
            # slide, the way the velocity just after the start moves them
            free = np.where(self.st == sp.STICK, sp.FREE, self.st).astype(np.int64)
            _, aux = self.evaluate(2.0 * self.opt.window, self.y, free)
            for i in (0, 1):
                if self.st[i] == sp.STICK:
                    rising.append(i)
                    self.st[i] = sp.SLIP
                    self.sgn[i] = math.copysign(1.0, aux[2 + i]) if aux[2 + i] else 1.0
        changes = [(i, "slip") for i in rising] + self.settle(0.0, rising=rising)
        qd_a, obs_a, _ = self.snapshot(0.0)
        mode = self.contact_mode()
        self.log.append(ContactChange(
            0.0, "start", None, MODE_NAMES[mode], MODE_NAMES[mode], e0.energy_before,
            float(obs_a[6]), e0.qdot_before, tuple(qd_a), (), _momenta(obs_a, mode),
            e0.singular))
        self.log_changes(0.0, changes, qd_a, obs_a)

    def slide_where_moving(self, t: float, blades=(0, 1)) -> None:
        """Blades that would stick with a lateral velocity (finite friction cannot stop
        them in no time) slide instead, the way they move."""
        if math.isinf(self.mu):
            return
        free = self.st.copy()
        for i in blades:
            if free[i] == sp.STICK:
                free[i] = sp.FREE
        _, aux = self.evaluate(t, self.y, free)
        for i in blades:
            v = aux[2 + i]
            if self.st[i] == sp.STICK and abs(v) > STOP_TOL:
                self.st[i] = sp.SLIP
                self.sgn[i] = math.copysign(1.0, v)

    def set_singular(self, ta: float, tb: float) -> None:
        """The singular instants of the piece [ta, tb] (used while both blades stick)."""
        sel = (self.sing_all >= ta - 1e-12) & (self.sing_all <= tb + 1e-12)
        self.sing = np.ascontiguousarray(self.sing_all[sel])

    def apply_events(self, t: float, events) -> None:
        """The scheduled contact changes at t (liftoffs first), then settle the states."""
        events = sorted(events, key=lambda e: e.kind != "liftoff")
        for ev in events:
            if self._jumped != t:  # (else the velocity is the one law's, already)
                self.commit_velocity(t)
            qd_b, obs_b, _ = self.snapshot(t)
            if ev.kind == "touchdown":
                rd_b = self.before(t).rdot
                e_b = _energy(self.P, self.y, np.concatenate([qd_b[:3], rd_b]),
                              self.before(t).r)
                qd_b[3:] = rd_b[:4]
            else:
                e_b = float(obs_b[6])
            old_mode = self.contact_mode()
            contacts = list(self.contacts)
            contacts[ev.blade] = ev.kind == "touchdown"
            self.contacts = tuple(contacts)
            if ev.kind == "liftoff":
                self.st[ev.blade] = sp.UP
            else:
                self.st[ev.blade] = self.down_state(ev.blade)
                if self.st[ev.blade] == sp.STICK and not math.isinf(self.mu):
                    # no impulse from a finite force: land sliding at the velocity it has
                    self.slide_where_moving(t, (ev.blade,))
                elif self.st[ev.blade] == sp.STICK and self._jumped != t:
                    # (where the shape rate jumps too, cut() applied the one law already)
                    mode = self.stick_mode()
                    q = np.concatenate([self.y[:3], self.path(t).r])
                    self.y[3:6] = tr.full_impulse(mode, q, self.y[3:6], rd_b,
                                                  self.path(t).rdot, self.P)
            qd_a, obs_a, _ = self.snapshot(t)
            new_mode = self.contact_mode()
            impulse = ev.kind == "touchdown" and self.st[ev.blade] == sp.STICK and \
                math.isinf(self.mu)
            if impulse:
                self.touchdown_loss += e_b - float(obs_a[6])
            else:  # velocities continuous: the energy too (up to round-off)
                e_b = float(obs_a[6])
            self.log.append(ContactChange(
                t, ev.kind, ev.blade, MODE_NAMES[old_mode], MODE_NAMES[new_mode], e_b,
                float(obs_a[6]), tuple(qd_b), tuple(qd_a), _momenta(obs_b, old_mode),
                _momenta(obs_a, new_mode), False))
            if ev.kind == "touchdown" and self.st[ev.blade] == sp.SLIP:
                self.log.append(ContactChange(
                    t, "slip", ev.blade, MODE_NAMES[new_mode], MODE_NAMES[new_mode],
                    float(obs_a[6]), float(obs_a[6]), tuple(qd_a), tuple(qd_a),
                    _momenta(obs_a, new_mode), _momenta(obs_a, new_mode), False))
        qd_b, obs_b, _ = self.snapshot(t)
        self.log_changes(t, self.settle(t), qd_b, obs_b)

    def cut(self, ta: float, tb: float, events) -> None:
        """Start the piece [ta, tb]: apply the contact changes due at ta. A jump of the
        kinetic energy there that is not a touchdown's loss (a jump of the prescribed
        shape rate) is impulsive work of the actuators, and is counted as such."""
        before = self.before(ta)
        _, aux = self.evaluate(ta, self.y)  # still on the last piece: its left limit at ta
        self.piece = (ta, tb)
        self.set_singular(ta, tb)
        e_left = _energy(self.P, self.y, np.concatenate([aux[8:11], before.rdot]), before.r)
        lost = self.touchdown_loss
        after = self.path(ta).rdot
        scale = max(1.0, float(np.abs(after).max()), float(np.abs(before.rdot).max()))
        if float(np.abs(after - before.rdot).max()) > 1e-12 * scale:
            # a jump of the shape rate (docs/conventions.md), applied once for the instant:
            # impulses along the shape directions and, with ideal blades, along the
            # constraints of the blades that stick just after it; finite friction
            # delivers none, so blades left moving sideways slide
            stick = [self.st[i] == sp.STICK for i in (0, 1)]
            for e in events:
                stick[e.blade] = e.kind == "touchdown" and self.down_state(e.blade) == \
                    sp.STICK and math.isinf(self.mu)
            mode = mode_index((bool(stick[0]), bool(stick[1]))) \
                if math.isinf(self.mu) else 3
            q = np.concatenate([self.y[:3], before.r])
            self.y[3:6] = tr.full_impulse(mode, q, aux[8:11], before.rdot, after, self.P)
            self._jumped = ta
            self.slide_where_moving(ta)
        if events:
            self.apply_events(ta, events)
        _, obs, _ = self.snapshot(ta)
        self.impulsive_work += float(obs[6]) - e_left + (self.touchdown_loss - lost)

    # -- integration -----------------------------------------------------------------------
    def _events(self) -> tuple[dop853.Events, list[tuple[int, str]]]:
        """The event functions for the current blade states (all terminal), as functionals
        of the plant's auxiliary outputs, and what each one is: (blade, "slip") where a
        sticking blade's force |lambda_i| - mu N_i rises through zero, (blade, "stop")
        where a sliding blade's s_i v_lat_i + STOP_OFFSET falls through zero (the offset:
        round-off at a fresh slip is no stop)."""
        key = (*self.st.tolist(), *self.sgn.tolist())
        if key not in self._event_cache:
            self._event_cache[key] = self._make_events()
        return self._event_cache[key]

    def _make_events(self) -> tuple[dop853.Events, list[tuple[int, str]]]:
        index, scale, offset, use_abs, direction, kinds = [], [], [], [], [], []
        for i in range(2):
            if self.st[i] == sp.STICK and not math.isinf(self.limit(i)):
                index.append(i)  # lambda_i
                scale.append(1.0)
                offset.append(-self.limit(i))
                use_abs.append(True)
                direction.append(1.0)
                kinds.append((i, "slip"))
            elif self.st[i] == sp.SLIP:
                index.append(2 + i)  # v_lat_i
                scale.append(float(self.sgn[i]))
                offset.append(STOP_OFFSET)
                use_abs.append(False)
                direction.append(-1.0)
                kinds.append((i, "stop"))
        return dop853.make_events(index, scale, offset, use_abs, direction, sp.N_AUX), kinds

    def problem(self, t0: float, t1: float) -> rhs.Problem:
        """The compiled integrator's problem: the plant in the current blade states from
        t0 to t1 [s], within the current piece."""
        key = (self.piece, self.contact_mode(), id(self.sing))
        if self._static[0] != key:  # what stays within a piece and a contact mode
            rows, first, periods = self.table
            self._static = (key, (rhs.SLIP, key[1], rows, first, periods, self.P,
                                  self.sing, np.ones(len(self.sing) + 1),
                                  float(self.opt.window)),
                            np.array(self.piece, dtype=float))
        _, head, piece = self._static
        return rhs.Problem(*head, float(t0), float(t1), self.F, self.st.astype(np.int64),
                           self.sgn.astype(np.float64), piece)

    def sample(self, t: float, y: np.ndarray) -> np.ndarray:
        """The observation row (``rhs.SLIP_N_OBS``) at (t, y) in the current piece."""
        obs = np.empty(rhs.SLIP_N_OBS)
        rhs.evaluate(self.problem(t, t), t, np.ascontiguousarray(y, dtype=float),
                     np.empty(sp.N_STATE), obs)
        return obs

    def integrate_piece(self, ta: float, tb: float, t_out: np.ndarray, sink) -> None:
        """Advance from ta to tb, with stick and slip events on the way; the samples at
        ``t_out`` go to ``sink(t, Y, OBS)`` in blocks (times, states and observation rows,
        ``rhs.SLIP_N_OBS`` wide, made in one run of the blade states; the sink may keep
        them: nothing else writes to them)."""
        self.piece = (ta, tb)
        self.set_singular(ta, tb)
        ctl = dop853.StepControl(self.opt.rtol, self.opt.atol, self.opt.max_step, 0.0)
        t_out = np.ascontiguousarray(t_out, dtype=float)
        t = ta
        k = 0  # next sample
        n_at_once, t_last = 0, -math.inf
        while True:
            events, kinds = self._events()
            sol = dop853.solve(self.problem(t, tb), self.y, t_out[k:], ctl,
                               rhs.SLIP_N_OBS, events)
            self.nfev += sol.nfev
            self.nsteps += sol.nsteps
            if sol.status not in (dop853.STATUS_OK, dop853.STATUS_EVENT):
                raise SlipSimulationError(f"{self.gait.name}: integration stopped at "
                                          f"t = {sol.t:.6g} s: {sol.message}")
            if sol.n_out:
                sink(t_out[k:k + sol.n_out], sol.y_out[:sol.n_out], sol.obs_out[:sol.n_out])
            k += sol.n_out
            self.y = sol.y.copy()
            if sol.status == dop853.STATUS_OK:
                return
            t = sol.t
            self.commit_velocity(t)
            n_at_once = n_at_once + 1 if t - t_last < 1e-12 else 0
            t_last = t
            if n_at_once > MAX_EVENTS_AT_ONCE:
                raise SlipSimulationError(f"{self.gait.name}: stick and slip events pile "
                                          f"up at t = {t:.9g} s")
            qd_b, obs_b, aux = self.snapshot(t)
            # a blade at its limit at the same instant as the one that fired slides too
            # (a mirror-symmetric run slips on both sides at once)
            rising = [i for j, (i, kind) in enumerate(kinds) if kind == "slip" and
                      (sol.fired[j] or abs(aux[i]) - self.limit(i) >= -1e-9 * self.limit(i))]
            stopped = [i for j, (i, kind) in enumerate(kinds) if kind == "stop" and
                       sol.fired[j]]
            self.log_changes(t, self.settle(t, rising, stopped, aux), qd_b, obs_b)


def _energy(P, y, qd, r) -> float:
    from ..dynamics.common import kinetic_energy

    xi = body_from_world(float(y[2]), np.asarray(qd[:3]))
    return kinetic_energy(P, np.asarray(r), xi, np.asarray(qd[3:]))


def _momenta(obs: np.ndarray, mode: int) -> tuple[float, ...]:
    return tuple(float(v) for v in obs[3:3 + fibre_dim(mode)])


def simulate_slip(robot: Robot, gait: Gait, *, cycles: float, rate: float,
                  initial_velocity, options, progress, sinks, max_samples) -> SlipResult:
    """Run the slip plant (called by :func:`~rollerblader.simulation.simulate`, which has
    checked the arguments).

    Parameters
    ----------
    robot : Robot
        The robot, with finite ``mu`` or some loss.
    gait : Gait
        The gait.
    cycles : float
        Duration in gait cycles.
    rate : float
        Output sampling rate [Hz].
    initial_velocity : numpy.ndarray, Start or None
        Body velocity at t = 0 [m/s, m/s, rad/s], or the
        :class:`~rollerblader.simulation.simulate.Start` (its velocity and law; time and
        pose at zero), or None (from rest).
    options : SolverOptions
        Tolerances (the DOP853 takes ``rtol``, ``atol``, ``max_step``) and the singular
        window [s].
    progress : bool or None
        Whether to show a progress bar.
    sinks : list of SampleSink
        Where every sample goes as it is made.
    max_samples : int or None
        Keep at most about this many samples.

    Returns
    -------
    SlipResult
    """

    run = _SlipRun(robot, gait, options, cycles, rate, initial_velocity)
    T = gait.period
    t_end = run.t_end
    run.sing_all, _ = run.exact_plant.scan(0.0, t_end, options.window)
    keeper = Keeper(run.clock.total, max_samples)
    sinks = [keeper, *sinks]
    extras: list[np.ndarray] = []
    n_windows = max(1, math.ceil(cycles - 1e-9))
    wall0 = time.perf_counter()
    bar = progress_bar(t_end, f"simulate {gait.name}", "s", show=progress, seconds=True)
    seen = 0
    pending: list = []  # scheduled contact changes not yet applied

    def due(t):
        now = [e for e in pending if e.t <= t + 1e-12]
        for e in now:
            pending.remove(e)
        return now
    try:
        for kw in range(n_windows):
            w0 = kw * T
            last = kw == n_windows - 1
            w1 = t_end if last else (kw + 1) * T
            events = gait.contact_events(w0, w1)  # those in (w0, w1]
            pending.extend(events)
            cuts = sorted({w0, w1, *(e.t for e in events), *shape_knots(run.path, w0, w1)})
            cuts = [c for i, c in enumerate(cuts) if i == 0 or c - cuts[i - 1] > 1e-12]
            if cuts[-1] != w1 and len(cuts) > 1:
                cuts[-1] = w1
            t_w = run.clock.between(w0, w1, last)
            rowsbuf: list[tuple] = []

            def sink(t, Y, OBS, rowsbuf=rowsbuf):
                rowsbuf.append((t, Y, OBS, run.st.copy(),
                                run.contacts))
            for ia in range(len(cuts) - 1):
                ta, tb = cuts[ia], cuts[ia + 1]
                if kw == 0 and ia == 0:
                    run.start(tb)
                else:
                    run.cut(ta, tb, due(ta))
                if ia == 0:
                    _, aux0 = run.evaluate(ta, run.y)
                    run.cycle_t.append(ta)
                    run.cycle_q.append(run.y[:3].copy())
                    run.cycle_gd.append(aux0[8:11].copy())
                end_piece = last and ia == len(cuts) - 2
                sel = (t_w >= ta - 1e-12) & ((t_w < tb - 1e-12) | end_piece)
                run.integrate_piece(ta, tb, np.clip(t_w[sel], ta, tb), sink)
            if last:
                run.piece = (t_end, t_end)
                now = due(t_end)
                if now:
                    run.cut(t_end, t_end, now)
                    if rowsbuf and abs(rowsbuf[-1][0][-1] - t_end) < 1e-12:
                        t_b, Y_b, O_b, st_b, c_b = rowsbuf.pop()
                        if len(t_b) > 1:
                            rowsbuf.append((t_b[:-1], Y_b[:-1], O_b[:-1], st_b, c_b))
                        sink(np.array([t_end]), run.y[None], run.sample(t_end, run.y)[None])
                if run.whole_cycles:
                    _, aux = run.evaluate(t_end, run.y)
                    run.cycle_t.append(t_end)
                    run.cycle_q.append(run.y[:3].copy())
                    run.cycle_gd.append(aux[8:11].copy())
            chunk, extra = _chunk(run, rowsbuf)
            for s in sinks:
                s.write(chunk)
            idx = seen + np.arange(len(chunk))
            seen += len(chunk)
            keep = (idx % keeper.stride == 0) | (idx == keeper.total - 1)
            extras.append(extra[keep])
            bar.update(w1 - w0)
    except SlipSimulationError as exc:
        raise SimulationError(str(exc)) from None
    finally:
        bar.close()
    wall = time.perf_counter() - wall0
    kept = keeper.kept()
    run.log.trim()
    ex = np.concatenate(extras) if extras else np.zeros((0, 6))
    cycle_q = np.array(run.cycle_q).reshape(-1, 3)
    cycle_gd = np.array(run.cycle_gd).reshape(-1, 3)
    e_start = run.log[0].energy_after
    e_final = float(kept.energy[-1])
    W, Ls, Lr, Lc = (float(v) for v in run.y[6:10])
    W += run.impulsive_work
    Ltd = float(run.touchdown_loss)
    residual = e_start + W - Ls - Lr - Lc - Ltd - e_final
    scale = max(abs(e_start), abs(e_final), abs(W), Ls, Lr, Lc, abs(Ltd),
                keeper.energy_max, 1e-300)
    balance = {"start": e_start, "actuator_work": W, "slip_loss": Ls, "rolling_loss": Lr,
               "caster_loss": Lc, "touchdown_loss": Ltd, "final": e_final,
               "residual": residual, "scale": scale}
    steer = {}
    cls = SlipResult
    if run.steer:
        shape = run.path(kept.t)
        cls = SteerSlipResult
        steer = dict(steering=shape.r[:, 4:].reshape(-1, 2),
                     steering_rate=shape.rdot[:, 4:].reshape(-1, 2))
    return cls(
        **steer,
        t=kept.t, q=kept.q, qdot=kept.qdot, momenta=kept.momenta, energy=kept.energy,
        residual=kept.residual, contacts=kept.contacts, event_log=run.log,
        cycle_t=np.array(run.cycle_t), cycle_q=cycle_q,
        cycle_xi=body_from_world(cycle_q[:, 2], cycle_gd), robot=robot, gait=gait,
        formulation="full", cycles=cycles, status=RunStatus.OK, message="ok",
        nfev=run.nfev, nsteps=run.nsteps, nrejected=0, sample_stride=keeper.stride,
        n_samples=keeper.total,
        extremes={"energy_min": keeper.energy_min, "energy_max": keeper.energy_max,
                  "residual_max": keeper.residual_max},
        options={"solver": {"rtol": options.rtol, "atol": options.atol,
                            "max_step": options.max_step, "window": options.window,
                            "integrator": "compiled DOP853 with events"},
                 "rate": rate, "wall_time": wall},
        slip=ex[:, 0:2] > 0.5, lateral_force=ex[:, 2:4], lateral_velocity=ex[:, 4:6],
        energy_balance=balance, friction=dict(zip(sp.F_NAMES, map(float, run.F),
                                                  strict=True)))


def _chunk(run: _SlipRun, rowsbuf) -> tuple[SampleChunk, np.ndarray]:
    if rowsbuf:
        t = np.concatenate([r[0] for r in rowsbuf])
        Y = np.concatenate([r[1] for r in rowsbuf])
        O = np.concatenate([r[2] for r in rowsbuf])
        reps = [len(r[0]) for r in rowsbuf]
        ST = np.repeat(np.array([r[3] for r in rowsbuf]).reshape(-1, 2), reps, axis=0)
        CON = np.repeat(np.array([r[4] for r in rowsbuf], dtype=bool).reshape(-1, 2),
                        reps, axis=0)
    else:
        t, Y, O = np.zeros(0), np.zeros((0, sp.N_STATE)), np.zeros((0, rhs.SLIP_N_OBS))
        ST, CON = np.zeros((0, 2), dtype=np.int64), np.zeros((0, 2), dtype=bool)
    n = len(t)
    Q = np.zeros((n, 7))
    Q[:, :3] = Y[:, :3]
    if n:
        Q[:, 3:] = run.path(t).r[:, :4]
    QD = np.ascontiguousarray(O[:, rhs.SLIP_QDOT:rhs.SLIP_QDOT + 7])
    OBS = O[:, rhs.SLIP_OBS:]
    extra = np.zeros((n, 6))
    extra[:, 0:2] = (ST == sp.SLIP) | (ST == sp.SMOOTH)
    extra[:, 2:4] = O[:, 0:2]
    extra[:, 4:6] = O[:, 2:4]
    return SampleChunk(t, Q, QD, OBS[:, 3:6], OBS[:, 6], OBS[:, 7], CON), extra
