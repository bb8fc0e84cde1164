"""Height functions (constraint curvature) and the small-gait displacement estimate.

Convention. The body velocity is xi = -A(r) rdot + Iinv(r) p (paper Eq. 13), body frame
(left-invariant: gdot = g xi). On a slice with coordinates (u, v) and columns A_u, A_v of A,
the height function is the se(2)-valued 2-form

    F = -(dA_v/du - dA_u/dv) + [A_u, A_v],

with the bracket of se(2) for twists (v, w): [(v1, w1), (v2, w2)] = (w1 J v2 - w2 J v1, 0),
J = R(pi/2) (the matrix commutator of the twists' 3 x 3 forms). It is Hatton and Choset's
"total Lie bracket" D(-A) with the body velocity on the right of g.

Derivation (second order in the loop's size eps). For gdot = g xi the Magnus series is
log g(T) = int xi dt - 1/2 int_0^T int_0^t [xi(t), xi(s)] ds dt + O(eps^3). With xi = -A rdot,
Stokes turns the first term into -int int (dA_v/du - dA_u/dv) du dv over the enclosed area
(signed: positive for a counter-clockwise loop in the (u, v) plane); with A frozen at the
loop, int int_{s<t} rdot^i(t) rdot^j(s) ds dt = oint (r^j - r^j(0)) dr^i, which is -area for
(i, j) = (u, v) and +area for (v, u), so the second term is +[A_u, A_v] times the area.
Hence g(T) = int int F du dv + O(eps^3) (translation and rotation alike: the difference of
g and log g is of third order).

The momentum term. Starting from rest p(0) = 0, but p does not stay zero: dp/dt =
1/2 rdot^T s_rr rdot + O(eps^3) (paper Eq. 14), so p = O(eps^2) and its contribution
int Iinv p dt is of the same second order as the height integral. The height estimate alone
is therefore first-order accurate only for loops along which that integral vanishes (e.g. a
circle about a point where s_rr restricted to the slice is diagonal and traceless, so that
p(t) oscillates at twice the loop's frequency and averages out); :func:`estimate_loop`
computes the drift term too and reports both. Both terms are invariant under a change of
the loop's time scale (the reduced equations are homogeneous of degree 2 in (rdot, p)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import ParameterError, finite
from ..model.robot import Robot
from .connection import SINGULAR_TOL, ShapeSlice, _Evaluator, _height_at, check_shape_value


def height_function(robot: Robot, shape_slice: ShapeSlice, u: float, v: float, *,
                    singular_tol: float = SINGULAR_TOL) -> np.ndarray:
    """The height functions (xi_x, xi_y, xi_theta components of F) at (u, v).

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    shape_slice : ShapeSlice
        The slice.
    u, v : float
        Slice coordinates [rad or m].
    singular_tol : float, optional
        Singular-value ratio below which a configuration is singular (dimensionless).

    Returns
    -------
    numpy.ndarray, shape (3,)
        F = -(dA_v/du - dA_u/dv) + [A_u, A_v]: displacement (x [m], y [m], theta [rad]) per
        unit of signed area (counter-clockwise positive) in the (u, v) plane; NaN at or
        next to a singular configuration.
    """
    h = _height_at(_Evaluator(robot), shape_slice, u, v, singular_tol)
    return np.full(3, np.nan) if h is None else h


@dataclass(frozen=True)
class SinusoidalLoop:
    """A closed loop in a slice: u = u0 + au sin(2 pi t / T + phu), v likewise.

    Parameters
    ----------
    shape_slice : ShapeSlice
        The slice.
    center : tuple of float
        (u0, v0) [rad or m].
    amplitude : tuple of float
        (au, av), each >= 0 [rad or m].
    phase : tuple of float
        (phu, phv) [rad]; (0, pi/2) is a clockwise loop when au, av > 0.
    period : float
        T [s].
    """

    shape_slice: ShapeSlice
    center: tuple[float, float]
    amplitude: tuple[float, float]
    phase: tuple[float, float] = (0.0, 0.5 * math.pi)
    period: float = 1.0

    def __post_init__(self):
        names = self.shape_slice.vary
        c = tuple(finite(f"loop.center.{n}", x) for n, x in zip(names, self.center, strict=True))
        a = tuple(finite(f"loop.amplitude.{n}", x, low=0.0)
                  for n, x in zip(names, self.amplitude, strict=True))
        ph = tuple(finite(f"loop.phase.{n}", x) for n, x in zip(names, self.phase, strict=True))
        for n, c0, a0 in zip(names, c, a, strict=True):
            check_shape_value(f"loop.{n} (center - amplitude)", n, c0 - a0)
            check_shape_value(f"loop.{n} (center + amplitude)", n, c0 + a0)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "phase", ph)
        object.__setattr__(self, "period", finite("loop.period", self.period, low=0.0,
                                                  low_open=True))

    def scaled(self, factor: float) -> SinusoidalLoop:
        """The loop with both amplitudes times ``factor`` (>= 0).

        Parameters
        ----------
        factor : float
            Scale of the amplitudes (dimensionless).
        """
        return SinusoidalLoop(self.shape_slice, self.center,
                              tuple(factor * a for a in self.amplitude), self.phase,
                              self.period)

    def at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) and their rates at time(s) t.

        Parameters
        ----------
        t : array_like
            Times [s].

        Returns
        -------
        uv : numpy.ndarray, shape (2, n)
            Slice coordinates [rad or m].
        rate : numpy.ndarray, shape (2, n)
            Their time derivatives [rad/s or m/s].
        """
        t = np.atleast_1d(np.asarray(t, float))
        w = 2 * math.pi / self.period
        arg = [w * t + p for p in self.phase]
        uv = np.array([c + a * np.sin(x) for c, a, x in zip(self.center, self.amplitude, arg,
                                                             strict=True)])
        rate = np.array([a * w * np.cos(x) for a, x in zip(self.amplitude, arg, strict=True)])
        return uv, rate

    def gait(self):
        """The Type II gait that plays this loop (fixed variables held, blades down).

        Returns
        -------
        Gait
            Both legs sinusoidal, with this loop's period.
        """
        from ..gaits.gait import Gait
        from ..gaits.sinusoidal import Sinusoid, SinusoidalLeg

        sl = self.shape_slice
        sines = {n: Sinusoid(val) for n, val in sl.fixed}
        for n, c, a, p in zip(sl.vary, self.center, self.amplitude, self.phase, strict=True):
            sines[n] = Sinusoid(c, a, self.period, p)
        return Gait("loop", SinusoidalLeg(sines["gamma1"], sines["d1"]),
                    SinusoidalLeg(sines["gamma2"], sines["d2"]), self.period,
                    f"a small loop in the ({sl.vary[0]}, {sl.vary[1]}) slice", family="type2")


