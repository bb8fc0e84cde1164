"""Type I legs: a sequence of PUSH, COAST and RETURN phases (the paper's GAIT 1 and 2).

* PUSH (blade down): d goes from ``d_start`` to ``d_end`` along
  d = d_start + (d_end - d_start) (1 - cos(pi s)) / 2, s the fraction of the phase elapsed.
* COAST (blade down): d is held.
* RETURN (blade up): d goes back along the mirror profile while the blade is carried
  through the air. The planar model only needs to know that the blade is up; how high it
  is lifted is the hardware layer's lift profile (rollerblader.hardware.lift), which
  applies to the contact schedule of any gait.

gamma is held fixed for the whole gait. The leg's cycle starts ``offset`` (a fraction of
the gait period) after t = 0, so two legs half a cycle apart have offsets 0 and 0.5.
A blade touches down where a RETURN ends and lifts off where the last phase on the
ground before a RETURN ends.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from .._validation import ParameterError, check_keys, finite
from .gait import Leg
from .limits import GAMMA_LIMIT, LEG_REACH
from .path import Segment

PHASE_KINDS = ("PUSH", "COAST", "RETURN")
DOWN_IN = {"PUSH": True, "COAST": True, "RETURN": False}


@dataclass(frozen=True)
class Phase:
    """One phase of a Type I leg: ``kind`` in PUSH, COAST, RETURN, lasting ``duration``
    (a fraction of the gait period).

    Attributes
    ----------
    kind : {"PUSH", "COAST", "RETURN"}
        What the leg does.
    duration : float
        How long, as a fraction of the gait period, in (0, 1].
    """

    kind: str
    duration: float

    def check(self, where: str) -> None:
        """Raise a ParameterError for an unknown kind or a duration outside (0, 1].

        Parameters
        ----------
        where : str
            The phase's name in messages (e.g. ``"gait.left.phases[0]"``).
        """
        if self.kind not in PHASE_KINDS:
            raise ParameterError(where + ".kind", self.kind, f"one of {', '.join(PHASE_KINDS)}")
        finite(where + ".duration", self.duration, low=0.0, low_open=True, high=1.0)

    @property
    def down(self) -> bool:
        return DOWN_IN[self.kind]


@dataclass(frozen=True)
class StrokeLeg(Leg):
    """A leg that pushes, coasts and returns through the air.

    Parameters
    ----------
    gamma : float
        Leg angle, held fixed [rad] (leg 1: positive sweeps it back).
    phases : tuple of Phase
        The leg's cycle, in order; durations add up to 1.
    d_start, d_end : float
        Reach at the start and at the end of PUSH [m].
    offset : float
        When the leg's first phase starts, as a fraction of the gait period in [0, 1).
    """

    gamma: float
    phases: tuple[Phase, ...]
    d_start: float = 0.27
    d_end: float = 0.42
    offset: float = 0.0

    def __post_init__(self) -> None:
        # any sequence of phases (a list, a tuple, ...) is kept as a tuple
        if isinstance(self.phases, Sequence) and not isinstance(self.phases, str):
            object.__setattr__(self, "phases", tuple(self.phases))

    # -- the Leg interface -------------------------------------------------------------
    def check(self, where, period):
        """Raise a ParameterError for a field out of range or phases that do not fill the cycle.

        Parameters
        ----------
        where : str
            The leg's name in messages (e.g. ``"gait.left"``).
        period : float
            The gait's cycle period T [s].
        """
        finite(where + ".gamma", self.gamma, low=-GAMMA_LIMIT, high=GAMMA_LIMIT,
               low_open=True, high_open=True)
        for name in ("d_start", "d_end"):
            finite(f"{where}.{name}", getattr(self, name), low=LEG_REACH[0], high=LEG_REACH[1])
        if self.d_start == self.d_end:
            raise ParameterError(where + ".d_end", self.d_end, "a reach different from "
                                 f"d_start = {self.d_start} (a PUSH has to move the leg)")
        finite(where + ".offset", self.offset, low=0.0, high=1.0, high_open=True)
        if not isinstance(self.phases, tuple):
            raise ParameterError(where + ".phases", self.phases, "a sequence of phases")
        if not self.phases:
            raise ParameterError(where + ".phases", self.phases, "at least one phase")
        for i, ph in enumerate(self.phases):
            if not isinstance(ph, Phase):
                raise ParameterError(f"{where}.phases[{i}]", ph, "a Phase")
            ph.check(f"{where}.phases[{i}]")
        total = sum(ph.duration for ph in self.phases)
        if abs(total - 1.0) > 1e-9:
            raise ParameterError(where + ".phases", [ph.duration for ph in self.phases],
                                 f"durations that add up to 1 (one cycle), not {total:.6g}")
        # the reach must be continuous around the cycle: PUSH from d_start, RETURN from d_end
        at_start = True  # where the leg is at the beginning of its cycle (d_start)
        kinds = [ph.kind for ph in self.phases]
        # find the reach at the cycle's start from the first moving phase
        for k in kinds:
            if k != "COAST":
                at_start = k == "PUSH"
                break
        else:
            raise ParameterError(where + ".phases", kinds, "at least one PUSH and one RETURN")
        pos = at_start
        for i, k in enumerate(kinds):
            if k == "PUSH" and not pos:
                raise ParameterError(f"{where}.phases[{i}]", k, "a PUSH that starts at d_start "
                                     "(after a RETURN): two PUSHes need a RETURN between")
            if k == "RETURN" and pos:
                raise ParameterError(f"{where}.phases[{i}]", k, "a RETURN that starts at d_end "
                                     "(after a PUSH): two RETURNs need a PUSH between")
            if k == "PUSH":
                pos = False
            elif k == "RETURN":
                pos = True
        if pos != at_start:
            raise ParameterError(where + ".phases", kinds, "a cycle that ends at the reach it "
                                 "starts from (as many PUSHes as RETURNs)")

    def gamma_segments(self, period):
        """gamma [rad], held fixed over the cycle, as one piece.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """
        return (Segment(0.0, period, 0.0, (self.gamma, 0.0, 0.0, 0.0)),)

    def _phase_times(self, period):
        t = 0.0
        for ph in self.phases:
            yield ph, t, t + ph.duration * period
            t += ph.duration * period

    def d_segments(self, period):
        """The pieces of d [m] over the cycle: PUSH and RETURN eased ((1 - cos)/2), COAST held.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """
        segs: list[Segment] = []
        kinds = [ph.kind for ph in self.phases]
        d = self.d_start if next(k for k in kinds if k != "COAST") == "PUSH" else self.d_end
        for ph, t0, t1 in self._phase_times(period):
            if ph.kind == "COAST":
                piece = Segment(t0, t1, t0, (d, 0.0, 0.0, 0.0))
            else:
                target = self.d_end if ph.kind == "PUSH" else self.d_start
                # d + (target - d)(1 - cos(pi s))/2 = mid - half sin(pi s + pi/2)
                half = 0.5 * (target - d)
                piece = Segment(t0, t1, t0, (d + half, 0.0, 0.0, 0.0), -half,
                                math.pi / (t1 - t0), 0.5 * math.pi)
                d = target
            segs.extend(piece.shifted(self.offset * period, period))
        return tuple(sorted(segs, key=lambda s: s.start))

    def switches(self, period):
        """Whether the blade is down at t = 0+, and the contact changes in (0, period] [s]:
        liftoff at the start of RETURN, touchdown at its end.

        Parameters
        ----------
        period : float
            The gait's cycle period T [s].
        """
        times = []
        phases = list(self._phase_times(period))
        n = len(phases)
        for i, (ph, _, t1) in enumerate(phases):
            nxt = phases[(i + 1) % n][0]
            if ph.down != nxt.down:
                t = (t1 + self.offset * period) % period
                times.append(period if t < 1e-12 * period else t)
        # down at t = 0+: the phase in force at leg-time (0 - offset) mod period
        lt = (-self.offset * period) % period
        if period - lt < 1e-12 * period:
            lt = 0.0
        down0 = next(ph.down for ph, t0, t1 in phases if t0 <= lt < t1)
        return down0, tuple(sorted(times))

    # -- extras ------------------------------------------------------------------------
    @property
    def duty_factor(self) -> float:
        """Fraction of the cycle the blade spends on the ground (computed)."""
        return sum(ph.duration for ph in self.phases if ph.down)

    def mirrored(self) -> StrokeLeg:
        return StrokeLeg(-self.gamma, self.phases, self.d_start, self.d_end, self.offset)

    def to_dict(self):
        return {"type": "stroke", "gamma": self.gamma, "d_start": self.d_start,
                "d_end": self.d_end, "offset": self.offset,
                "phases": [{"kind": p.kind, "duration": p.duration} for p in self.phases]}

    @classmethod
    def from_dict(cls, table: dict, where: str, period: float = 1.0) -> StrokeLeg:
        """A stroke leg from a gait file's leg table (``type = "stroke"``).

        Parameters
        ----------
        table : dict
            The table: ``gamma`` [rad], ``phases`` (a list of ``{ kind, duration }``),
            optionally ``d_start``, ``d_end`` [m] and ``offset`` (fraction of the cycle).
        where : str
            The table's name in messages (e.g. ``"gait.left"``).
        period : float, optional
            The gait's period [s].
        """
        check_keys(where, table, {"type", "gamma", "d_start", "d_end", "offset", "phases"},
                   {"gamma", "phases"})
        phases = table["phases"]
        if not isinstance(phases, list) or not phases:
            raise ParameterError(where + ".phases", phases,
                                 "a list of tables with kind and duration")
        out = []
        for i, ph in enumerate(phases):
            w = f"{where}.phases[{i}]"
            if not isinstance(ph, dict):
                raise ParameterError(w, ph, "a table with kind and duration")
            check_keys(w, ph, {"kind", "duration"}, {"kind", "duration"})
            kind = ph["kind"].upper() if isinstance(ph["kind"], str) else ph["kind"]
            p = Phase(kind, ph["duration"])
            p.check(w)
            out.append(p)
        kw = {k: table[k] for k in ("d_start", "d_end", "offset") if k in table}
        for k, v in kw.items():
            finite(f"{where}.{k}", v)
        return cls(gamma=finite(where + ".gamma", table["gamma"]), phases=tuple(out), **kw)
