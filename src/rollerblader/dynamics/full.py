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
   with a the acceleration without the blades and b = -Omega_r rddot - (dOmega/dt) qdot.

Nothing here uses the fibre bases, the momenta or the body frame: it is an independent
check of the reduced formulation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model.kernels import world_terms
from .common import mode_blades

_jit = njit(cache=True, nogil=True)

RCOND = 1e-12


@_jit
def _rows(mode, Om):
    down1, down2 = mode_blades(mode)
    nc = int(down1) + int(down2)
    A = np.empty((nc, 7))
    row = 0
    for blade in range(2):
        if (blade == 0 and down1) or (blade == 1 and down2):
            A[row] = Om[blade]
            row += 1
    return A


@_jit
def project_velocity(mode, q, qd, P):
    """qd with its group part projected onto the constraints at q (see module doc)."""
    M = np.empty((7, 7))
    h = np.empty(7)
    Om = np.empty((2, 7))
    Omd = np.empty(2)
    world_terms(q, qd, P, M, h, Om, Omd)
    A = _rows(mode, Om)
    out = qd.copy()
    if A.shape[0] == 0:
        return out
    Ag = np.ascontiguousarray(A[:, :3])
    viol = A @ qd
    Minv_At = np.linalg.solve(M[:3, :3], Ag.T.copy())
    S = Ag @ Minv_At
    corr = Minv_At @ (np.linalg.pinv(S, RCOND) @ viol)
    for i in range(3):
        out[i] -= corr[i]
    return out


@_jit
def full_rhs(mode, q, qd_state, rdd, P, dy, xi):
    """Time derivative of y = (x, y, theta, xdot, ydot, thetadot); q, qd full (7,)."""
    qd = project_velocity(mode, q, qd_state, P)
    M = np.empty((7, 7))
    h = np.empty(7)
    Om = np.empty((2, 7))
    Omd = np.empty(2)
    world_terms(q, qd, P, M, h, Om, Omd)
    Mgg = np.ascontiguousarray(M[:3, :3])
    f = np.empty(3)
    for i in range(3):
        acc = -h[i]
        for l in range(4):
            acc -= M[i, 3 + l] * rdd[l]
        f[i] = acc
    a = np.linalg.solve(Mgg, f)
    gdd = a.copy()
    down1, down2 = mode_blades(mode)
    nc = int(down1) + int(down2)
    if nc > 0:
        A = np.empty((nc, 3))
        b = np.empty(nc)
        row = 0
        for blade in range(2):
            if (blade == 0 and down1) or (blade == 1 and down2):
                acc = -Omd[blade]
                for l in range(4):
                    acc -= Om[blade, 3 + l] * rdd[l]
                for c in range(3):
                    A[row, c] = Om[blade, c]
                b[row] = acc - (A[row] @ a)
                row += 1
        L = np.linalg.cholesky(Mgg)
        Linv_T = np.ascontiguousarray(np.linalg.inv(L).T)
        B = A @ Linv_T
        z = np.linalg.pinv(B, RCOND) @ b
        gdd += Linv_T @ z
    dy[0], dy[1], dy[2] = qd[0], qd[1], qd[2]
    dy[3], dy[4], dy[5] = gdd[0], gdd[1], gdd[2]
    c, s = math.cos(q[2]), math.sin(q[2])
    xi[0] = c * qd[0] + s * qd[1]
    xi[1] = -s * qd[0] + c * qd[1]
    xi[2] = qd[2]
    return 1.0
