"""Singular configurations along a gait: where both blades are down and their axle lines
coincide (both legs along the body y axis, sin gamma1 = sin gamma2 = 0).

Before a run, the instants at which the prescribed shape path passes through such a
configuration are found, with the sign that keeps the simulator's normalised fibre basis
continuous through each. Before a two-blade piece is integrated, the shape velocities at
its instants are checked against what the constraints can accept there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import RollerbladerError
from ..gaits.path import ShapePath
from ..model.kernels import body_terms, fibre_both

# |sin gamma| below this at both legs counts as the singular configuration.
SINGULAR_SIN = 1e-7
# Largest incompatible shape velocity [m/s] tolerated at a singular instant.
COMPATIBILITY_TOL = 1e-7


class SingularConfigurationError(RollerbladerError):
    """The gait reaches a singular configuration with shape velocities that the blades
    cannot accept without sliding (or holds one for a whole interval)."""


@dataclass(frozen=True)
class SingularInstants:
    """Singular instants of a piece and the basis sign on each sub-piece.

    ``signs`` has one more entry than ``times``: signs[k] holds before times[k].

    Attributes
    ----------
    times : numpy.ndarray, shape (n,)
        Singular instants [s], sorted.
    signs : numpy.ndarray, shape (n + 1,)
        Basis sign (+1 or -1) on each sub-piece.
    """

    times: np.ndarray
    signs: np.ndarray


def _f(path: ShapePath, t):
    r = path(t).r
    return np.sin(r[..., 0]) ** 2 + np.sin(r[..., 2]) ** 2


def _time_scale(path: ShapePath) -> float | None:
    """The time [s] over which the scan takes 512 samples: the shortest of the gammas'
    periods, of their periods per piece (a gait sequence's period is the whole sequence,
    with pieces of its members' cycles) and of their sinusoids' own periods. Only the
    gammas decide whether a shape is singular."""
    scales = []
    for k in (0, 2):
        period, segs = path.periods[k], path.segments[k]
        if math.isfinite(period):
            scales.append(period / max(1, len({s.start for s in segs})))
        scales += [2 * math.pi / abs(s.omega) for s in segs if s.amplitude and s.omega]
    return min(scales) if scales else None


# A shape variable farther than this [rad] from every multiple of pi over a whole piece
# keeps sin^2 above 1e-4 there (sin^2 0.02 = 4.0e-4): no sample of the piece can be a
# candidate of the scan, which looks only at samples with f <= 1e-4.
REACH_MARGIN = 0.02
# A piece longer than this fraction of its variable's period is cut into up to
# SUBDIVIDE parts before it is bounded (a single sinusoid over the period bounds loosely).
SUBDIVIDE = 64


def _reach(path: ShapePath, k: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Where shape variable ``k`` (0: gamma1, 2: gamma2) can come within REACH_MARGIN of a
    multiple of pi: interval edges (m + 1,) in the variable's own time (t modulo its
    period), whether each of the m intervals can (m,), and the period [s].

    Each interval lies inside pieces of the path; on it the variable is the sum of the
    pieces' polynomial-plus-sine functions, whose rate is bounded by
    |c1| + 2 |c2| T + 3 |c3| T^2 + |a omega| (T the largest |tau| on the interval), so
    the variable stays within (rate bound) x (half the width) of its value at the middle.
    An interval that no piece covers, or whose summed pieces disagree with the path's
    own value at the middle, counts as reachable (nothing is skipped on a guess)."""
    rows, first, periods = path.table()
    R = rows[first[k]:first[k + 1]]
    period = float(periods[k])
    if R.shape[0] == 0:
        return np.array([-np.inf, np.inf]), np.array([True]), period
    edges = np.unique(np.concatenate([R[:, 0], R[:, 1]]))
    width = np.diff(edges)
    span = period if math.isfinite(period) else float(edges[-1] - edges[0]) or 1.0
    parts = np.clip(np.ceil(width / (span / SUBDIVIDE)), 1, SUBDIVIDE).astype(np.int64)
    owner = np.repeat(np.arange(width.size), parts)
    offset = np.arange(owner.size) - np.repeat(np.cumsum(parts) - parts, parts)
    lo = edges[owner] + width[owner] * offset / parts[owner]
    hi = np.append(lo[1:], edges[-1])
    # (row, interval) pairs: every interval inside [start, end) of the row
    i0 = np.searchsorted(lo, R[:, 0], side="left")
    i1 = np.searchsorted(hi, R[:, 1], side="right")
    count = np.maximum(i1 - i0, 0)
    row = np.repeat(np.arange(R.shape[0]), count)
    ivl = np.repeat(i0, count) + (np.arange(row.size) - np.repeat(np.cumsum(count) - count,
                                                                  count))
    a, b = lo[ivl], hi[ivl]
    mid = 0.5 * (lo + hi)
    tau0, c1, c2, c3 = R[row, 2], R[row, 4], R[row, 5], R[row, 6]
    amp, om, ph = R[row, 7], R[row, 8], R[row, 9]
    T = np.maximum(np.abs(a - tau0), np.abs(b - tau0))
    rate = np.abs(c1) + 2 * np.abs(c2) * T + 3 * np.abs(c3) * T**2 + np.abs(amp * om)
    tm = mid[ivl] - tau0
    value = R[row, 3] + tm * (c1 + tm * (c2 + tm * c3)) + amp * np.sin(om * tm + ph)
    bound = np.zeros(lo.size)
    total = np.zeros(lo.size)
    covered = np.zeros(lo.size, dtype=bool)
    np.add.at(bound, ivl, rate * 0.5 * (b - a))
    np.add.at(total, ivl, value)
    covered[ivl] = True
    own = path(mid).r[:, k]
    with np.errstate(invalid="ignore"):
        dist = np.abs(own - math.pi * np.round(own / math.pi))
        agree = np.abs(total - own) <= 1e-9 * (1.0 + np.abs(own))
        reach = ~(covered & agree & (dist > (bound * (1 + 1e-9) + REACH_MARGIN)))
    return np.append(lo, edges[-1]), reach, period


def scan(path: ShapePath, t0: float, t1: float, P: np.ndarray,
         window: float, *, prune: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """All instants in [t0, t1] where the shape is singular, and at each the factor (+1 or
    -1) by which the two-blade basis direction flips as the path crosses it.

    The path is sampled at 512 points per time scale (:func:`_time_scale`), and every
    local minimum of sin^2 gamma1 + sin^2 gamma2 below 1e-4 is refined to its instant.
    With ``prune`` (the default) only the samples that can be such a candidate are
    evaluated: those in pieces where both gammas can come within 0.02 rad of a multiple
    of pi, by a bound on each piece's rate (:func:`_reach`). The rest cannot be
    candidates (there sin^2 of one gamma alone exceeds 4e-4), so the instants found are
    exactly those of the full sampling (``prune=False``), at a fraction of the cost on a
    servo-followed gait (hundreds of short spline pieces per cycle, most far from
    gamma = 0).

    Parameters
    ----------
    path : ShapePath
        The gait's shape path.
    t0, t1 : float
        The interval [s].
    P : numpy.ndarray, shape (5,)
        Robot parameters ``[M, Ic, Ip, m, b]``.
    window : float
        Distance either side of each singular instant at which the basis is compared to
        find its flip [s].
    prune : bool
        Skip the samples that cannot be candidates (False: evaluate every sample).
    """
    base = _time_scale(path) or (t1 - t0)
    n = max(16, int(math.ceil(512 * (t1 - t0) / base)) + 1)
    step = (t1 - t0) / (n - 1)

    def at(i):  # the sample times of np.linspace(t0, t1, n), by index
        return np.where(i == n - 1, t1, np.asarray(i, dtype=float) * step + t0)

    idx = _candidate_samples(path, t0, t1, n, step) if prune else np.arange(n)
    grid = at(idx)
    f = _f(path, grid)
    thr = SINGULAR_SIN**2
    found: list[float] = []
    adjacent = np.diff(idx) == 1
    left = np.concatenate([[np.inf], np.where(adjacent, f[:-1], np.inf)])
    right = np.concatenate([np.where(adjacent, f[1:], np.inf), [np.inf]])
    candidates = np.nonzero((f <= left) & (f <= right) & (f <= 1e-4))[0]
    if len(candidates):
        from scipy.optimize import brentq, minimize_scalar  # late: a light import
    h1 = float(at(1)) - float(at(0))
    for j in candidates:
        i = int(idx[j])
        lo, hi = float(at(max(i - 1, 0))), float(at(min(i + 1, n - 1)))
        if f[j] == 0.0:
            ts = float(grid[j])
        else:
            g = lambda t: math.sin(float(path(t).r[0]))  # noqa: E731
            if g(lo) * g(hi) < 0:
                ts = brentq(g, lo, hi, xtol=1e-15)
            else:
                res = minimize_scalar(lambda t: float(_f(path, t)), bounds=(lo, hi),
                                      method="bounded", options={"xatol": 1e-14})
                ts = float(res.x)
                if _f(path, t0) < thr and abs(ts - t0) < 2 * h1:
                    ts = t0
        if _f(path, ts) >= thr:
            continue
        if found and abs(ts - found[-1]) < 1e-9:
            continue
        found.append(ts)
    times = np.array(sorted(found))
    flips = np.ones(len(times))
    b = P[4]
    wts = np.array([1 / b**2, 1 / b**2, 1.0])
    for k, ts in enumerate(times):
        za, zb = _basis(path, ts - window, P), _basis(path, ts + window, P)
        flips[k] = -1.0 if float(np.sum(wts * za * zb)) < 0 else 1.0
    return times, flips


def _candidate_samples(path: ShapePath, t0: float, t1: float, n: int,
                       step: float) -> np.ndarray:
    """Indices (sorted) of the samples t0 + i step, i = 0 .. n - 1, that lie where both
    gammas can come near a multiple of pi (:func:`_reach`), with one sample of margin
    either side of every such stretch."""
    keep = None
    for k in (0, 2):
        edges, reach, period = _reach(path, k)
        # the reachable stretches in the variable's own time, merged
        r = np.concatenate([[False], reach, [False]]).astype(np.int8)
        starts = edges[np.flatnonzero(np.diff(r) == 1)]
        ends = edges[np.flatnonzero(np.diff(r) == -1)]
        if math.isfinite(period):
            # t modulo the period lies in [0, period): what no piece covers is reachable
            starts = np.clip(np.concatenate([starts, [0.0, edges[-1]]]), 0.0, period)
            ends = np.clip(np.concatenate([ends, [edges[0], period]]), 0.0, period)
            c = np.arange(math.floor(t0 / period) - 1, math.ceil(t1 / period) + 2) * period
            a = (c[:, None] + starts[None, :]).ravel()
            b = (c[:, None] + ends[None, :]).ravel()
        else:
            a = np.concatenate([starts, [-np.inf, edges[-1]]])
            b = np.concatenate([ends, [edges[0], np.inf]])
        with np.errstate(invalid="ignore"):
            i0 = np.clip(np.floor((a - t0) / step) - 1, 0, n)
            i1 = np.clip(np.ceil((b - t0) / step) + 2, 0, n)   # exclusive
        ok = i1 > i0
        i0, i1 = i0[ok].astype(np.int64), i1[ok].astype(np.int64)
        mask = np.zeros(n + 1, dtype=np.int64)
        np.add.at(mask, i0, 1)
        np.add.at(mask, i1, -1)
        inside = np.cumsum(mask[:-1]) > 0
        keep = inside if keep is None else keep & inside
    return np.flatnonzero(keep)


def check_piece(path: ShapePath, ta: float, tb: float, times: np.ndarray, P: np.ndarray,
                gait_name: str) -> None:
    """Raise :class:`SingularConfigurationError` if a two-blade piece holds a singular
    configuration throughout, or reaches one with incompatible shape velocities.

    Parameters
    ----------
    path : ShapePath
        The gait's shape path.
    ta, tb : float
        The piece [s].
    times : numpy.ndarray
        Its singular instants [s].
    P : numpy.ndarray, shape (5,)
        Robot parameters ``[M, Ic, Ip, m, b]``.
    gait_name : str
        The gait's name, for messages.
    """
    if tb - ta > 1e-9 and np.all(_f(path, np.linspace(ta, tb, 9)) < SINGULAR_SIN**2):
        raise SingularConfigurationError(
            f"{gait_name}: both blades are down with both legs along the body y axis "
            f"(gamma1 = gamma2 = 0) for the whole interval {ta:.4g}..{tb:.4g} s; the "
            "constraints then leave two directions free and the model's two-blade mode "
            "is undefined: move a leg off gamma = 0 or lift a blade")
    for ts in times:
        _check_compatible(path, float(ts), P, gait_name)


def _basis(path: ShapePath, t: float, P: np.ndarray) -> np.ndarray:
    Z = np.empty(3)
    dZ = np.empty((3, 4))
    fibre_both(path(t).r, P, Z, dZ)
    return Z


def _check_compatible(path: ShapePath, ts: float, P: np.ndarray, gait_name: str) -> None:
    sample = path(ts)
    Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
    body_terms(sample.r, P, Mb, Ab)
    U, s, _ = np.linalg.svd(Ab[:, :3])
    u = U[:, -1]  # left null direction of the group part
    demand = float(u @ (Ab[:, 3:] @ sample.rdot))
    if abs(demand) > COMPATIBILITY_TOL:
        g1, d1, g2, d2 = sample.r
        rd = sample.rdot
        raise SingularConfigurationError(
            f"{gait_name}: at t = {ts:.6g} s the configuration is singular (gamma1 = "
            f"{g1:.3g}, gamma2 = {g2:.3g} rad: both axle lines lie on the body y axis, so "
            "both blades constrain the same velocity of the platform) and the shape "
            f"velocities disagree about it: d1dot = {rd[1]:.4g} m/s, d2dot = {rd[3]:.4g} "
            f"m/s, d1dot + d2dot = {rd[1] + rd[3]:.4g} m/s where it must be 0; the blades "
            "cannot follow without sliding. Make d1dot + d2dot = 0 there (or avoid "
            "gamma1 = gamma2 = 0 with both blades down)")
