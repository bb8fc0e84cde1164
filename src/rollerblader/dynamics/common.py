"""Pieces both formulations share: contact modes, the fibre bases S_q, and what is
observed of a state (velocities, generalised momenta, energy, constraint residual)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model.kernels import model_body_terms, model_fibre_both, model_fibre_one
from ..modes import MODE_DOWN, MODES, mode_index  # noqa: F401  (mode_index re-exported)

_jit = njit(cache=True, nogil=True)

# Observation vector layout (one row per output sample).
OBS_NAMES = ("xdot", "ydot", "thetadot", "p1", "p2", "p3", "energy", "residual")
N_OBS = len(OBS_NAMES)


@_jit
def mode_blades(mode):
    """(left down, right down) for a mode index (see :data:`rollerblader.modes.MODES`).

    Parameters
    ----------
    mode : int
        Contact mode index (into :data:`rollerblader.modes.MODES`).
    """
    return MODE_DOWN[mode]


@_jit
def fibre_dim(mode):
    """Dimension of S_q: 3 minus the number of blades down.

    Parameters
    ----------
    mode : int
        Contact mode index (into :data:`rollerblader.modes.MODES`).
    """
    down = MODE_DOWN[mode]
    return 3 - int(down[0]) - int(down[1])


@_jit
def raw_basis(mode, r, P, Z, dZ):
    """The model's basis of S_q (see model.symbolic.fibre_basis) into Z (3, 3) and its
    shape derivative into dZ (3, 3, n); returns the dimension k (columns used).

    The model is the one the shape's length n names (4: fixed blades; 6: steerable,
    :mod:`rollerblader.model.steer`).

    Parameters
    ----------
    mode : int
        Contact mode index.
    r : numpy.ndarray, shape (n,)
        Shape [rad, m, rad, m(, rad, rad)].
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    Z : numpy.ndarray, shape (3, 3)
        Filled with the basis (columns).
    dZ : numpy.ndarray, shape (3, 3, n)
        Filled with its derivative along each shape variable.
    """
    if mode == 0:
        model_fibre_both(r, P, Z[:, 0], dZ[:, 0, :])
        return 1
    if mode == 1 or mode == 2:
        model_fibre_one(mode, r, P, Z[:, :2], dZ[:, :2, :])
        return 2
    for i in range(3):
        for j in range(3):
            Z[i, j] = 1.0 if i == j else 0.0
            for k in range(dZ.shape[2]):
                dZ[i, j, k] = 0.0
    return 3


@_jit
def normalised_basis(mode, r, rd, P, sgn, Zt, Ztd):
    """The basis used as the simulator's momentum coordinates, and its time derivative.

    In the two-blade mode the model's basis vanishes where the axle lines coincide; the
    simulator divides it by its norm (linear parts scaled by 1/b, so the norm is
    dimensionless) and by a sign ``sgn`` that flips as the path crosses such a
    configuration, which keeps it continuous along the trajectory. Elsewhere the basis is
    the model's own. Returns (k, norm) with norm = 1 outside the two-blade mode.

    Parameters
    ----------
    mode : int
        Contact mode index.
    r : numpy.ndarray, shape (n,)
        Shape [rad, m, rad, m(, rad, rad)] (n = 4, or 6 with steering).
    rd : numpy.ndarray, shape (n,)
        Shape rate [rad/s, m/s, rad/s, m/s(, rad/s, rad/s)].
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    sgn : float
        +1 or -1, flipped at each singular configuration crossed.
    Zt : numpy.ndarray, shape (3, 3)
        Filled with the basis (columns, k of them used).
    Ztd : numpy.ndarray, shape (3, 3)
        Filled with its time derivative [1/s].
    """
    ns = r.shape[0]
    Z = np.empty((3, 3))
    dZ = np.empty((3, 3, ns))
    k = raw_basis(mode, r, P, Z, dZ)
    for j in range(k):
        for i in range(3):
            s = 0.0
            for l in range(ns):
                s += dZ[i, j, l] * rd[l]
            Ztd[i, j] = s
            Zt[i, j] = Z[i, j]
    if mode != 0:
        return k, 1.0
    b = P[4]
    w0 = 1.0 / (b * b)
    nn = w0 * Z[0, 0] ** 2 + w0 * Z[1, 0] ** 2 + Z[2, 0] ** 2
    n = math.sqrt(nn)
    if n == 0.0:
        return k, 0.0
    nd = (w0 * Z[0, 0] * Ztd[0, 0] + w0 * Z[1, 0] * Ztd[1, 0] + Z[2, 0] * Ztd[2, 0]) / n
    for i in range(3):
        zd = Ztd[i, 0]
        Zt[i, 0] = sgn * Z[i, 0] / n
        Ztd[i, 0] = sgn * (zd / n - Z[i, 0] * nd / nn)
    return k, n


@_jit
def observe(mode, q, rd, xi, P, obs):
    """Fill ``obs`` (see OBS_NAMES) from the configuration, shape rate and body velocity.

    The momenta are those of the model's basis of S_q (NaN past its dimension), the
    energy is the kinetic energy [J] and the residual the largest |omega_i qdot| [m/s]
    over the blades that are down.

    Parameters
    ----------
    mode : int
        Contact mode index.
    q : numpy.ndarray, shape (3 + n,)
        Configuration (x, y, theta, gamma1, d1, gamma2, d2(, delta1, delta2)) [m, m, rad,
        rad, m, rad, m(, rad, rad)].
    rd : numpy.ndarray, shape (n,)
        Shape rate [rad/s, m/s, rad/s, m/s(, rad/s, rad/s)].
    xi : numpy.ndarray, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    obs : numpy.ndarray, shape (8,)
        Filled with the observed quantities, in the order of OBS_NAMES.
    """
    nq = q.shape[0]
    r = q[3:]
    Mb = np.empty((nq, nq))
    Ab = np.empty((2, nq))
    model_body_terms(r, P, Mb, Ab)
    c, s = math.cos(q[2]), math.sin(q[2])
    obs[0] = c * xi[0] - s * xi[1]
    obs[1] = s * xi[0] + c * xi[1]
    obs[2] = xi[2]
    v = np.empty(nq)
    v[:3] = xi
    v[3:] = rd
    # mv = Mb v (the first three entries are the body momentum), energy = v . mv / 2
    mv = np.empty(3)
    energy = 0.0
    for i in range(nq):
        acc = 0.0
        for j in range(nq):
            acc += Mb[i, j] * v[j]
        energy += acc * v[i]
        if i < 3:
            mv[i] = acc
    obs[6] = 0.5 * energy
    Z = np.empty((3, 3))
    dZ = np.empty((3, 3, nq - 3))
    k = raw_basis(mode, r, P, Z, dZ)
    for j in range(3):
        if j < k:
            obs[3 + j] = Z[0, j] * mv[0] + Z[1, j] * mv[1] + Z[2, j] * mv[2]
        else:
            obs[3 + j] = np.nan
    down1, down2 = mode_blades(mode)
    res = 0.0
    for blade in range(2):
        if (blade == 0 and down1) or (blade == 1 and down2):
            acc = 0.0
            for j in range(nq):
                acc += Ab[blade, j] * v[j]
            res = max(res, abs(acc))
    obs[7] = res


@_jit
def body_to_world(theta, xi, out):
    """World components ``out`` (3,) of the body velocity ``xi`` (3,) at heading ``theta``.

    Parameters
    ----------
    theta : float
        Heading [rad].
    xi : numpy.ndarray, shape (3,)
        Body velocity (xi_x, xi_y, xi_theta) [m/s, m/s, rad/s].
    out : numpy.ndarray, shape (3,)
        Filled with (xdot, ydot, thetadot) [m/s, m/s, rad/s].
    """
    c, s = math.cos(theta), math.sin(theta)
    out[0] = c * xi[0] - s * xi[1]
    out[1] = s * xi[0] + c * xi[1]
    out[2] = xi[2]


MODE_NAMES = MODES


def kinetic_energy(robot_params: np.ndarray, r: np.ndarray, xi: np.ndarray,
                   rd: np.ndarray) -> float:
    """Kinetic energy [J] at shape r with body velocity xi and shape rate rd.

    Parameters
    ----------
    robot_params : numpy.ndarray, shape (5,) or (6,)
        The robot's ``[M, Ic, Ip, m, b]`` (:attr:`Robot.params`) [kg, kg m^2, kg m^2, kg, m],
        with Ib [kg m^2] after them for the steerable model.
    r : numpy.ndarray, shape (n,)
        Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m], with (delta1, delta2) [rad] after
        it for the steerable model.
    xi : numpy.ndarray, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    rd : numpy.ndarray, shape (n,)
        Shape rate [rad/s, m/s, rad/s, m/s(, rad/s, rad/s)].
    """
    r = np.asarray(r, float)
    n = 3 + len(r)
    Mb = np.empty((n, n))
    Ab = np.empty((2, n))
    model_body_terms(r, np.asarray(robot_params, float), Mb, Ab)
    v = np.concatenate([xi, rd])
    return 0.5 * float(v @ Mb @ v)
