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
from scipy.optimize import brentq, minimize_scalar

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


def scan(path: ShapePath, t0: float, t1: float, P: np.ndarray,
         window: float) -> tuple[np.ndarray, np.ndarray]:
    """All instants in [t0, t1] where the shape is singular, and at each the factor (+1 or
    -1) by which the two-blade basis direction flips as the path crosses it.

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
    """
    base = _time_scale(path) or (t1 - t0)
    n = max(16, int(math.ceil(512 * (t1 - t0) / base)) + 1)
    grid = np.linspace(t0, t1, n)
    f = _f(path, grid)
    thr = SINGULAR_SIN**2
    found: list[float] = []
    left = np.concatenate([[np.inf], f[:-1]])
    right = np.concatenate([f[1:], [np.inf]])
    candidates = np.nonzero((f <= left) & (f <= right) & (f <= 1e-4))[0]
    for i in candidates:
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
        if f[i] == 0.0:
            ts = float(grid[i])
        else:
            g = lambda t: math.sin(float(path(t).r[0]))  # noqa: E731
            if g(lo) * g(hi) < 0:
                ts = brentq(g, lo, hi, xtol=1e-15)
            else:
                res = minimize_scalar(lambda t: float(_f(path, t)), bounds=(lo, hi),
                                      method="bounded", options={"xatol": 1e-14})
                ts = float(res.x)
                if _f(path, t0) < thr and abs(ts - t0) < 2 * (grid[1] - grid[0]):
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
