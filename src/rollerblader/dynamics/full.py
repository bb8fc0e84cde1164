"""The full formulation: Lagrange-d'Alembert equations over all seven coordinates.

    M(q) qddot + h(q, qdot) = tau + Omega(q)^T lambda,   Omega(q) qdot = 0 (blades down),

with the shape acceleration prescribed. The state is (x, y, theta, xdot, ydot, thetadot).
At every evaluation

1. the group velocity is projected onto the constraints of that instant, in the metric of
   the mass matrix and by least squares (so a loss of rank is survived):
   gdot <- gdot - M_gg^-1 A^T (A M_gg^-1 A^T)^+ (A gdot + Omega_r rdot), A = Omega_g;
   this keeps the drift off the constraints at round-off, and makes the right-hand side
   smooth in t at a fixed state, also through a singular configuration;
2. the group acceleration follows from Gauss's principle in the Udwadia-Kalaba form
   gddot = a + L^-T (A L^-T)^+ (b - A a),  M_gg = L L^T,
   with a the acceleration without the blades and b = -Omega_r rddot - (dOmega/dt) qdot,
   computed as a + X S^+ (b - A a) with X = M_gg^-1 A^T and S = A X (the same thing, as
   B^+ = B^T (B B^T)^+), sharing X and S^+ with the projection. The matrices are at most
   3 x 3 and 2 x 2, so they are factored by hand (Cholesky, closed-form eigenvalues).

Nothing here uses the fibre bases, the momenta or the body frame: it is an independent
check of the reduced formulation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model.kernels import model_world_bias, model_world_mass
from .common import mode_blades

_jit = njit(cache=True, nogil=True)

RCOND = 1e-12


@_jit
def _cholesky3(M, L):
    """Lower-triangular L with M = L L^T for a symmetric positive definite 3 x 3 M."""
    for i in range(3):
        for j in range(i + 1):
            acc = M[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = math.sqrt(acc)
            else:
                L[i, j] = acc / L[j, j]
        for j in range(i + 1, 3):
            L[i, j] = 0.0


@_jit
def _chol_solve3(L, b, x):
    """x = M^-1 b from the Cholesky factor L of M (3 x 3)."""
    y0 = b[0] / L[0, 0]
    y1 = (b[1] - L[1, 0] * y0) / L[1, 1]
    y2 = (b[2] - L[2, 0] * y0 - L[2, 1] * y1) / L[2, 2]
    x[2] = y2 / L[2, 2]
    x[1] = (y1 - L[2, 1] * x[2]) / L[1, 1]
    x[0] = (y0 - L[1, 0] * x[1] - L[2, 0] * x[2]) / L[0, 0]


@_jit
def _pinv_sym(S, k, out):
    """Pseudo-inverse of the symmetric positive semi-definite k x k matrix S (k <= 2),
    dropping eigenvalues below RCOND times the largest."""
    if k == 1:
        out[0, 0] = 1.0 / S[0, 0] if S[0, 0] > 0.0 else 0.0
        return
    a, b, c = S[0, 0], S[0, 1], S[1, 1]
    mean, diff = 0.5 * (a + c), 0.5 * (a - c)
    rad = math.sqrt(diff * diff + b * b)
    lam1, lam2 = mean + rad, mean - rad
    # unit eigenvector of lam1
    if rad == 0.0:
        v0, v1 = 1.0, 0.0
    elif diff >= 0.0:
        v0, v1 = diff + rad, b
    else:
        v0, v1 = b, rad - diff
    nv = math.sqrt(v0 * v0 + v1 * v1)
    v0, v1 = v0 / nv, v1 / nv
    w0, w1 = -v1, v0  # eigenvector of lam2
    i1 = 1.0 / lam1 if lam1 > 0.0 else 0.0
    i2 = 1.0 / lam2 if lam2 > RCOND * abs(lam1) else 0.0
    out[0, 0] = i1 * v0 * v0 + i2 * w0 * w0
    out[0, 1] = out[1, 0] = i1 * v0 * v1 + i2 * w0 * w1
    out[1, 1] = i1 * v1 * v1 + i2 * w1 * w1


@_jit
def _gauss_step(X, Sp, k, v, out):
    """out = X S^+ v: the group-velocity (or acceleration) change that removes the
    constraint residual v (k,) in the metric of the mass matrix."""
    for c in range(3):
        acc = 0.0
        for i in range(k):
            w = 0.0
            for j in range(k):
                w += Sp[i, j] * v[j]
            acc += X[c, i] * w
        out[c] = acc


@_jit
def full_rhs(mode, q, qd_state, rdd, P, dy, xi):
    """Time derivative of y = (x, y, theta, xdot, ydot, thetadot); q, qd full (3 + n,),
    n = 4 shape variables (6 for the steerable model).

    Parameters
    ----------
    mode : int
        Contact mode index (into :data:`rollerblader.modes.MODES`).
    q : numpy.ndarray, shape (3 + n,)
        Configuration [m, m, rad, rad, m, rad, m(, rad, rad)], the prescribed shape in
        q[3:].
    qd_state : numpy.ndarray, shape (3 + n,)
        Velocity, the prescribed shape rate in qd_state[3:] [m/s, rad/s].
    rdd : numpy.ndarray, shape (n,)
        Prescribed shape acceleration [rad/s^2, m/s^2].
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    dy : numpy.ndarray, shape (6,)
        Filled with the time derivative of y.
    xi : numpy.ndarray, shape (3,)
        Filled with the body velocity [m/s, m/s, rad/s].
    """
    nq = q.shape[0]
    ns = nq - 3
    M = np.empty((nq, nq))
    Om = np.empty((2, nq))
    model_world_mass(q, P, M, Om)
    L = np.empty((3, 3))
    _cholesky3(M, L)
    down1, down2 = mode_blades(mode)
    rows = np.empty(2, dtype=np.int64)
    k = 0
    if down1:
        rows[k] = 0
        k += 1
    if down2:
        rows[k] = 1
        k += 1
    # X = M_gg^-1 A^T (3 x k), S = A X (k x k), Sp = S^+
    X = np.empty((3, 2))
    Sp = np.empty((2, 2))
    col = np.empty(3)
    xc = np.empty(3)
    for j in range(k):
        for c in range(3):
            col[c] = Om[rows[j], c]
        _chol_solve3(L, col, xc)
        for c in range(3):
            X[c, j] = xc[c]
    if k > 0:
        S = np.empty((2, 2))
        for i in range(k):
            for j in range(k):
                acc = 0.0
                for c in range(3):
                    acc += Om[rows[i], c] * X[c, j]
                S[i, j] = acc
        _pinv_sym(S, k, Sp)
    # 1. project the group velocity onto the constraints of this instant
    qd = qd_state.copy()
    viol = np.empty(2)
    corr = np.empty(3)
    for _ in range(2):  # a second pass removes what round-off left
        for i in range(k):
            acc = 0.0
            for c in range(nq):
                acc += Om[rows[i], c] * qd[c]
            viol[i] = acc
        _gauss_step(X, Sp, k, viol, corr)
        for c in range(3):
            qd[c] -= corr[c]
    # 2. Gauss's principle: gddot = a + X S^+ (b - A a)
    h = np.empty(nq)
    Omd = np.empty(2)
    model_world_bias(q, qd, P, h, Omd)
    f = np.empty(3)
    for i in range(3):
        acc = -h[i]
        for l in range(ns):
            acc -= M[i, 3 + l] * rdd[l]
        f[i] = acc
    a = np.empty(3)
    _chol_solve3(L, f, a)
    res = np.empty(2)
    for i in range(k):
        acc = -Omd[rows[i]]
        for l in range(ns):
            acc -= Om[rows[i], 3 + l] * rdd[l]
        for c in range(3):
            acc -= Om[rows[i], c] * a[c]
        res[i] = acc
    _gauss_step(X, Sp, k, res, corr)
    for c in range(3):
        dy[3 + c] = a[c] + corr[c]
    dy[0], dy[1], dy[2] = qd[0], qd[1], qd[2]
    cth, sth = math.cos(q[2]), math.sin(q[2])
    xi[0] = cth * qd[0] + sth * qd[1]
    xi[1] = -sth * qd[0] + cth * qd[1]
    xi[2] = qd[2]
    return 1.0
