"""Gait sequences: several gaits run back to back, compiled into one :class:`Gait`.

A sequence is a list of segments, each a gait (any family, or itself a sequence) run for
a whole number of its cycles. It compiles to ONE gait whose period is the whole
sequence's duration and whose legs (:class:`SequenceLeg`) lay the members' pieces end to
end, so the simulator, the plots, the CSV and the servo layer read it like any gait: the
state is carried across every join and a contact change at a join is an ordinary
touchdown or liftoff (the model's laws, liftoffs first).

What a join must satisfy (docs/control.md, "Gait sequences"):

* the shape is continuous: a jump in gamma or d would need an infinite shape velocity;
* while a blade stays down across the join (down just before and just after it) the
  shape rate is continuous too. A jump in r' there changes the group velocity at once;
  the blades' constraints can only be kept by an impulse of the blade across its axle
  (the robot's inertia couples every shape rate to the platform's motion), i.e. the
  blade would be dragged sideways, which an ideal blade forbids and a real one answers
  by skidding. With no blade staying down (all up, or each blade touching down or
  lifting off at the join) a jump in r' is admissible: a touchdown takes the shape rate
  just after it (docs/conventions.md, "Contact transitions") and with every blade up
  only the actuators act.

The sequence repeats with its period like any gait, so the join from the last segment
back to the first (the wrap) is checked as well: a sequence ends at the shape it
started from.

Whole cycles only: ``cycles`` is a positive integer. A fraction of a member's cycle
would end it mid-stroke, where its shape and contacts rarely meet the next member's.

``coast`` and ``brake`` adapt to their place: inside a sequence they start (and end) at
the shape where the previous segment ended (the first segment: where the next one
starts), see :mod:`rollerblader.gaits.braking`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._validation import ParameterError
from .gait import Gait, Leg
from .path import Segment

# How far apart two shapes [rad, m] (or shape rates, relative to their size) may be at a
# join and still count as the same: the round-off of the members' own formulas.
JOIN_TOL = 1e-9
# Largest number of cycles one segment may have (the simulator runs up to 1e5 cycles).
MAX_CYCLES = 100_000
SHAPE_NAMES = ("gamma1", "d1", "gamma2", "d2")
SHAPE_UNITS = ("rad", "m", "rad", "m")
_BLADES = ("left", "right")


@dataclass(frozen=True)
class Part:
    """One segment of a compiled sequence: ``gait`` run for ``cycles`` whole cycles,
    starting at ``start`` [s] in the sequence.

    Attributes
    ----------
    gait : Gait
        The member gait (as run: ``coast`` and ``brake`` already placed).
    cycles : int
        Whole cycles of the member.
    start : float
        When the segment starts in the sequence [s].
    source : str
        How the file named it: ``"gait = NAME"``, ``"file = PATH"`` or ``"inline"``.
    """

    gait: Gait
    cycles: int
    start: float
    source: str = field(default="inline", compare=False)

    @property
    def duration(self) -> float:
        """cycles x the member's period [s]."""
        return self.cycles * self.gait.period

    @property
    def end(self) -> float:
        """When the segment ends in the sequence [s]."""
        return self.start + self.duration


def _lay(segs: Sequence[Segment], p: float, start: float, length: float) -> list[Segment]:
    """The pieces ``segs`` of one variable of period ``p`` (inf: not periodic), repeated
    from the member's time 0 to ``length`` and moved to start at ``start`` [s]."""
    out: list[Segment] = []
    reps = 1 if not math.isfinite(p) else max(1, math.ceil(length / p - 1e-12))
    step = 0.0 if not math.isfinite(p) else p
    for k in range(reps):
        shift = k * step
        for s in segs:
            a = max(s.start + shift, 0.0)
            b = min(s.end + shift, length)
            if b - a <= 1e-12 * max(1.0, length):
                continue
            out.append(Segment(start + a, start + b, s.tau0 + shift + start, s.poly,
                               s.amplitude, s.omega, s.phase))
    return out


