"""Compiled numeric kernels of the model: the generated expressions and the shape path.

The functions of :mod:`rollerblader.model._generated` (the fixed blades, shape
r = (gamma1, d1, gamma2, d2)) and of :mod:`rollerblader.model._steer_generated` (the
steerable blades, r = (gamma1, d1, gamma2, d2, delta1, delta2)) are compiled here with
Numba (cached on disk, releasing the GIL), so the dynamics can call them without Python.
Both sets share their signatures; the ``model_*`` dispatchers pick one by the length of
the shape (4 or 6), so one compiled formulation serves both models.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._numba_cache import ensure_consistent
from . import _generated as G
from . import _steer_generated as SG

ensure_consistent()  # before any kernel is loaded from Numba's cache

_jit = njit(cache=True, nogil=True, fastmath=False)

body_terms = _jit(G.body_terms)
fibre_both = _jit(G.fibre_both)
fibre_left = _jit(G.fibre_left)
fibre_right = _jit(G.fibre_right)
world_mass = _jit(G.world_mass)
world_bias = _jit(G.world_bias)
blade_points = _jit(G.blade_points)

steer_body_terms = _jit(SG.body_terms)
steer_fibre_both = _jit(SG.fibre_both)
steer_fibre_left = _jit(SG.fibre_left)
steer_fibre_right = _jit(SG.fibre_right)
steer_world_mass = _jit(SG.world_mass)
steer_world_bias = _jit(SG.world_bias)

# Shape dimension of the steerable model (the fixed one has 4).
N_SHAPE_STEER = 6


@_jit
def model_body_terms(r, P, Mb, Ab):
    """Body-frame mass matrix ``Mb`` (n, n) and constraint rows ``Ab`` (2, n), n = 3 +
    len(r), of the model the shape's length names (4: fixed blades, 6: steerable).

    Parameters
    ----------
    r : numpy.ndarray, shape (4,) or (6,)
        Shape [rad, m, rad, m(, rad, rad)].
    P : numpy.ndarray, shape (5,) or (6,)
        ``[M, Ic, Ip, m, b(, Ib)]``.
    Mb : numpy.ndarray, shape (n, n)
        Filled with the mass matrix in (xi, rdot) coordinates.
    Ab : numpy.ndarray, shape (2, n)
        Filled with the constraint rows.
    """
    if r.shape[0] == N_SHAPE_STEER:
        steer_body_terms(r, P, Mb, Ab)
    else:
        body_terms(r, P, Mb, Ab)


@_jit
def model_fibre_both(r, P, Z, dZ):
    """The model's two-blade basis of S_q into Z (3,) and its shape derivative into dZ
    (3, n), for the model the shape's length n names (4: fixed blades, 6: steerable).

    Parameters
    ----------
    r : numpy.ndarray, shape (n,)
        Shape.
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters.
    Z : numpy.ndarray, shape (3,)
        Filled with the basis vector.
    dZ : numpy.ndarray, shape (3, n)
        Filled with its derivative along each shape variable.
    """
    if r.shape[0] == N_SHAPE_STEER:
        steer_fibre_both(r, P, Z, dZ)
    else:
        fibre_both(r, P, Z, dZ)


@_jit
def model_fibre_one(mode, r, P, Z, dZ):
    """The model's one-blade basis of S_q (``mode`` 1: left blade down, 2: right) into Z
    (3, 2) and its shape derivative into dZ (3, 2, n).

    Parameters
    ----------
    mode : int
        Contact mode index, 1 or 2.
    r : numpy.ndarray, shape (n,)
        Shape.
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters.
    Z : numpy.ndarray, shape (3, 2)
        Filled with the basis.
    dZ : numpy.ndarray, shape (3, 2, n)
        Filled with its derivative along each shape variable.
    """
    if r.shape[0] == N_SHAPE_STEER:
        if mode == 1:
            steer_fibre_left(r, P, Z, dZ)
        else:
            steer_fibre_right(r, P, Z, dZ)
    elif mode == 1:
        fibre_left(r, P, Z, dZ)
    else:
        fibre_right(r, P, Z, dZ)


@_jit
def model_world_mass(q, P, M, Om):
    """World-frame mass matrix M (n, n) and constraint rows Om (2, n), n = len(q), of the
    model the configuration's length names (7: fixed blades, 9: steerable).

    Parameters
    ----------
    q : numpy.ndarray, shape (7,) or (9,)
        Configuration.
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters.
    M : numpy.ndarray, shape (n, n)
        Filled with the mass matrix.
    Om : numpy.ndarray, shape (2, n)
        Filled with the constraint rows.
    """
    if q.shape[0] == 3 + N_SHAPE_STEER:
        steer_world_mass(q, P, M, Om)
    else:
        world_mass(q, P, M, Om)


@_jit
def model_world_bias(q, qd, P, h, Omd):
    """Bias h = Mdot qdot - dT/dq (n,) and the constraint rows' rate times qdot, Omd
    (2,), of the model the configuration's length names.

    Parameters
    ----------
    q, qd : numpy.ndarray, shape (7,) or (9,)
        Configuration and its rate.
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters.
    h : numpy.ndarray, shape (n,)
        Filled with the bias.
    Omd : numpy.ndarray, shape (2,)
        Filled with the constraint rows' rate times qdot.
    """
    if q.shape[0] == 3 + N_SHAPE_STEER:
        steer_world_bias(q, qd, P, h, Omd)
    else:
        world_bias(q, qd, P, h, Omd)

@_jit
def world_terms(q, qd, P, M, h, Om, Omd):
    """World-frame mass matrix M (7, 7), bias h = Mdot qdot - dT/dq (7,), constraint rows
    Om (2, 7) and their rate times qdot, Omd (2,).

    Parameters
    ----------
    q : numpy.ndarray, shape (7,)
        Configuration [m, m, rad, rad, m, rad, m].
    qd : numpy.ndarray, shape (7,)
        Velocity [m/s, rad/s].
    P : numpy.ndarray, shape (5,)
        Robot parameters ``[M, Ic, Ip, m, b]``.
    M : numpy.ndarray, shape (7, 7)
        Filled with the mass matrix.
    h : numpy.ndarray, shape (7,)
        Filled with the bias Mdot qdot - dT/dq.
    Om : numpy.ndarray, shape (2, 7)
        Filled with the constraint rows.
    Omd : numpy.ndarray, shape (2,)
        Filled with their rate times qdot.
    """
    world_mass(q, P, M, Om)
    world_bias(q, qd, P, h, Omd)




@_jit
def shape_eval(rows, first, periods, t, out):
    """r, r', r'' at ``t`` into ``out`` (3, n) for the n shape variables; ``rows`` has the columns of
    ``rollerblader.gaits.path.SEGMENT_COLUMNS`` (start, end, tau0, c0..c3, amplitude,
    omega, phase). A variable's value is the sum of its rows that hold at ``t``: the
    piece found, plus the rows after it that cover ``t`` too (layers, e.g. the harmonics of
    a Fourier series).

    Parameters
    ----------
    rows : numpy.ndarray, shape (n, 10)
        The segment table (see :meth:`~rollerblader.gaits.path.ShapePath.table`).
    first : numpy.ndarray of int, shape (n + 1,)
        Index of each variable's first row, and the row count.
    periods : numpy.ndarray, shape (n,)
        Period of each shape variable [s] (``inf``: not periodic).
    t : float
        Time [s].
    out : numpy.ndarray, shape (3, n)
        Filled with r, r' and r'' [rad, m and their rates].
    """
    for k in range(periods.shape[0]):
        p = periods[k]
        tt = t - p * math.floor(t / p) if math.isfinite(p) else t
        lo, hi = first[k], first[k + 1]
        j = hi - 1
        for i in range(lo, hi):
            if tt < rows[i, 1]:
                j = i
                break
        v0 = v1 = v2 = 0.0
        while True:  # the piece found, plus any later rows layered over the same time
            tau = tt - rows[j, 2]
            c0, c1, c2, c3 = rows[j, 3], rows[j, 4], rows[j, 5], rows[j, 6]
            a, w, ph = rows[j, 7], rows[j, 8], rows[j, 9]
            s, c = math.sin(w * tau + ph), math.cos(w * tau + ph)
            v0 += c0 + tau * (c1 + tau * (c2 + tau * c3)) + a * s
            v1 += c1 + tau * (2.0 * c2 + 3.0 * c3 * tau) + a * w * c
            v2 += 2.0 * c2 + 6.0 * c3 * tau - a * w * w * s
            j += 1
            if j >= hi or rows[j, 0] > tt or tt >= rows[j, 1]:
                break
        out[0, k], out[1, k], out[2, k] = v0, v1, v2


@_jit
def shape_eval_many(rows, first, periods, t, out):
    """r, r', r'' at each time of ``t`` (m,) into ``out`` (3, m, n).

    Parameters
    ----------
    rows : numpy.ndarray, shape (n, 10)
        The segment table (see :meth:`~rollerblader.gaits.path.ShapePath.table`).
    first : numpy.ndarray of int, shape (n + 1,)
        Index of each variable's first row, and the row count.
    periods : numpy.ndarray, shape (n,)
        Period of each shape variable [s] (``inf``: not periodic).
    t : numpy.ndarray, shape (m,)
        Times [s].
    out : numpy.ndarray, shape (3, m, n)
        Filled with r, r' and r'' at each time.
    """
    tmp = np.empty((3, periods.shape[0]))
    for i in range(t.shape[0]):
        shape_eval(rows, first, periods, t[i], tmp)
        out[:, i, :] = tmp


@_jit
def solve_small(A, b, x):
    """Solve the n x n system A x = b (n <= 6) by Gaussian elimination with partial
    pivoting, without allocating. A and b are overwritten. Returns the smallest pivot's
    magnitude relative to the largest entry (0 when singular).

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
        The matrix (overwritten).
    b : numpy.ndarray, shape (n,)
        The right-hand side (overwritten).
    x : numpy.ndarray, shape (n,)
        Filled with the solution.
    """
    n = b.shape[0]
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale = max(scale, abs(A[i, j]))
    if scale == 0.0:
        return 0.0
    minpiv = np.inf
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        piv = A[k, k]
        minpiv = min(minpiv, abs(piv))
        if piv == 0.0:
            return 0.0
        for i in range(k + 1, n):
            f = A[i, k] / piv
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * x[j]
        x[i] = s / A[i, i]
    return minpiv / scale
