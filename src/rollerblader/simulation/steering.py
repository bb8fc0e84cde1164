"""The steerable blades' own pieces of the hybrid run (docs/steering.md): their result,
their singular scan and their limits.

The gait steers its blades (``gait.steering`` is not None) or the blades have a rotational
inertia (``robot.Ib > 0``): :func:`~rollerblader.simulation.simulate` then runs the one
hybrid run of :mod:`rollerblader.simulation.simulate` on the steering plant
(:class:`~rollerblader.simulation.plants.SteeredBlades`): the shape path carries the
steering angles as two more variables, and the compiled formulations use the steerable
model's generated kernels (:mod:`rollerblader.model.kernels`). The contact changes obey
the same laws as with fixed blades (docs/conventions.md, Contact transitions).

Singular configurations: with both blades down the two-blade basis of S_q (the cross
product of the constraint rows' group parts) vanishes where the two steered axle lines
coincide. :func:`scan` finds the instants where the path reaches one;
:func:`check_piece` checks the shape velocities there against what the constraints can
accept (else a :class:`~rollerblader.simulation.singular.SingularConfigurationError` with
time and cause: the gait would need an infinite velocity), and within ``options.window``
of each the right-hand side is interpolated in t from four points outside the window, as
for the fixed blades (:mod:`rollerblader.simulation.rhs`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._validation import ParameterError
from ..dynamics import steered as D
from ..gaits.gait import Gait
from ..gaits.path import ShapePath
from ..trajectory import Trajectory
from .result import SimResult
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


# -- singular configurations --------------------------------------------------------------

def _weights(P):
    return np.array([1.0 / P[4] ** 2, 1.0 / P[4] ** 2, 1.0])


def _zw(path: ShapePath, t: float, P) -> np.ndarray:
    """The two-blade basis at t, scaled to be dimensionless (linear parts / b)."""
    Z, _ = D.raw_basis(0, path(t).r, P)
    return Z[:, 0] * np.sqrt(_weights(P))


def _f(path: ShapePath, t: float, P) -> float:
    z = _zw(path, t, P)
    return float(z @ z)


def _f_many(path: ShapePath, ts: np.ndarray, P) -> np.ndarray:
    """:func:`_f` at every time of ``ts`` (the path evaluated once, the compiled basis
    kernel per sample)."""
    from ..model.kernels import steer_fibre_both

    r = np.ascontiguousarray(path(ts).r)
    z, dz = np.empty(3), np.empty((3, r.shape[1]))
    w = _weights(P)
    out = np.empty(len(ts))
    for i in range(len(ts)):
        steer_fibre_both(r[i], P, z, dz)
        out[i] = float(w @ (z * z))
    return out


def _time_scale(path) -> float | None:
    """The time [s] over which the scan takes 512 samples: the shortest of the shape
    variables' periods (per piece) and of their sinusoids' own periods (with steering
    the reaches matter too: an axle line can meet the other off gamma = 0)."""
    scales = []
    for k in range(len(path.periods)):
        period, segs = path.periods[k], path.segments[k]
        if math.isfinite(period):
            scales.append(period / max(1, len({s.start for s in segs})))
        scales += [2 * math.pi / abs(s.omega) for s in segs if s.amplitude and s.omega]
    return min(scales) if scales else None


def scan(path: ShapePath, t0: float, t1: float, P, window: float):
    """The instants in [t0, t1] where both steered axle lines coincide (the two-blade
    basis of S_q vanishes), and the factor (+1 or -1) by which the basis direction flips
    across each.

    Parameters
    ----------
    path : ShapePath
        The shape path with the steering angles as two more variables
        (:func:`rollerblader.simulation.plants.steered_path`).
    t0, t1 : float
        The interval [s].
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    window : float
        Distance either side of an instant at which the basis is compared [s].
    """
    scale = _time_scale(path) or (t1 - t0)
    n = max(16, int(math.ceil(512 * (t1 - t0) / scale)) + 1)
    grid = np.linspace(t0, t1, n)
    f = _f_many(path, grid, P)
    thr = 4.0 * SINGULAR_SIN**2
    left = np.concatenate([[np.inf], f[:-1]])
    right = np.concatenate([f[1:], [np.inf]])
    found: list[float] = []
    candidates = np.nonzero((f <= left) & (f <= right) & (f <= 1e-4))[0]
    if len(candidates):
        from scipy.optimize import brentq, minimize_scalar  # late: a light import
    for i in candidates:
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


def check_piece(path: ShapePath, ta: float, tb: float, times, P, name: str) -> None:
    """Raise :class:`SingularConfigurationError` if a two-blade piece stays singular
    throughout, or reaches a singular configuration with shape velocities the
    constraints cannot accept there (the platform would need an infinite velocity).

    Parameters
    ----------
    path : ShapePath
        The shape path with the steering angles as two more variables
        (:func:`rollerblader.simulation.plants.steered_path`).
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


def check_steering_rates(gait: Gait) -> None:
    """Refuse steering rates no servo could follow (above ``MAX_STEER_RATE``).

    Parameters
    ----------
    gait : Gait
        The gait (a sequence: its members' rates).
    """
    for name, rate in zip(("left", "right"), gait.peak_steering_rates, strict=True):
        if rate > MAX_STEER_RATE:
            raise ParameterError(
                f"gait.steering.{name}.amplitude", rate,
                f"a steering rate a servo can follow: it needs {rate:.3g} rad/s at period "
                f"{gait.period:g} s, above {MAX_STEER_RATE:g} rad/s")