def _same_constant(a: Segment, b: Segment) -> bool:
    """Whether ``a`` and ``b`` hold the same constant value."""
    return (a.poly == b.poly and a.poly[1:] == (0.0, 0.0, 0.0) and a.amplitude == 0.0
            and b.amplitude == 0.0)


def _merge(segs: list[Segment]) -> list[Segment]:
    """Join consecutive single-layer pieces that hold the same constant (a leg angle held
    through many cycles), so a long sequence has fewer pieces to search. Moving pieces are
    kept one per member cycle (the simulator cuts its pieces there); pieces that overlap
    (layers) are left as they are."""
    starts = [s.start for s in segs]
    if len(set(starts)) != len(starts):
        return segs
    out: list[Segment] = []
    for s in sorted(segs, key=lambda x: x.start):
        prev = out[-1] if out else None
        if prev is not None and abs(prev.end - s.start) <= 1e-12 * max(1.0, s.start) \
                and _same_constant(prev, s):
            out[-1] = Segment(prev.start, s.end, prev.tau0, prev.poly, prev.amplitude,
                              prev.omega, prev.phase)
        else:
            out.append(s)
    return out


@dataclass(frozen=True)
class SequenceLeg(Leg):
    """One leg of a compiled sequence: the members' legs laid end to end.

    Parameters
    ----------
    side : int
        0 for the left leg (leg 1), 1 for the right one (leg 2).
    parts : tuple of Part
        The segments, in order, without gaps.
    """

    side: int
    parts: tuple[Part, ...]

    @property
    def total(self) -> float:
        """The sequence's duration [s]."""
        return self.parts[-1].end

    def _member(self, part: Part) -> Leg:
        return part.gait.left if self.side == 0 else part.gait.right

    def _variable(self, which: int) -> tuple[Segment, ...]:
        out: list[Segment] = []
        for part in self.parts:
            leg, T = self._member(part), part.gait.period
            segs = leg.gamma_segments(T) if which == 0 else leg.d_segments(T)
            out.extend(_lay(segs, leg.variable_periods(T)[which], part.start, part.duration))
        return tuple(_merge(out))

    def gamma_segments(self, period):
        """gamma [rad]: each member's pieces over its cycles, moved to the member's start.

        Parameters
        ----------
        period : float
            The sequence's duration [s].
        """
        return self._variable(0)

    def d_segments(self, period):
        """d [m]: each member's pieces over its cycles, moved to the member's start.

        Parameters
        ----------
        period : float
            The sequence's duration [s].
        """
        return self._variable(1)

    def switches(self, period):
        """Down at t = 0+, and the contact changes in (0, period] [s]: the members' own
        switches and those at the joins where two members disagree.

        Parameters
        ----------
        period : float
            The sequence's duration [s].
        """
        b = self.side
        timeline: list[tuple[float, bool]] = []
        for part in self.parts:
            sched = part.gait.schedule
            timeline.append((part.start, sched.state(0.0)[b]))
            T = part.gait.period
            for k in range(part.cycles):
                for s in sched.switches[b]:
                    tau = k * T + s
                    if tau < part.duration - 1e-12 * part.duration:
                        timeline.append((part.start + tau, sched.state(tau)[b]))
        down0 = timeline[0][1]
        times, state = [], down0
        for t, down in timeline[1:]:
            if down != state:
                times.append(t)
                state = down
        if state != down0:
            times.append(self.total)
        return down0, tuple(times)

    def check(self, where, period):
        """Raise a ParameterError unless the parts fill the sequence's duration.

        Parameters
        ----------
        where : str
            The leg's name in messages.
        period : float
            The sequence's duration [s].
        """
        if not self.parts or abs(self.total - period) > 1e-9 * period:
            raise ParameterError(where, period, "a sequence leg whose parts last the "
                                 "gait's period")

    def mirrored(self) -> SequenceLeg:
        raise NotImplementedError("mirror the SequenceGait instead")