@dataclass(frozen=True)
class LoopEstimate:
    """The second-order estimate of a loop's displacement over its first cycle from rest.

    Parameters
    ----------
    height : numpy.ndarray, shape (3,)
        Integral of the height functions over the enclosed area: (x [m], y [m], theta [rad])
        in the body frame at the cycle's start.
    momentum : numpy.ndarray, shape (3,)
        The momentum term's drift, int Iinv p dt with p from rest (same units).
    end_momentum : float
        p at the cycle's end (second-order estimate); nonzero: later cycles differ.
    """

    height: np.ndarray
    momentum: np.ndarray
    end_momentum: float

    @property
    def total(self) -> np.ndarray:
        """height + momentum: the full second-order estimate (3,) [m, m, rad]."""
        return self.height + self.momentum


def estimate_loop(robot: Robot, loop: SinusoidalLoop, *, n_t: int = 128, n_s: int = 8,
                  singular_tol: float = SINGULAR_TOL) -> LoopEstimate:
    """Estimate a loop's net displacement per cycle from the height functions.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    loop : SinusoidalLoop
        The loop (it must enclose no singular configuration).
    n_t : int, optional
        Time samples along the loop (trapezoid rule, periodic).
    n_s : int, optional
        Gauss-Legendre points along each ray from the loop's centre to the loop.
    singular_tol : float, optional
        Singular-value ratio below which a configuration is singular (dimensionless).

    Returns
    -------
    LoopEstimate
        The height-function integral and the momentum term's drift.

    Raises
    ------
    ParameterError
        The loop encloses or touches a singular configuration.
    """
    ev = _Evaluator(robot)
    sl = loop.shape_slice
    T = loop.period
    t = np.arange(n_t) * T / n_t
    uv, rate = loop.at(t)
    c = np.array(loop.center)[:, None]
    rel = uv - c
    jac = rel[0] * rate[1] - rel[1] * rate[0]  # d(area)/dt/ds per unit s
    s, ws = np.polynomial.legendre.leggauss(n_s)
    s, ws = 0.5 * (s + 1), 0.5 * ws
    height = np.zeros(3)
    for k in range(n_t):
        for sk, wk in zip(s, ws, strict=True):
            p = c[:, 0] + sk * rel[:, k]
            F = _height_at(ev, sl, p[0], p[1], singular_tol)
            if F is None:
                raise ParameterError("loop", f"centre {tuple(loop.center)}, amplitude "
                                     f"{tuple(loop.amplitude)}", "a loop that encloses no "
                                     "singular configuration (gamma1 = gamma2 = 0)")
            height += F * sk * jac[k] * wk * (T / n_t)
    # momentum drift: p(t) = int_0^t 1/2 rdot^T s_rr rdot (the momentum rate at p = 0)
    m = 2 * n_t
    tt = np.linspace(0.0, T, m + 1)
    uv2, rate2 = loop.at(tt)
    i, j = sl.indices
    pdot = np.empty(m + 1)
    Iinv = np.empty((3, m + 1))
    for k in range(m + 1):
        r = sl.point(uv2[0, k], uv2[1, k])
        rdot = np.zeros(4)
        rdot[i], rdot[j] = rate2[0, k], rate2[1, k]
        pdot[k] = ev.dyn.momentum_rate(r, rdot, [0.0])[0]
        out = ev.connection(r, singular_tol)
        if out is None:
            raise ParameterError("loop", f"centre {tuple(loop.center)}", "a loop through no "
                                 "singular configuration")
        Iinv[:, k] = out[1]
    dt = T / m
    p = np.concatenate([[0.0], np.cumsum(0.5 * (pdot[1:] + pdot[:-1]) * dt)])
    f = Iinv * p
    drift = (0.5 * (f[:, 1:] + f[:, :-1]) * dt).sum(axis=1)
    return LoopEstimate(height, drift, float(p[-1]))


