"""A compiled adaptive Runge-Kutta integrator (Dormand-Prince 8(5,3), dense output).

The algorithm and coefficients are those of Hairer's DOP853 as SciPy implements them
(``scipy.integrate.DOP853``); the loop runs in Numba so that no Python is called per
stage. Output is dense: the state is interpolated with the method's 7th-order continuous
extension at the requested times, not at solver steps.

Singular instants. In the two-blade mode the velocities are a ratio 0/0 exactly where the
axle lines coincide. Both formulations' right-hand sides are smooth in t there at a fixed
state (the reduced state (g, p) is admissible at every t; the full one projects its
velocity onto the constraints of the time it is evaluated at), so within ``window`` of a
singular instant they are evaluated by cubic Lagrange interpolation in t from four points
outside the window (at a singular instant that starts a piece, by extrapolation from the
right). The error is O(window^4) and the 0/0 is never evaluated.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop

from ..dynamics.common import N_OBS, observe
from ..dynamics.full import full_rhs
from ..dynamics.reduced import reduced_rhs
from ..model.kernels import shape_eval

_jit = njit(cache=True, nogil=True)

N_STAGES = _dop.N_STAGES
COEFFS = (
    np.ascontiguousarray(_dop.A[:N_STAGES, :N_STAGES]),
    np.ascontiguousarray(_dop.B),
    np.ascontiguousarray(_dop.C[:N_STAGES]),
    np.ascontiguousarray(_dop.E3),
    np.ascontiguousarray(_dop.E5),
    np.ascontiguousarray(_dop.D),
    np.ascontiguousarray(_dop.A[N_STAGES + 1:]),
    np.ascontiguousarray(_dop.C[N_STAGES + 1:]),
)

REDUCED, FULL = 0, 1
STATUS_OK, STATUS_SMALL_STEP, STATUS_SINGULAR = 0, 1, 2


@_jit
def evaluate_raw(form, mode, t, y, rows, first, periods, P, sgn, dy, obs):
    """Right-hand side and observation at (t, y), no singular-instant treatment.

    ``obs`` is filled only when it has N_OBS entries (pass an empty array to skip it)."""
    S = np.empty((3, 4))
    shape_eval(rows, first, periods, t, S)
    q = np.empty(7)
    q[0], q[1], q[2] = y[0], y[1], y[2]
    for i in range(4):
        q[3 + i] = S[0, i]
    rd = S[1].copy()
    xi = np.empty(3)
    if form == REDUCED:
        cond = reduced_rhs(mode, q, rd, y, P, sgn, dy, xi)
    else:
        qd = np.empty(7)
        qd[0], qd[1], qd[2] = y[3], y[4], y[5]
        for i in range(4):
            qd[3 + i] = rd[i]
        cond = full_rhs(mode, q, qd, S[2].copy(), P, dy, xi)
    if obs.shape[0] == 0:
        return
    if cond == 0.0:
        obs[:] = np.nan
        return
    observe(mode, q, rd, xi, P, obs)


@_jit
def evaluate(form, mode, t, y, rows, first, periods, P, sing, signs, window,
             ta, tb, dy, obs):
    """Right-hand side ``dy`` and observation ``obs`` at (t, y), with the singular
    instants ``sing`` (sorted) treated as the module docstring says."""
    idx = 0
    near = -1
    for k in range(sing.shape[0]):
        if t >= sing[k]:
            idx = k + 1
        if abs(t - sing[k]) < window:
            near = k
    if near < 0:
        evaluate_raw(form, mode, t, y, rows, first, periods, P, signs[idx], dy, obs)
        return
    ts = sing[near]
    w = window
    nodes = np.empty(4)
    if ts - 2 * w >= ta and ts + 2 * w <= tb:
        nodes[0], nodes[1], nodes[2], nodes[3] = ts - 2 * w, ts - w, ts + w, ts + 2 * w
    elif ts + 4 * w <= tb:
        for i in range(4):
            nodes[i] = ts + (i + 1) * w
    else:
        for i in range(4):
            nodes[i] = ts - (4 - i) * w
    n = dy.shape[0]
    dy[:] = 0.0
    obs[:] = 0.0
    fi = np.empty(n)
    oi = np.empty(obs.shape[0])
    for i in range(4):
        wt = 1.0
        for j in range(4):
            if j != i:
                wt *= (t - nodes[j]) / (nodes[i] - nodes[j])
        sg = signs[near] if nodes[i] < ts else signs[near + 1]
        evaluate_raw(form, mode, nodes[i], y, rows, first, periods, P, sg, fi, oi)
        for j in range(n):
            dy[j] += wt * fi[j]
        for j in range(oi.shape[0]):
            # momenta past S_q's dimension are NaN: keep them NaN
            obs[j] += wt * oi[j]


@_jit
def _rms(v):
    s = 0.0
    for x in v:
        s += x * x
    return math.sqrt(s / v.shape[0])


@_jit
def _initial_step(form, mode, t, y, f, rtol, atol, max_step, rows, first, periods, P, sing,
                  signs, window, ta, tb, stats):
    """First step size (Hairer, Norsett and Wanner, as in SciPy's select_initial_step)."""
    n = y.shape[0]
    no_obs = np.empty(0)
    scale = atol + np.abs(y) * rtol
    d0 = _rms(y / scale)
    d1 = _rms(f / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, tb - ta)
    y1 = y + h0 * f
    f1 = np.empty(n)
    evaluate(form, mode, t + h0, y1, rows, first, periods, P, sing, signs, window,
             ta, tb, f1, no_obs)
    stats[0] += 1
    d2 = _rms((f1 - f) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h = min(100 * h0, h1, max_step, tb - ta)
    if not math.isfinite(h) or h <= 0.0:
        h = min(1e-4, tb - ta)
    return h



@_jit
def integrate(form, mode, y0, ta, tb, t_out, rtol, atol, max_step, h_start, rows, first,
              periods, P, sing, signs, window, A, B, C, E3, E5, D, A_extra, C_extra,
              out_y, out_obs, stats):
    """Integrate from ``ta`` to ``tb``; write the state and observation at each ``t_out``
    (sorted, within [ta, tb]) into ``out_y``/``out_obs``. Returns (status, t, y_end).

    ``h_start`` > 0 is the first step to try (the last one of a previous piece); otherwise
    it is chosen as SciPy does. ``stats`` (5,) accumulates: evaluations, accepted steps,
    rejected steps; holds the time of the failure when status is not OK, and the step
    size the next piece may start with.
    """
    n = y0.shape[0]
    K = np.empty((16, n))
    y = y0.copy()
    t = ta
    f = np.empty(n)
    obs = np.empty(N_OBS)
    no_obs = np.empty(0)
    evaluate(form, mode, t, y, rows, first, periods, P, sing, signs, window, ta, tb,
             f, obs)
    stats[0] += 1
    iout = 0
    nout = t_out.shape[0]
    while iout < nout and t_out[iout] <= ta:
        out_y[iout] = y
        out_obs[iout] = obs
        iout += 1
    for i in range(n):
        if not math.isfinite(f[i]):
            stats[3] = t
            return STATUS_SINGULAR, t, y
    if tb <= ta:
        return STATUS_OK, t, y
    if h_start > 0.0:
        h = min(h_start, max_step, tb - ta)
    else:
        h = _initial_step(form, mode, t, y, f, rtol, atol, max_step, rows, first, periods,
                          P, sing, signs, window, ta, tb, stats)
    ys = np.empty(n)
    y_new = np.empty(n)
    f_new = np.empty(n)
    F = np.empty((7, n))
    yi = np.empty(n)
    steps = 0
    while t < tb:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        rejected = False
        while True:
            if h < min_step:
                stats[3] = t
                return STATUS_SMALL_STEP, t, y
            t_new = t + h
            if t_new >= tb or tb - t_new < min_step:
                t_new = tb
            hh = t_new - t
            K[0] = f
            for s in range(1, N_STAGES):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, i]
                    ys[i] = y[i] + hh * acc
                evaluate(form, mode, t + C[s] * hh, ys, rows, first, periods, P, sing,
                         signs, window, ta, tb, K[s], no_obs)
            for i in range(n):
                acc = 0.0
                for j in range(N_STAGES):
                    acc += B[j] * K[j, i]
                y_new[i] = y[i] + hh * acc
            evaluate(form, mode, t_new, y_new, rows, first, periods, P, sing, signs,
                     window, ta, tb, f_new, no_obs)
            K[N_STAGES] = f_new
            stats[0] += N_STAGES
            e5 = 0.0
            e3 = 0.0
            finite = True
            for i in range(n):
                sc = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                a5 = 0.0
                a3 = 0.0
                for j in range(N_STAGES + 1):
                    a5 += E5[j] * K[j, i]
                    a3 += E3[j] * K[j, i]
                a5 /= sc
                a3 /= sc
                e5 += a5 * a5
                e3 += a3 * a3
                if not math.isfinite(y_new[i]):
                    finite = False
            if not finite:
                err = np.inf
            elif e5 == 0.0 and e3 == 0.0:
                err = 0.0
            else:
                err = abs(hh) * e5 / math.sqrt((e5 + 0.01 * e3) * n)
            if err < 1.0:
                factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
                if rejected:
                    factor = min(1.0, factor)
                h = min(hh * factor, max_step)
                break
            if not math.isfinite(err):
                factor = 0.2
            else:
                factor = max(0.2, 0.9 * err ** (-1.0 / 8.0))
            h = hh * factor
            rejected = True
            stats[2] += 1
        stats[1] += 1
        steps += 1
        # Dense output for the requested times in (t, t_new].
        if iout < nout and t_out[iout] <= t_new:
            for s in range(A_extra.shape[0]):
                st = N_STAGES + 1 + s
                for i in range(n):
                    acc = 0.0
                    for j in range(st):
                        acc += A_extra[s, j] * K[j, i]
                    ys[i] = y[i] + hh * acc
                evaluate(form, mode, t + C_extra[s] * hh, ys, rows, first, periods, P,
                         sing, signs, window, ta, tb, K[st], no_obs)
                stats[0] += 1
            for i in range(n):
                dlt = y_new[i] - y[i]
                F[0, i] = dlt
                F[1, i] = hh * K[0, i] - dlt
                F[2, i] = 2.0 * dlt - hh * (f_new[i] + K[0, i])
                for r in range(4):
                    acc = 0.0
                    for j in range(16):
                        acc += D[r, j] * K[j, i]
                    F[3 + r, i] = hh * acc
            while iout < nout and t_out[iout] <= t_new:
                x = (t_out[iout] - t) / hh
                for i in range(n):
                    acc = 0.0
                    for r in range(7):
                        acc += F[6 - r, i]
                        acc *= x if r % 2 == 0 else (1.0 - x)
                    yi[i] = y[i] + acc
                if t_out[iout] == t_new:
                    yi[:] = y_new
                out_y[iout] = yi
                evaluate(form, mode, t_out[iout], yi, rows, first, periods, P, sing,
                         signs, window, ta, tb, ys, obs)
                out_obs[iout] = obs
                iout += 1
        t = t_new
        y[:] = y_new
        f[:] = f_new
        if t_new < tb:
            stats[4] = hh
    return STATUS_OK, t, y