@dataclass(frozen=True)
class SequenceGait(Gait):
    """A gait sequence compiled into one gait: its period is the whole sequence.

    Build it with :func:`rollerblader.gaits.gait_sequence` (or from a file with
    :func:`rollerblader.gaits.library.sequence_from_dict`);
    ``parts`` keeps the segments, so :func:`segment_displacements` can report each.

    Parameters
    ----------
    name : str
        The sequence's name.
    left, right : SequenceLeg
        Leg 1 and leg 2: the members' legs laid end to end.
    period : float
        The whole sequence's duration [s].
    description : str
        One line for listings.
    family : str
        ``"sequence"``; not compared.
    parts : tuple of Part
        The segments, in order.
    steering : None
        Not used: a sequence's steering is its members' (:meth:`steering_segments`,
        :attr:`steers`).
    """

    parts: tuple[Part, ...] = ()

    @property
    def steers(self) -> bool:
        """Whether any member carries a steering path: the sequence then runs on the
        steerable model, the members without one holding delta = 0."""
        return any(p.gait.steers for p in self.parts)

    def steering_segments(self) -> tuple[tuple[Segment, ...], tuple[Segment, ...]]:
        """The members' steering angles laid end to end: per blade one segment per member,
        its sinusoid in the member's own time (period = the whole sequence)."""
        out: list[list[Segment]] = [[], []]
        for p in self.parts:
            own = p.gait.steering_segments()
            for blade in (0, 1):
                seg = own[blade][0]
                out[blade].append(Segment(p.start, p.end, p.start, poly=seg.poly,
                                          amplitude=seg.amplitude, omega=seg.omega,
                                          phase=seg.phase))
        return tuple(out[0]), tuple(out[1])

    @cached_property
    def peak_steering_rates(self) -> tuple[float, float]:
        """The members' largest |delta_i dot| [rad/s]."""
        rates = [p.gait.peak_steering_rates for p in self.parts]
        return max(r[0] for r in rates), max(r[1] for r in rates)

    @cached_property
    def peak_shape_rates(self) -> tuple[float, float]:
        """The largest |gamma_i dot| [rad/s] and |d_i dot| [m/s]: the members' own (each
        sampled over its own cycle, so a long sequence is not undersampled)."""
        rates = [p.gait.peak_shape_rates for p in self.parts]
        return max(r[0] for r in rates), max(r[1] for r in rates)

    def mirrored(self) -> SequenceGait:
        """The mirror image (y -> -y) of every member, in the same order."""
        return compile_sequence([(p.gait.mirrored(), p.cycles) for p in self.parts],
                                name=self.name + "-mirrored",
                                description="mirror image of " + self.name)

    def to_dict(self) -> dict:
        """A TOML-ready sequence (every member written inline) that
        :func:`~rollerblader.gaits.load_gait` reads back."""
        return {"name": self.name, "description": self.description,
                "segment": [{"cycles": p.cycles, "gait": p.gait.to_dict()}
                            for p in self.parts]}

    def segment_summary(self, result) -> list[dict]:
        """The ``segments`` list of a run's JSON summary (see
        :func:`segment_displacements`).

        Parameters
        ----------
        result : SimResult
            A run of this sequence.
        """
        return [d.to_dict() for d in segment_displacements(result, self)]


# -- building ------------------------------------------------------------------------------
def _end_shape(gait: Gait, cycles: int) -> np.ndarray:
    return gait.path.before(cycles * gait.period).r


def _shape_text(r) -> str:
    return ", ".join(f"{n} = {v:.6g} {u}" for n, v, u in zip(SHAPE_NAMES, r, SHAPE_UNITS,
                                                             strict=True))


def _state_before(gait: Gait, tau: float) -> tuple[bool, bool]:
    """Which blades are down just before member time ``tau`` > 0."""
    sched, T = gait.schedule, gait.period
    cyc = tau - T * math.floor(tau / T)
    if cyc <= 1e-12 * T:
        cyc = T
    out = []
    for b in (0, 1):
        n = sum(1 for s in sched.switches[b] if s < cyc - 1e-12 * T)
        out.append(bool(sched.initially_down[b]) ^ (n % 2 == 1))
    return out[0], out[1]


