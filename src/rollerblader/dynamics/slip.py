"""Blades that slip, and losses: the equations of the slip plant (docs/slip.md).

The plant is the full formulation (:mod:`rollerblader.dynamics.full`) with a blade state
per blade instead of a contact mode:

* ``UP``: lifted (no force);
* ``FREE``: down with no lateral friction (mu N_i = 0): no lateral force;
* ``STICK``: its constraint omega_i qdot = 0 holds and its multiplier lambda_i is the
  lateral force [N] along its axle w_i (omega_i is the model's row, with
  v_Bi . w_i = omega_i qdot, so the generalised force omega_i^T lambda_i is a force
  lambda_i w_i at the blade);
* ``SLIP``: its constraint is dropped; a Coulomb force -mu N_i s_i w_i acts, s_i = +-1
  the sign of its lateral velocity while it slides;
* ``SMOOTH``: the comparison model: no constraint, a smooth lateral force
  -mu N_i tanh(c v_i / (mu N_i)) (-c v_i when mu = inf), c the viscous coefficient.

Every blade down also feels rolling resistance -c_r N_i sat(rho_i qdot) along J w_i, and
the platform caster friction -(c_v + c_c N_c sat(|v_O|) / |v_O|) v_O at O, with
sat(v) = v / sqrt(v^2 + v0^2) (a Coulomb force made continuous below ``VEL_SCALE``).

The group acceleration follows from Gauss's principle with the sticking rows only, as in
the full formulation (same projection of the velocity, same pseudo-inverse), plus the
friction forces. The shape forces tau_r that hold the prescribed shape follow from the
shape rows of M qddot + h = tau + Q + Omega_S^T lambda, and the state carries four
quadratures: the actuators' work int tau_r . rdot dt and the energy dissipated by lateral
friction, rolling resistance and the casters. Then d/dt T = tau_r . rdot + Q . qdot
exactly (the constraint forces do no work), which is what the energy balance checks.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model._slip_generated import rolling_rows as _rolling_rows_py
from ..model._slip_generated import steer_rolling_rows as _steer_rolling_rows_py
from ..model.kernels import N_SHAPE_STEER, model_world_bias, model_world_mass, shape_eval
from .full import _chol_solve3, _cholesky3, _gauss_step, _pinv_sym

_jit = njit(cache=True, nogil=True)

rolling_rows = _jit(_rolling_rows_py)
steer_rolling_rows = _jit(_steer_rolling_rows_py)


@_jit
def model_rolling_rows(q, P, R):
    """The blades' rolling rows rho_i(q) (2, n) of the model the configuration's length n
    names (7: fixed blades, 9: steerable; v_Bi . J a_i = rho_i(q) qdot).

    Parameters
    ----------
    q : numpy.ndarray, shape (7,) or (9,)
        Configuration.
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters.
    R : numpy.ndarray, shape (2, n)
        Filled with the rows.
    """
    if q.shape[0] == 3 + N_SHAPE_STEER:
        steer_rolling_rows(q, P, R)
    else:
        rolling_rows(q, P, R)

# Blade states.
UP, FREE, STICK, SLIP, SMOOTH = 0, 1, 2, 3, 4
# Velocity [m/s] below which Coulomb rolling and caster friction are made continuous.
VEL_SCALE = 1e-3
# State: x, y, theta, xdot, ydot, thetadot, then the quadratures actuator_work,
# slip_loss, rolling_loss, caster_loss [J].
N_STATE = 10
# Auxiliary outputs of one evaluation.
AUX_NAMES = ("lambda1", "lambda2", "v_lat1", "v_lat2", "v_roll1", "v_roll2",
             "actuator_power", "energy", "xdot", "ydot", "thetadot", "a_lat1", "a_lat2")
N_AUX = len(AUX_NAMES)
# Friction parameter vector F.
F_NAMES = ("mu", "N1", "N2", "viscous_lateral", "rolling", "caster_viscous",
           "caster_coulomb", "N_caster")


def friction_vector(robot) -> np.ndarray:
    """The friction parameters ``F`` (see ``F_NAMES``) of a robot: mu [-], the normal
    loads N1, N2 [N], the smooth lateral coefficient [N s/m], the rolling coefficient [-],
    the caster's viscous [N s/m] and Coulomb [-] coefficients and the casters' load [N].

    Parameters
    ----------
    robot : Robot
        The robot (its weight (M + 2 m) g is split: ``blade_load`` to each blade, the rest
        to the casters).
    """
    W = robot.weight
    n = robot.blade_load * W
    return np.array([robot.mu, n, n, robot.viscous_lateral, robot.rolling,
                     robot.caster_viscous, robot.caster_coulomb,
                     (1.0 - 2.0 * robot.blade_load) * W])


@_jit
def _sat(v):
    return v / math.sqrt(v * v + VEL_SCALE * VEL_SCALE)


@_jit
def plant_at(t, y, rows, first, periods, P, F, st, sgn, dy, aux):
    """Time derivative ``dy`` (N_STATE,) of the slip plant and the auxiliary outputs
    ``aux`` (N_AUX,) at (t, y), blades in the states ``st``.

    Parameters
    ----------
    t : float
        Time [s].
    y : numpy.ndarray, shape (10,)
        x, y, theta [m, rad], their rates [m/s, rad/s] and the quadratures [J].
    rows, first, periods : numpy.ndarray
        The shape path's segment table.
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b]`` (with ``Ib`` after them for the steerable
        model, whose kernels a six-variable shape path selects).
    F : numpy.ndarray, shape (8,)
        Friction parameters (see ``F_NAMES``).
    st : numpy.ndarray of int, shape (2,)
        Blade states (UP, FREE, STICK, SLIP, SMOOTH).
    sgn : numpy.ndarray, shape (2,)
        Sign of each slipping blade's lateral velocity.
    dy : numpy.ndarray, shape (10,)
        Filled with dy/dt.
    aux : numpy.ndarray, shape (13,)
        Filled with the lateral forces [N], lateral and rolling velocities [m/s], the
        actuators' power [W], the kinetic energy [J], the group velocity projected
        onto the sticking constraints [m/s, rad/s] and the lateral accelerations [m/s^2]
        (see ``AUX_NAMES``).
    """
    ns = periods.shape[0]  # 4 shape variables, or 6 with the blades' steering
    nq = 3 + ns
    S = np.empty((3, ns))
    shape_eval(rows, first, periods, t, S)
    q = np.empty(nq)
    qd = np.empty(nq)
    for i in range(3):
        q[i] = y[i]
        qd[i] = y[3 + i]
    for i in range(ns):
        q[3 + i] = S[0, i]
        qd[3 + i] = S[1, i]
    rdd = S[2]
    M = np.empty((nq, nq))
    Om = np.empty((2, nq))
    model_world_mass(q, P, M, Om)
    L = np.empty((3, 3))
    _cholesky3(M, L)
    rws = np.empty(2, dtype=np.int64)
    k = 0
    for i in range(2):
        if st[i] == STICK:
            rws[k] = i
            k += 1
    X = np.empty((3, 2))
    Sp = np.zeros((2, 2))
    col = np.empty(3)
    xc = np.empty(3)
    for j in range(k):
        for c in range(3):
            col[c] = Om[rws[j], c]
        _chol_solve3(L, col, xc)
        for c in range(3):
            X[c, j] = xc[c]
    if k > 0:
        Sm = np.empty((2, 2))
        for i in range(k):
            for j in range(k):
                acc = 0.0
                for c in range(3):
                    acc += Om[rws[i], c] * X[c, j]
                Sm[i, j] = acc
        _pinv_sym(Sm, k, Sp)
    # project the group velocity onto the sticking constraints (as the full formulation)
    viol = np.empty(2)
    corr = np.empty(3)
    for _ in range(2):
        for i in range(k):
            acc = 0.0
            for c in range(nq):
                acc += Om[rws[i], c] * qd[c]
            viol[i] = acc
        _gauss_step(X, Sp, k, viol, corr)
        for c in range(3):
            qd[c] -= corr[c]
    h = np.empty(nq)
    Omd = np.empty(2)
    model_world_bias(q, qd, P, h, Omd)
    R = np.empty((2, nq))
    model_rolling_rows(q, P, R)
    # generalised friction forces Q and the powers they dissipate
    Q = np.zeros(nq)
    mu = F[0]
    p_slip = p_roll = p_cast = 0.0
    lam = np.zeros(2)
    for i in range(2):
        vl = 0.0
        vr = 0.0
        for c in range(nq):
            vl += Om[i, c] * qd[c]
            vr += R[i, c] * qd[c]
        aux[2 + i] = vl
        aux[4 + i] = vr
        if st[i] == UP:
            aux[4 + i] = 0.0
            continue
        N = F[1 + i]
        f = 0.0
        if st[i] == SLIP:
            f = -mu * N * sgn[i]
        elif st[i] == SMOOTH:
            if math.isinf(mu):
                f = -F[3] * vl
            elif mu * N > 0.0:
                f = -mu * N * math.tanh(F[3] * vl / (mu * N))
        if f != 0.0:
            for c in range(nq):
                Q[c] += f * Om[i, c]
            p_slip -= f * vl
            lam[i] = f
        if F[4] > 0.0 and N > 0.0:
            fr = -F[4] * N * _sat(vr)
            for c in range(nq):
                Q[c] += fr * R[i, c]
            p_roll -= fr * vr
    if F[5] > 0.0 or F[6] > 0.0:
        sp2 = qd[0] * qd[0] + qd[1] * qd[1]
        cf = F[5] + F[6] * F[7] / math.sqrt(sp2 + VEL_SCALE * VEL_SCALE)
        Q[0] -= cf * qd[0]
        Q[1] -= cf * qd[1]
        p_cast = cf * sp2
    # Gauss's principle: gddot = a + X S^+ (b - A a), a = M_gg^-1 f
    f0 = np.empty(3)
    for i in range(3):
        acc = -h[i] + Q[i]
        for l in range(ns):
            acc -= M[i, 3 + l] * rdd[l]
        f0[i] = acc
    a = np.empty(3)
    _chol_solve3(L, f0, a)
    res = np.empty(2)
    for i in range(k):
        acc = -Omd[rws[i]]
        for l in range(ns):
            acc -= Om[rws[i], 3 + l] * rdd[l]
        for c in range(3):
            acc -= Om[rws[i], c] * a[c]
        res[i] = acc
    lk = np.zeros(2)
    for i in range(k):
        acc = 0.0
        for j in range(k):
            acc += Sp[i, j] * res[j]
        lk[i] = acc
        lam[rws[i]] = acc
    gdd = np.empty(3)
    for c in range(3):
        acc = a[c]
        for i in range(k):
            acc += X[c, i] * lk[i]
        gdd[c] = acc
    # the shape forces that hold the prescribed shape, and their power
    p_act = 0.0
    for l in range(ns):
        row = 3 + l
        acc = h[row] - Q[row]
        for c in range(3):
            acc += M[row, c] * gdd[c]
        for j in range(ns):
            acc += M[row, 3 + j] * rdd[j]
        for i in range(k):
            acc -= Om[rws[i], row] * lk[i]
        p_act += acc * qd[row]
    energy = 0.0
    for i in range(nq):
        acc = 0.0
        for j in range(nq):
            acc += M[i, j] * qd[j]
        energy += acc * qd[i]
    for c in range(3):
        dy[c] = qd[c]
        dy[3 + c] = gdd[c]
    dy[6] = p_act
    dy[7] = p_slip
    dy[8] = p_roll
    dy[9] = p_cast
    aux[0], aux[1] = lam[0], lam[1]
    aux[6] = p_act
    aux[7] = 0.5 * energy
    for c in range(3):
        aux[8 + c] = qd[c]
    for i in range(2):  # lateral accelerations d/dt (omega_i qdot)
        acc = Omd[i]
        for c in range(3):
            acc += Om[i, c] * gdd[c]
        for l in range(ns):
            acc += Om[i, 3 + l] * rdd[l]
        aux[11 + i] = acc


@_jit
def plant(t, y, rows, first, periods, P, F, st, sgn, sing, window, ta, tb, dy, aux):
    """:func:`plant_at`, with the singular instants ``sing`` of a piece [ta, tb] treated
    as the exact simulator does (rollerblader.simulation.rhs): while both blades stick,
    within ``window`` of one the right-hand side is interpolated in t from four points
    outside it, so the 0/0 there is never evaluated.

    Parameters
    ----------
    t : float
        Time [s].
    y : numpy.ndarray, shape (10,)
        State.
    rows, first, periods : numpy.ndarray
        The shape path's segment table.
    P : numpy.ndarray, shape (5,)
        Robot parameters.
    F : numpy.ndarray, shape (8,)
        Friction parameters.
    st : numpy.ndarray of int, shape (2,)
        Blade states.
    sgn : numpy.ndarray, shape (2,)
        Slip directions.
    sing : numpy.ndarray
        Singular instants [s] of the piece.
    window : float
        Half-width of the interpolation window [s].
    ta, tb : float
        The piece [s].
    dy : numpy.ndarray, shape (10,)
        Filled with dy/dt.
    aux : numpy.ndarray, shape (13,)
        Filled with the auxiliary outputs (see ``AUX_NAMES``).
    """
    near = -1
    if st[0] == STICK and st[1] == STICK:
        for j in range(sing.shape[0]):
            if abs(t - sing[j]) < window:
                near = j
    if near < 0:
        plant_at(t, y, rows, first, periods, P, F, st, sgn, dy, aux)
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
    n, na = dy.shape[0], aux.shape[0]
    dy[:] = 0.0
    aux[:] = 0.0
    fi = np.empty(n)
    ai = np.empty(na)
    for i in range(4):
        wt = 1.0
        for j in range(4):
            if j != i:
                wt *= (t - nodes[j]) / (nodes[i] - nodes[j])
        plant_at(nodes[i], y, rows, first, periods, P, F, st, sgn, fi, ai)
        for j in range(n):
            dy[j] += wt * fi[j]
        for j in range(na):
            aux[j] += wt * ai[j]
