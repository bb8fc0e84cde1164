"""The reduced formulation: Lagrangian reduction as the paper does it.

In a contact mode with S_q of dimension k the state is (x, y, theta, p_1..p_k): the group
position and the generalised momenta (paper Eq. 10) along a basis of S_q. Given the
prescribed shape r(t):

* the connection (Eq. 13) solves the constraint rows and the momentum definitions for the
  body velocity xi: [A_g; Z^T M_xx] xi = [-A_r rdot; p - Z^T M_xr rdot];
* the momentum equation (Eq. 11/14) is dp_j/dt = mu . (dZ_j/dt + [xi, Z_j]) with
  mu = dl/dxi the body momentum and [., .] the bracket of se(2) (the Lagrange-Poincare
  form of the group equations, contracted with a direction the constraints allow);
* reconstruction: gdot = R(theta) xi.

The kernel below is what the simulator integrates; :mod:`rollerblader.dynamics.connection`
wraps it for use from Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.kernels import model_body_terms, solve_small
from .common import body_to_world, mode_blades, normalised_basis

_jit = njit(cache=True, nogil=True)


@_jit
def connection(mode, r, rd, u, P, sgn, Mb, Ab, Zt, Ztd, xi):
    """Body velocity ``xi`` from shape, shape rate and momenta ``u`` (simulator basis).

    Fills the body mass matrix ``Mb``, constraint rows ``Ab``, the basis ``Zt`` and its
    rate ``Ztd``; returns (k, conditioning), the conditioning being the smallest pivot
    relative to the largest entry (0 at a singular configuration).

    Parameters
    ----------
    mode : int
        Contact mode index (into :data:`rollerblader.modes.MODES`).
    r : numpy.ndarray, shape (4,)
        Shape [rad, m, rad, m].
    rd : numpy.ndarray, shape (4,)
        Shape rate [rad/s, m/s, rad/s, m/s].
    u : numpy.ndarray, shape (3,)
        Momenta in the simulator's basis (k of them used).
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    sgn : float
        Sign of the normalised basis (see ``normalised_basis``).
    Mb : numpy.ndarray, shape (3 + n, 3 + n)
        Filled with the body-frame mass matrix.
    Ab : numpy.ndarray, shape (2, 3 + n)
        Filled with the constraint rows.
    Zt : numpy.ndarray, shape (3, 3)
        Filled with the basis.
    Ztd : numpy.ndarray, shape (3, 3)
        Filled with its time derivative [1/s].
    xi : numpy.ndarray, shape (3,)
        Filled with the body velocity [m/s, m/s, rad/s].
    """
    model_body_terms(r, P, Mb, Ab)
    k, n = normalised_basis(mode, r, rd, P, sgn, Zt, Ztd)
    if n == 0.0:
        return k, 0.0
    ns = r.shape[0]
    S = np.empty((3, 3))
    rhs = np.empty(3)
    row = 0
    down1, down2 = mode_blades(mode)
    for blade in range(2):
        if (blade == 0 and down1) or (blade == 1 and down2):
            for c in range(3):
                S[row, c] = Ab[blade, c]
            acc = 0.0
            for l in range(ns):
                acc += Ab[blade, 3 + l] * rd[l]
            rhs[row] = -acc
            row += 1
    for j in range(k):
        for c in range(3):
            acc = 0.0
            for i in range(3):
                acc += Zt[i, j] * Mb[i, c]
            S[row, c] = acc
        acc = 0.0
        for i in range(3):
            for l in range(ns):
                acc += Zt[i, j] * Mb[i, 3 + l] * rd[l]
        rhs[row] = u[j] - acc
        row += 1
    cond = solve_small(S, rhs, xi)
    return k, cond


@_jit
def momentum_rate(k, xi, rd, Mb, Zt, Ztd, udot):
    """dp_j/dt = mu . (dZ_j/dt + [xi, Z_j]) for the k basis vectors.

    Parameters
    ----------
    k : int
        Number of basis vectors (momenta).
    xi : numpy.ndarray, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    rd : numpy.ndarray, shape (4,)
        Shape rate [rad/s, m/s, rad/s, m/s].
    Mb : numpy.ndarray, shape (3 + n, 3 + n)
        Body-frame mass matrix.
    Zt : numpy.ndarray, shape (3, 3)
        The basis.
    Ztd : numpy.ndarray, shape (3, 3)
        Its time derivative [1/s].
    udot : numpy.ndarray, shape (3,)
        Filled with dp_j/dt (k of them).
    """
    mu = np.empty(3)
    for i in range(3):
        acc = 0.0
        for c in range(3):
            acc += Mb[i, c] * xi[c]
        for l in range(rd.shape[0]):
            acc += Mb[i, 3 + l] * rd[l]
        mu[i] = acc
    for j in range(k):
        # [xi, z] = (w J zv - nu J v, 0) with xi = (v, w), z = (zv, nu), J(a, b) = (-b, a)
        w, nu = xi[2], Zt[2, j]
        bx = w * (-Zt[1, j]) - nu * (-xi[1])
        by = w * Zt[0, j] - nu * xi[0]
        udot[j] = (mu[0] * (Ztd[0, j] + bx) + mu[1] * (Ztd[1, j] + by)
                   + mu[2] * Ztd[2, j])


@_jit
def reduced_rhs(mode, q, rd, y, P, sgn, dy, xi):
    """Time derivative of the reduced state y = (x, y, theta, u_1..u_k).

    ``q`` holds the configuration with the prescribed shape in q[3:] (4 variables, or 6
    for the steerable model). Writes dy and the body velocity xi; returns the
    connection's conditioning (0 where it is singular).

    Parameters
    ----------
    mode : int
        Contact mode index (into :data:`rollerblader.modes.MODES`).
    q : numpy.ndarray, shape (3 + n,)
        Configuration [m, m, rad, rad, m, rad, m(, rad, rad)], the prescribed shape in
        q[3:].
    rd : numpy.ndarray, shape (n,)
        Prescribed shape rate [rad/s, m/s, rad/s, m/s(, rad/s, rad/s)].
    y : numpy.ndarray, shape (3 + k,)
        The reduced state (x, y, theta, u_1..u_k).
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    sgn : float
        Sign of the normalised basis (see ``normalised_basis``).
    dy : numpy.ndarray, shape (3 + k,)
        Filled with dy/dt.
    xi : numpy.ndarray, shape (3,)
        Filled with the body velocity [m/s, m/s, rad/s].
    """
    nq = q.shape[0]
    Mb = np.empty((nq, nq))
    Ab = np.empty((2, nq))
    Zt = np.empty((3, 3))
    Ztd = np.empty((3, 3))
    r = q[3:]
    k, cond = connection(mode, r, rd, y[3:], P, sgn, Mb, Ab, Zt, Ztd, xi)
    if cond == 0.0:
        for i in range(dy.shape[0]):
            dy[i] = np.nan
        xi[:] = np.nan
        return 0.0
    body_to_world(y[2], xi, dy)
    udot = np.empty(3)
    momentum_rate(k, xi, rd, Mb, Zt, Ztd, udot)
    for j in range(k):
        dy[3 + j] = udot[j]
    return cond