def _check_join(prev: Part, nxt: Part, where: str, t: float) -> None:
    before = prev.gait.path.before(prev.duration)
    after = nxt.gait.path(0.0)
    r0, r1 = np.asarray(before.r), np.asarray(after.r)
    jump = np.abs(r1 - r0)
    if jump.max() > JOIN_TOL * (1.0 + np.abs(r0).max()):
        k = int(np.argmax(jump))
        raise ParameterError(
            where, f"{nxt.gait.name} starting at {_shape_text(r1)}",
            f"a gait that starts where the segment before it ({prev.gait.name}) ends at "
            f"t = {t:.6g} s, {_shape_text(r0)}: {SHAPE_NAMES[k]} would jump by "
            f"{r1[k] - r0[k]:+.6g} {SHAPE_UNITS[k]}, an infinite shape velocity")
    if prev.gait.steers or nxt.gait.steers:
        d0 = _steering_at(prev.gait, prev.duration, before=True)
        d1 = _steering_at(nxt.gait, 0.0)
        for b, name in enumerate(("delta1", "delta2")):
            if abs(d1[b] - d0[b]) > JOIN_TOL * (1.0 + abs(d0[b])):
                raise ParameterError(
                    where, f"{nxt.gait.name} starting at {name} = {d1[b]:.6g} rad",
                    f"a gait whose steering starts where the segment before it "
                    f"({prev.gait.name}) ends at t = {t:.6g} s, {name} = {d0[b]:.6g} rad: "
                    f"{name} would jump by {d1[b] - d0[b]:+.6g} rad, an infinite steering "
                    "rate")
    down_before = _state_before(prev.gait, prev.duration)
    down_after = nxt.gait.schedule.state(0.0)
    staying = [b for b in (0, 1) if down_before[b] and down_after[b]]
    if not staying:
        return
    rd0, rd1 = np.asarray(before.rdot), np.asarray(after.rdot)
    dj = np.abs(rd1 - rd0)
    if dj.max() > JOIN_TOL * (1.0 + max(np.abs(rd0).max(), np.abs(rd1).max())):
        k = int(np.argmax(dj))
        blades = " and ".join(_BLADES[b] for b in staying)
        raise ParameterError(
            where, f"{nxt.gait.name} starting with {SHAPE_NAMES[k]}dot = {rd1[k]:.6g} "
            f"{SHAPE_UNITS[k]}/s",
            f"a shape rate continuous at the join at t = {t:.6g} s ({prev.gait.name} ends "
            f"with {SHAPE_NAMES[k]}dot = {rd0[k]:.6g} {SHAPE_UNITS[k]}/s) while the "
            f"{blades} blade{'s' if len(staying) > 1 else ''} stay{'' if len(staying) > 1 else 's'} "
            "down: a jump in shape rate there needs an impulse across the blade (it would "
            "be dragged sideways); lift the blade at the join or make the rates meet")


def _steering_at(gait: Gait, t: float, before: bool = False) -> tuple[float, float]:
    """(delta1, delta2) [rad] of ``gait`` at ``t`` (its left limit with ``before``)."""
    out = []
    for segs in gait.steering_segments():
        hold = [s for s in segs if (s.start < t <= s.end if before else
                                    s.start <= t < s.end)] or [segs[-1 if before else 0]]
        out.append(float(hold[0].evaluate(t)[0]))
    return out[0], out[1]


@dataclass(frozen=True)
class Adaptive:
    """A segment that takes its shape from its place in a sequence: ``coast`` and
    ``brake`` (:data:`rollerblader.gaits.braking.ADAPTIVE`) start and end at the shape
    where the segment before ends (the first segment: where the next fixed one starts).

    Attributes
    ----------
    build : callable
        shape (gamma1 [rad], d1 [m], gamma2 [rad], d2 [m]) -> the Gait that starts and
        ends at it.
    alone : tuple of 4 floats
        The shape [rad, m, rad, m] it takes where no fixed segment gives one.
    """

    build: Callable[[tuple[float, float, float, float]], Gait]
    alone: tuple[float, float, float, float]


