"""The right-hand sides the integrator advances, behind one compiled entry point.

A :class:`Problem` says what to evaluate: either formulation of the robot in one contact
mode over one piece ``[ta, tb]`` of a run, or a linear test system dy/dt = A y (so that the
integration loop can be checked on a textbook ODE against SciPy).

Singular instants. In the two-blade mode the robot's velocities are a ratio 0/0 exactly
where the axle lines coincide. Both formulations' right-hand sides are smooth in t there
at a fixed state (the reduced state (g, p) is admissible at every t; the full one projects
its velocity onto the constraints of the time it is evaluated at), so within ``window`` of
a singular instant they are evaluated by cubic Lagrange interpolation in t from four points
outside the window (at a singular instant that starts a piece, by extrapolation from the
right). The error is O(window^4) and the 0/0 is never evaluated.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..dynamics.common import N_OBS, observe
from ..dynamics.full import full_rhs
from ..dynamics.reduced import reduced_rhs
from ..dynamics.slip import N_AUX, STICK, plant
from ..model.kernels import shape_eval

_jit = njit(cache=True, nogil=True)

# Problem kinds.
REDUCED, FULL, LINEAR, SLIP = 0, 1, 2, 3
# The slip plant's fields, for the kinds that have none (read only).
_NO_F = np.zeros(8)
_NO_ST = np.zeros(2, dtype=np.int64)
_NO_SGN = np.ones(2)
_NO_PIECE = np.zeros(2)
# SLIP's full observation: the plant's auxiliary outputs (AUX_NAMES), then qdot (7,)
# (group velocity projected onto the sticking constraints, shape rate), then the
# observation (OBS_NAMES) of the contact mode, its residual over the sticking blades.
SLIP_QDOT = N_AUX
SLIP_OBS = N_AUX + 7
SLIP_N_OBS = N_AUX + 7 + N_OBS


class Problem(NamedTuple):
    """One piece of a run, as the compiled code reads it.

    Attributes
    ----------
    kind : int
        REDUCED, FULL or LINEAR.
    mode : int
        Contact mode index (0 both blades, 1 left, 2 right, 3 none).
    rows, first, periods : ndarray
        The shape path's segment table (:meth:`rollerblader.gaits.path.ShapePath.table`):
        four shape variables for the fixed blades, six (the steering angles after the legs)
        for the steerable model, whose kernels the dynamics then use.
    P : ndarray
        Robot parameters ``[M, Ic, Ip, m, b]`` (``[M, Ic, Ip, m, b, Ib]`` for the steerable
        model); for LINEAR, the matrix A row by row.
    sing : ndarray
        Singular instants of the piece [s], sorted.
    signs : ndarray
        Basis sign on each sub-piece between them (one more entry than ``sing``).
    window : float
        Half-width [s] of the interpolation window around a singular instant.
    ta, tb : float
        The piece [s] (for SLIP: the interval to integrate, within ``piece``).
    F : ndarray, shape (8,)
        SLIP: the friction parameters (:data:`rollerblader.dynamics.slip.F_NAMES`).
    st : ndarray of int64, shape (2,)
        SLIP: the blade states.
    sgn : ndarray, shape (2,)
        SLIP: the slip directions.
    piece : ndarray, shape (2,)
        SLIP: the piece [s] between scheduled cuts (the singular window's nodes stay in
        it; at its end the right-hand side is the left limit).
    """

    kind: int
    mode: int
    rows: np.ndarray
    first: np.ndarray
    periods: np.ndarray
    P: np.ndarray
    sing: np.ndarray
    signs: np.ndarray
    window: float
    ta: float
    tb: float
    F: np.ndarray = _NO_F
    st: np.ndarray = _NO_ST
    sgn: np.ndarray = _NO_SGN
    piece: np.ndarray = _NO_PIECE


def linear_problem(A, ta: float, tb: float) -> Problem:
    """The test system dy/dt = A y on [ta, tb].

    Parameters
    ----------
    A : array_like, shape (n, n)
        The system matrix [1/s].
    ta, tb : float
        The interval [s].
    """
    A = np.ascontiguousarray(A, dtype=np.float64)
    empty_rows = np.zeros((1, 10))
    return Problem(LINEAR, 0, empty_rows, np.zeros(5, dtype=np.int64), np.ones(4),
                   A.reshape(-1), np.empty(0), np.ones(1), 1e-3, float(ta), float(tb))


@_jit
def evaluate_at(pb, t, y, sgn, dy, obs):
    """Right-hand side ``dy`` and (when ``obs`` has N_OBS entries) the observation at
    (t, y) with basis sign ``sgn``, without singular-instant treatment.

    Parameters
    ----------
    pb : Problem
        The piece.
    t : float
        Time [s].
    y : numpy.ndarray
        State.
    sgn : float
        Sign of the normalised two-blade basis.
    dy : numpy.ndarray
        Filled with dy/dt.
    obs : numpy.ndarray
        Filled with the observation when it has N_OBS entries.
    """
    if pb.kind == LINEAR:
        n = y.shape[0]
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += pb.P[i * n + j] * y[j]
            dy[i] = acc
        for i in range(min(n, obs.shape[0])):  # the observation of a test system: y
            obs[i] = y[i]
        return
    ns = pb.periods.shape[0]  # 4 shape variables, or 6 with the blades' steering
    S = np.empty((3, ns))
    shape_eval(pb.rows, pb.first, pb.periods, t, S)
    q = np.empty(3 + ns)
    q[0], q[1], q[2] = y[0], y[1], y[2]
    for i in range(ns):
        q[3 + i] = S[0, i]
    rd = S[1].copy()
    xi = np.empty(3)
    if pb.kind == REDUCED:
        cond = reduced_rhs(pb.mode, q, rd, y, pb.P, sgn, dy, xi)
    else:
        qd = np.empty(3 + ns)
        qd[0], qd[1], qd[2] = y[3], y[4], y[5]
        for i in range(ns):
            qd[3 + i] = rd[i]
        cond = full_rhs(pb.mode, q, qd, S[2].copy(), pb.P, dy, xi)
    if obs.shape[0] != N_OBS:
        return
    if cond == 0.0:
        obs[:] = np.nan
        return
    observe(pb.mode, q, rd, xi, pb.P, obs)


@_jit
def lagrange_weights(nodes, t, out):
    """Weights ``out`` (4,) of the cubic through ``nodes`` (4,) evaluated at ``t``: the
    interpolant of values v is ``out . v`` (an extrapolation outside the nodes).

    Parameters
    ----------
    nodes : numpy.ndarray, shape (4,)
        Interpolation nodes [s], distinct.
    t : float
        Where to evaluate [s].
    out : numpy.ndarray, shape (4,)
        Filled with the weights.
    """
    for i in range(4):
        wt = 1.0
        for j in range(4):
            if j != i:
                wt *= (t - nodes[j]) / (nodes[i] - nodes[j])
        out[i] = wt


@_jit
def evaluate(pb, t, y, dy, obs):
    """Right-hand side ``dy`` and observation ``obs`` at (t, y), with the problem's
    singular instants treated as the module docstring says.

    Parameters
    ----------
    pb : Problem
        The piece.
    t : float
        Time [s].
    y : numpy.ndarray
        State (reduced: x, y, theta, momenta; full: x, y, theta and their rates).
    dy : numpy.ndarray
        Filled with dy/dt.
    obs : numpy.ndarray
        Filled with the observation (see ``OBS_NAMES``), if it has N_OBS entries (SLIP:
        the auxiliary outputs, ``AUX_NAMES``, if it has N_AUX entries).
    """
    if pb.kind == SLIP:
        evaluate_slip(pb, t, y, dy, obs)
        return
    sing, signs, w = pb.sing, pb.signs, pb.window
    idx = 0
    near = -1
    for k in range(sing.shape[0]):
        if t >= sing[k]:
            idx = k + 1
        if abs(t - sing[k]) < w:
            near = k
    if near < 0:
        evaluate_at(pb, t, y, signs[idx], dy, obs)
        return
    ts = sing[near]
    nodes = np.empty(4)
    if ts - 2 * w >= pb.ta and ts + 2 * w <= pb.tb:
        nodes[0], nodes[1], nodes[2], nodes[3] = ts - 2 * w, ts - w, ts + w, ts + 2 * w
    elif ts + 4 * w <= pb.tb:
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
    weights = np.empty(4)
    lagrange_weights(nodes, t, weights)
    for i in range(4):
        wt = weights[i]
        sg = signs[near] if nodes[i] < ts else signs[near + 1]
        evaluate_at(pb, nodes[i], y, sg, fi, oi)
        for j in range(n):
            dy[j] += wt * fi[j]
        for j in range(oi.shape[0]):
            # momenta past S_q's dimension are NaN: keep them NaN
            obs[j] += wt * oi[j]


@_jit
def evaluate_slip(pb, t, y, dy, obs):
    """The slip plant (:func:`rollerblader.dynamics.slip.plant`) at (t, y), blades in the
    states ``pb.st``: its own singular-instant treatment over ``pb.piece``, and the left
    limit at the piece's end.

    Parameters
    ----------
    pb : Problem
        A SLIP problem.
    t : float
        Time [s].
    y : numpy.ndarray, shape (10,)
        The plant's state.
    dy : numpy.ndarray, shape (10,)
        Filled with dy/dt.
    obs : numpy.ndarray
        Filled with the auxiliary outputs if it has N_AUX entries; with SLIP_N_OBS
        entries, with the whole observation (see SLIP_QDOT, SLIP_OBS), ``pb.mode`` the
        contact mode.
    """
    slip_at(pb, pb.st, pb.sgn, t, y, dy, obs)


@_jit
def slip_observe_states(pb, t, y, sts, sgns, out):
    """The SLIP observation (SLIP_N_OBS) at (t, y) for several blade states at once (one
    call from Python where the slip run weighs its choices).

    Parameters
    ----------
    pb : Problem
        A SLIP problem (its ``st`` and ``sgn`` are not read).
    t : float
        Time [s].
    y : numpy.ndarray, shape (10,)
        The plant's state.
    sts : numpy.ndarray of int64, shape (m, 2)
        Blade states, one row per choice.
    sgns : numpy.ndarray, shape (m, 2)
        Slip directions, one row per choice.
    out : numpy.ndarray, shape (m, SLIP_N_OBS)
        Filled with the observation of each choice.
    """
    dy = np.empty(y.shape[0])
    for k in range(sts.shape[0]):
        slip_at(pb, sts[k], sgns[k], t, y, dy, out[k])


@_jit
def slip_at(pb, st, sgn, t, y, dy, obs):
    """:func:`evaluate_slip` with the blade states ``st`` and directions ``sgn``.

    Parameters
    ----------
    pb : Problem
        A SLIP problem.
    st : numpy.ndarray of int64, shape (2,)
        Blade states.
    sgn : numpy.ndarray, shape (2,)
        Slip directions.
    t : float
        Time [s].
    y : numpy.ndarray, shape (10,)
        The plant's state.
    dy : numpy.ndarray, shape (10,)
        Filled with dy/dt.
    obs : numpy.ndarray
        As in :func:`evaluate_slip`.
    """
    pa, pe = pb.piece[0], pb.piece[1]
    tt = t
    if pe > pa:
        tt = min(t, np.nextafter(pe, -np.inf))
    aux = obs if obs.shape[0] >= N_AUX else np.empty(N_AUX)
    plant(tt, y, pb.rows, pb.first, pb.periods, pb.P, pb.F, st, sgn, pb.sing, pb.window,
          pa, pe, dy, aux)
    if obs.shape[0] != SLIP_N_OBS:
        return
    ns = pb.periods.shape[0]  # 4 shape variables, or 6 with the blades' steering
    S = np.empty((3, ns))
    shape_eval(pb.rows, pb.first, pb.periods, tt, S)
    q = np.empty(3 + ns)
    q[0], q[1], q[2] = y[0], y[1], y[2]
    for i in range(ns):
        q[3 + i] = S[0, i]
    for i in range(4):  # the observed qdot: the seven fixed-blade coordinates' rates
        obs[SLIP_QDOT + 3 + i] = S[1, i]
    c, s = np.cos(y[2]), np.sin(y[2])
    gd0, gd1, gd2 = obs[8], obs[9], obs[10]  # the projected group velocity
    obs[SLIP_QDOT], obs[SLIP_QDOT + 1], obs[SLIP_QDOT + 2] = gd0, gd1, gd2
    xi = np.empty(3)
    xi[0], xi[1], xi[2] = c * gd0 + s * gd1, -s * gd0 + c * gd1, gd2
    rd = S[1].copy()
    o = np.empty(N_OBS)
    observe(pb.mode, q, rd, xi, pb.P, o)
    s0, s1 = st[0] == STICK, st[1] == STICK
    stick_mode = 0 if (s0 and s1) else (1 if s0 else (2 if s1 else 3))
    res = o[7]
    if stick_mode != pb.mode:
        o2 = np.empty(N_OBS)
        observe(stick_mode, q, rd, xi, pb.P, o2)
        res = o2[7]
    for i in range(N_OBS):
        obs[SLIP_OBS + i] = o[i]
    obs[SLIP_OBS + 7] = res
