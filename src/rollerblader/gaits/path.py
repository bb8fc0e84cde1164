"""Numeric form of a prescribed shape path r(t) and of a contact schedule.

Every gait, whatever its family, compiles to these two objects, which the simulator's
compiled kernels evaluate without calling back into Python:

* :class:`ShapePath`: each shape variable (gamma1, d1, gamma2, d2) is a periodic piecewise
  function; each piece is a cubic polynomial plus one sinusoid in the local time
  ``tau = t - tau0``. This is exact for the paper's sinusoidal gaits (Eq. 18), for the
  cosine strokes of Type I gaits, and for cubic splines through recorded joint data.
  Pieces that cover the same time add up (layers): a Fourier series is one layer per
  harmonic, each over the whole period.
* :class:`ContactSchedule`: per blade, whether it is down at t = 0+ and the instants in the
  cycle at which it switches (touchdown or liftoff).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

# Columns of one row of the segment table that the compiled evaluator
# (rollerblader.model.kernels.shape_eval) reads, in this order.
SEGMENT_COLUMNS = ("start", "end", "tau0", "c0", "c1", "c2", "c3", "amplitude", "omega",
                   "phase")


@dataclass(frozen=True)
class Segment:
    """One piece of one shape variable, valid for ``start <= t mod period < end``.

    value(t) = c0 + c1 tau + c2 tau^2 + c3 tau^3 + amplitude sin(omega tau + phase),
    tau = t - tau0 (t taken modulo the variable's period).

    Parameters
    ----------
    start, end : float
        Where the piece is valid, ``start <= t mod period < end`` [s].
    tau0 : float
        Origin of the local time tau = t - tau0 [s].
    poly : (float, float, float, float)
        Polynomial coefficients (c0, c1, c2, c3) in tau, in units of the variable
        ([rad] or [m]) per s^k.
    amplitude : float
        Amplitude of the sine, in units of the variable ([rad] or [m]).
    omega : float
        Angular frequency of the sine [rad/s].
    phase : float
        Phase of the sine at tau = 0 [rad].
    """

    start: float
    end: float
    tau0: float = 0.0
    poly: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    amplitude: float = 0.0
    omega: float = 0.0
    phase: float = 0.0

    def row(self) -> list[float]:
        """The piece as one row of the segment table (columns ``SEGMENT_COLUMNS``)."""
        return [self.start, self.end, self.tau0, *self.poly, self.amplitude, self.omega,
                self.phase]

    def evaluate(self, tt: float) -> tuple[float, float, float]:
        """Value and first two derivatives at ``tt`` (t modulo the period).

        Parameters
        ----------
        tt : float
            Time modulo the variable's period [s].
        """
        tau = tt - self.tau0
        c0, c1, c2, c3 = self.poly
        a, w, ph = self.amplitude, self.omega, self.phase
        s, c = math.sin(w * tau + ph), math.cos(w * tau + ph)
        return (c0 + tau * (c1 + tau * (c2 + tau * c3)) + a * s,
                c1 + tau * (2 * c2 + 3 * c3 * tau) + a * w * c,
                2 * c2 + 6 * c3 * tau - a * w * w * s)

    def shifted(self, dt: float, period: float) -> list[Segment]:
        """This piece moved later by ``dt`` and wrapped into ``[0, period)``.

        Parameters
        ----------
        dt : float
            How much later [s].
        period : float
            The variable's period [s].
        """
        start, end, tau0 = self.start + dt, self.end + dt, self.tau0 + dt
        k = math.floor(start / period)
        start, end, tau0 = start - k * period, end - k * period, tau0 - k * period
        kw = dict(poly=self.poly, amplitude=self.amplitude, omega=self.omega,
                  phase=self.phase)
        if end <= period + 1e-15 * period:
            return [Segment(start, min(end, period), tau0, **kw)]
        return [Segment(start, period, tau0, **kw),
                Segment(0.0, end - period, tau0 - period, **kw)]


class ShapeSample(NamedTuple):
    """The shape r = (gamma1, d1, gamma2, d2) and its first two time derivatives.

    Attributes
    ----------
    r : numpy.ndarray, shape (..., 4)
        The shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
    rdot : numpy.ndarray, shape (..., 4)
        Its time derivative [rad/s, m/s].
    rddot : numpy.ndarray, shape (..., 4)
        Its second time derivative [rad/s^2, m/s^2].
    """

    r: np.ndarray
    rdot: np.ndarray
    rddot: np.ndarray


@dataclass(frozen=True)
class ShapePath:
    """A prescribed shape trajectory r(t), one periodic piecewise function per variable.

    Parameters
    ----------
    periods : tuple of floats
        Period of each variable [s]; ``math.inf`` for a path that does not repeat. Four
        variables (gamma1, d1, gamma2, d2), or six with the blades' steering angles
        (delta1, delta2) after them.
    segments : tuple of tuples of Segment
        The pieces of each variable; together they must cover one period. Pieces that
        cover the same times are summed there (layers, e.g. a Fourier series' harmonics).
    """

    periods: tuple[float, ...]
    segments: tuple[tuple[Segment, ...], ...]

    def table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The arrays ``(rows, first_row, periods)`` that the compiled evaluator reads."""
        return self._table

    @cached_property
    def _table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows: list[list[float]] = []
        first = [0]
        for segs in self.segments:
            rows.extend(s.row() for s in sorted(segs, key=lambda s: s.start))
            first.append(len(rows))
        return (np.array(rows, dtype=np.float64), np.array(first, dtype=np.int64),
                np.array(self.periods, dtype=np.float64))

    def before(self, t: float) -> ShapeSample:
        """The left limit r(t-), r'(t-), r''(t-) at time ``t`` > 0: the piece that ends at
        ``t`` rather than the one that starts there (shape rates just before an event).

        Parameters
        ----------
        t : float
            Time [s], > 0.
        """
        out = np.zeros((3, len(self.periods)))
        for k, (p, segs) in enumerate(zip(self.periods, self.segments, strict=True)):
            tt = t - p * math.floor(t / p) if math.isfinite(p) else t
            if tt == 0.0 and t > 0.0 and math.isfinite(p):
                tt = p
            hold = [s for s in segs if s.start < tt <= s.end] or [segs[0]]
            out[:, k] = np.sum([s.evaluate(tt) for s in hold], axis=0)
        return ShapeSample(out[0], out[1], out[2])

    def __call__(self, t: float | np.ndarray) -> ShapeSample:
        """Evaluate r, r' and r'' at time(s) ``t`` [s]; arrays have shape (..., n), n the
        number of shape variables (4; 6 for a path with the blades' steering)."""
        from ..model.kernels import shape_eval_many

        rows, first, periods = self.table()
        tt = np.asarray(t, dtype=np.float64)
        flat = np.ascontiguousarray(tt.reshape(-1))
        n = len(self.periods)
        out = np.empty((3, flat.size, n))
        shape_eval_many(rows, first, periods, flat, out)
        shape = tt.shape + (n,)
        return ShapeSample(out[0].reshape(shape), out[1].reshape(shape),
                           out[2].reshape(shape))


class ContactEvent(NamedTuple):
    """A scheduled contact change: at time ``t`` [s], ``blade`` (0 left, 1 right) goes
    ``kind`` ("touchdown" or "liftoff").

    Attributes
    ----------
    t : float
        Time of the change [s].
    blade : int
        0 for the left blade (leg 1), 1 for the right one.
    kind : {"touchdown", "liftoff"}
        What happens.
    """

    t: float
    blade: int
    kind: str


@dataclass(frozen=True)
class ContactSchedule:
    """Which blades are on the ground, over a cycle of length ``period`` [s].

    Parameters
    ----------
    period : float
        Cycle period [s].
    initially_down : (bool, bool)
        Whether each blade is down at t = 0+ (after any switch at t = 0).
    switches : (tuple of float, tuple of float)
        Per blade, the instants in ``(0, period]`` at which it switches; a switch at the
        cycle's end is one at the next cycle's start. Their number must be even.
    """

    period: float
    initially_down: tuple[bool, bool]
    switches: tuple[tuple[float, ...], tuple[float, ...]]

    def state(self, t: float) -> tuple[bool, bool]:
        """Which blades are down just after time ``t`` (right-continuous).

        Parameters
        ----------
        t : float
            Time [s].
        """
        cyc = t - self.period * math.floor(t / self.period)
        out = []
        for blade in (0, 1):
            n = sum(1 for s in self.switches[blade] if s <= cyc and s < self.period)
            out.append(bool(self.initially_down[blade]) ^ (n % 2 == 1))
        return out[0], out[1]

    def events(self, t_start: float, t_end: float) -> list[ContactEvent]:
        """The switches in ``(t_start, t_end]`` in time order; a liftoff comes before a
        touchdown at the same instant (the model's ordering rule).

        Parameters
        ----------
        t_start, t_end : float
            The interval [s].
        """
        evs: list[ContactEvent] = []
        k0 = math.floor(t_start / self.period) - 1
        k1 = math.ceil(t_end / self.period) + 1
        for blade in (0, 1):
            for k in range(k0, k1 + 1):
                for s in self.switches[blade]:
                    t = k * self.period + s
                    if t_start < t <= t_end:
                        down_after = self.state(t)[blade]
                        evs.append(ContactEvent(t, blade,
                                                "touchdown" if down_after else "liftoff"))
        evs.sort(key=lambda e: (e.t, 0 if e.kind == "liftoff" else 1, e.blade))
        return evs

    @property
    def always(self) -> bool:
        """True when no blade ever switches (a Type II or fixed-contact gait)."""
        return not (self.switches[0] or self.switches[1])