@dataclass(frozen=True)
class EstimateRow:
    """One row of the estimate-against-simulation table.

    Parameters
    ----------
    scale : float
        Factor on the loop's amplitudes (dimensionless).
    amplitude : tuple of float
        The loop's amplitudes (au, av) [rad or m].
    estimate : LoopEstimate
        The geometric estimate.
    exact : numpy.ndarray, shape (3,)
        The simulated first cycle's displacement from rest, body frame at its start
        (x [m], y [m], theta [rad]).
    """

    scale: float
    amplitude: tuple[float, float]
    estimate: LoopEstimate
    exact: np.ndarray

    def relative_error(self, which: str = "total") -> float:
        """|estimate - exact| / |exact| with theta weighted by the robot's half width.

        Parameters
        ----------
        which : {"total", "height"}
            The full second-order estimate or the height-function integral alone.

        Returns
        -------
        float
            The error (dimensionless); the norm weighs theta by b = 0.12 m so that a turn
            and a translation of a blade count alike.
        """
        est = self.estimate.total if which == "total" else self.estimate.height
        w = np.array([1.0, 1.0, 0.12])
        return float(np.linalg.norm((est - self.exact) * w) / np.linalg.norm(self.exact * w))


def compare_with_simulation(robot: Robot, loop: SinusoidalLoop, scales) -> list[EstimateRow]:
    """The estimate and the exact simulated displacement as the loop's amplitude grows.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    loop : SinusoidalLoop
        The loop at scale 1.
    scales : sequence of float
        Factors on its amplitudes (each > 0).

    Returns
    -------
    list of EstimateRow
        One row per scale: the estimate and the first cycle from rest of
        :func:`rollerblader.simulation.simulate` on ``loop.gait()``.
    """
    from ..simulation import simulate

    rows = []
    for f in scales:
        f = finite("scales", f, low=0.0, low_open=True)
        lp = loop.scaled(f)
        exact = simulate(robot, lp.gait(), cycles=1.0, rate=20.0).cycle_displacements()[0]
        rows.append(EstimateRow(f, lp.amplitude, estimate_loop(robot, lp), exact))
    return rows


def table(rows: list[EstimateRow]) -> str:
    """A Markdown table of :func:`compare_with_simulation`'s rows.

    Parameters
    ----------
    rows : list of EstimateRow
        The rows.

    Returns
    -------
    str
        One line per row: amplitudes, exact and estimated (x, y, theta), relative errors,
        the momentum left at the cycle's end.
    """
    lines = ["| amplitude (u, v) | exact dx, dy [mm], dtheta [mrad] | height estimate | "
             "height + momentum | error (height) | error (height + momentum) | p(T) |",
             "|---|---|---|---|---|---|---|"]

    def fmt(d):
        return f"{1e3 * d[0]:.4g}, {1e3 * d[1]:.4g}, {1e3 * d[2]:.4g}"

    for r in rows:
        lines.append(f"| {r.amplitude[0]:.4g}, {r.amplitude[1]:.4g} | {fmt(r.exact)} | "
                     f"{fmt(r.estimate.height)} | {fmt(r.estimate.total)} | "
                     f"{100 * r.relative_error('height'):.2f} % | "
                     f"{100 * r.relative_error('total'):.2f} % | {r.estimate.end_momentum:.3g} |")
    return "\n".join(lines)