def _place(entries: list, index: int, prev_end: np.ndarray | None) -> Gait:
    """Resolve an adaptive entry (``coast``, ``brake``) at its place in the sequence."""
    gait = entries[index][0]
    if not isinstance(gait, Adaptive):
        return gait
    shape = prev_end
    if shape is None:  # the first segment: where the next fixed one starts
        nxt = next((g for g, _ in entries[index + 1:] if isinstance(g, Gait)), None)
        shape = np.asarray(gait.alone) if nxt is None else nxt.path(0.0).r
    return gait.build(tuple(float(v) for v in shape))


def compile_sequence(segments: Sequence, *, name: str = "sequence",
                     description: str = "", sources: Sequence[str] | None = None
                     ) -> SequenceGait:
    """Compile segments run back to back into one gait: :func:`gait_sequence` once the
    members named by a string are looked up (:mod:`rollerblader.gaits.library`).

    Parameters
    ----------
    segments : sequence of (Gait or Adaptive, int)
        Each a gait (or an :class:`Adaptive` segment, placed at the shape where the
        segment before ends) and its number of whole cycles (a positive integer).
    name : str
        The sequence's name.
    description : str
        One line.
    sources : sequence of str, optional
        How each segment was named (for messages); default ``"inline"``.

    Returns
    -------
    SequenceGait
        Period = the sum of cycles x period over the segments [s].

    Raises
    ------
    ParameterError
        Naming ``segment[i]`` for a bad entry, a jump in shape at a join, or a jump in
        shape rate while a blade stays down (see the module's docstring).
    """
    entries = list(segments)
    if not entries:
        raise ParameterError("segment", entries, "at least one [[segment]]")
    resolved: list[tuple] = []
    for i, entry in enumerate(entries):
        where = f"segment[{i}]"
        if not (isinstance(entry, (tuple, list)) and len(entry) == 2):
            raise ParameterError(where, entry, "a (gait, cycles) pair")
        g, n = entry
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) \
                or not 1 <= n <= MAX_CYCLES:
            raise ParameterError(where + ".cycles", n, f"a whole number of cycles in "
                                 f"1..{MAX_CYCLES} (fractions would end a gait mid-stroke)")
        if not isinstance(g, (Adaptive, Gait)):
            raise ParameterError(where + ".gait", g, "a Gait or a built-in gait's name")
        resolved.append((g, int(n)))
    parts: list[Part] = []
    t = 0.0
    src = list(sources) if sources is not None else ["inline"] * len(resolved)
    for i, (_, n) in enumerate(resolved):
        prev_end = None if not parts else _end_shape(parts[-1].gait, parts[-1].cycles)
        try:
            g = _place(resolved, i, prev_end)
        except ParameterError as exc:  # coast or brake cannot stand here
            raise exc.renamed(f"segment[{i}].{exc.field}") from None
        parts.append(Part(g, n, t, src[i]))
        t = parts[-1].end
        if i:
            _check_join(parts[i - 1], parts[i], f"segment[{i}]", parts[i].start)
    try:  # the wrap, last segment -> first (one segment: the member's own wrap)
        _check_join(parts[-1], parts[0], "segment[0]", t)
    except ParameterError as exc:
        raise ParameterError(
            exc.field, exc.value, exc.allowed + " (this is the wrap: a sequence "
            "repeats like any gait, so it must end at the shape it starts from)"
        ) from None
    ptuple = tuple(parts)
    return SequenceGait(name, SequenceLeg(0, ptuple), SequenceLeg(1, ptuple), t,
                        description, family="sequence", parts=ptuple)


# -- results -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SegmentDisplacement:
    """How far one segment of a run moved the robot.

    Attributes
    ----------
    index : int
        The segment's place in the sequence (``segment[index]``).
    repeat : int
        Which pass through the sequence (0 for the first; a run of several sequence
        cycles passes through every segment each cycle).
    gait : str
        The member's name.
    cycles : int
        The member's cycles.
    t_start, t_end : float
        When the segment started and ended in the run [s] (``t_end`` is the run's end
        for a segment the run cut short).
    start_pose, end_pose : (float, float, float)
        (x [m], y [m], theta [rad]) at ``t_start`` and ``t_end``, world frame.
    complete : bool
        False when the run ended inside the segment.
    """

    index: int
    repeat: int
    gait: str
    cycles: int
    t_start: float
    t_end: float
    start_pose: tuple[float, float, float]
    end_pose: tuple[float, float, float]
    complete: bool = True

    @property
    def world(self) -> tuple[float, float, float]:
        """(dx [m], dy [m], dtheta [rad]) in the world frame."""
        return tuple(float(b - a) for a, b in zip(self.start_pose, self.end_pose,
                                                  strict=True))

    @property
    def body(self) -> tuple[float, float, float]:
        """(forward [m], left [m], dtheta [rad]): (dx, dy) in the body frame at the
        segment's start."""
        dx, dy, dth = self.world
        c, s = math.cos(self.start_pose[2]), math.sin(self.start_pose[2])
        return c * dx + s * dy, -s * dx + c * dy, dth

    def to_dict(self) -> dict:
        """The entry of the summary's ``segments`` list (docs/results.md)."""
        w, b = self.world, self.body
        return {"index": self.index, "repeat": self.repeat, "gait": self.gait,
                "cycles": self.cycles, "t_start": self.t_start, "t_end": self.t_end,
                "complete": self.complete,
                "displacement": {"x": w[0], "y": w[1], "theta": w[2],
                                 "distance": math.hypot(w[0], w[1])},
                "body_displacement": {"x": b[0], "y": b[1], "theta": b[2]}}


def _pose_at(result, t: float) -> tuple[float, float, float]:
    """(x, y, theta) at ``t`` [s]: the sample there, or cubic Hermite interpolation
    between the two samples around it (from the poses and their rates)."""
    ts = result.t
    k = int(np.searchsorted(ts, t))
    for j in (k - 1, k):
        if 0 <= j < len(ts) and abs(ts[j] - t) <= 1e-9 * max(1.0, abs(t)):
            return tuple(float(v) for v in result.q[j, :3])
    k = min(max(k, 1), len(ts) - 1)
    t0, t1 = ts[k - 1], ts[k]
    h = t1 - t0
    s = (t - t0) / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    q = (h00 * result.q[k - 1, :3] + h10 * h * result.qdot[k - 1, :3]
         + h01 * result.q[k, :3] + h11 * h * result.qdot[k, :3])
    return tuple(float(v) for v in q)


def segment_displacements(result, sequence: SequenceGait | None = None
                          ) -> list[SegmentDisplacement]:
    """Each segment's displacement in a run of a sequence.

    Parameters
    ----------
    result : SimResult
        A run of ``sequence`` (any number of sequence cycles, whole or not).
    sequence : SequenceGait, optional
        The sequence; default ``result.gait``.

    Returns
    -------
    list of SegmentDisplacement
        In time order, one per segment passed (a run of n sequence cycles passes each
        segment n times). Poses at segment boundaries are the run's samples there (the
        default sampling rate puts a sample on every boundary of gaits with periods of
        whole hundredths of a second); between samples, a cubic Hermite interpolation
        from the poses and their rates.
    """
    seq = result.gait if sequence is None else sequence
    if not isinstance(seq, SequenceGait):
        raise ParameterError("sequence", getattr(seq, "name", seq), "a gait sequence "
                             "(SequenceGait)")
    t_end = float(result.t[-1])
    D = seq.period
    out: list[SegmentDisplacement] = []
    for rep in range(max(1, math.ceil(t_end / D - 1e-9))):
        for i, part in enumerate(seq.parts):
            t0 = rep * D + part.start
            if t0 >= t_end - 1e-9 * max(1.0, t_end):
                return out
            t1 = rep * D + part.end
            complete = t1 <= t_end + 1e-9 * max(1.0, t_end)
            t1 = min(t1, t_end)
            out.append(SegmentDisplacement(i, rep, part.gait.name, part.cycles, t0, t1,
                                           _pose_at(result, t0), _pose_at(result, t1),
                                           complete))
    return out


__all__ = ["JOIN_TOL", "Adaptive", "Part", "SegmentDisplacement", "SequenceGait",
           "SequenceLeg", "compile_sequence", "segment_displacements"]
