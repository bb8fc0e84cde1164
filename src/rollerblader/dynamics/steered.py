"""Both formulations of the robot with steerable blades (docs/steering.md).

The shape is r = (gamma1, d1, gamma2, d2, delta1, delta2), all prescribed; the state and
the equations are those of the fixed-blade formulations (:mod:`.reduced`, :mod:`.full`)
with the steerable model's generated terms (:mod:`rollerblader.model._steer_generated`):

* **reduced**: state (x, y, theta, u_1..u_k), u the momenta along the simulator's basis
  of S_q (the model's basis, normalised and signed in the two-blade mode as
  :func:`rollerblader.dynamics.common.normalised_basis` does); the connection solves
  [A_g; Z^T M_xx] xi = [-A_r rdot; u - Z^T M_xr rdot] and the momentum equation is
  du_j/dt = mu . (dZ_j/dt + [xi, Z_j]);
* **full**: state (x, y, theta, xdot, ydot, thetadot); at every evaluation the group
  velocity is projected onto the constraints in the metric of M_gg, and the group
  acceleration follows from Gauss's principle (Udwadia-Kalaba) with the 9 x 9 mass matrix
  and the constraint rows v_Bi . a_i = 0. It uses no fibre basis and no momenta.

Plain NumPy (speed is secondary here; the kernels are Python on ``math``).
"""

from __future__ import annotations

import math

import numpy as np

from ..model import _steer_generated as G
from ..modes import MODE_DOWN

N_SHAPE = 6  # gamma1, d1, gamma2, d2, delta1, delta2
N_Q = 3 + N_SHAPE
RCOND = 1e-12


def steer_params(robot) -> np.ndarray:
    """The parameters ``[M, Ic, Ip, m, b, Ib]`` the generated code takes.

    Parameters
    ----------
    robot : Robot
        The robot [kg, kg m^2, kg m^2, kg, m, kg m^2].
    """
    return np.array([robot.M, robot.Ic, robot.Ip, robot.m, robot.b, robot.Ib], dtype=float)


def blades_down(mode: int) -> list[int]:
    """The blades (0 left, 1 right) down in ``mode`` (index into rollerblader.modes.MODES).

    Parameters
    ----------
    mode : int
        Contact mode index.
    """
    return [i for i in (0, 1) if MODE_DOWN[mode][i]]


def body_terms(r, P) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame mass matrix (9, 9) and constraint rows (2, 9) in (xi, rdot) coordinates.

    Parameters
    ----------
    r : array_like, shape (6,)
        Shape [rad, m, rad, m, rad, rad].
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    Mb, Ab = np.empty((N_Q, N_Q)), np.empty((2, N_Q))
    G.body_terms(np.asarray(r, float), P, Mb, Ab)
    return Mb, Ab


def raw_basis(mode: int, r, P) -> tuple[np.ndarray, np.ndarray]:
    """The model's basis of S_q (3, k) and its shape derivative (3, k, 6).

    Parameters
    ----------
    mode : int
        Contact mode index.
    r : array_like, shape (6,)
        Shape [rad, m, rad, m, rad, rad].
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    r = np.asarray(r, float)
    if mode == 0:
        Z, dZ = np.empty(3), np.empty((3, N_SHAPE))
        G.fibre_both(r, P, Z, dZ)
        return Z[:, None], dZ[:, None, :]
    if mode in (1, 2):
        Z, dZ = np.empty((3, 2)), np.empty((3, 2, N_SHAPE))
        (G.fibre_left if mode == 1 else G.fibre_right)(r, P, Z, dZ)
        return Z, dZ
    return np.eye(3), np.zeros((3, 3, N_SHAPE))


def normalised_basis(mode: int, r, rd, P, sgn: float):
    """The simulator's momentum basis Zt (3, k), its time derivative (3, k) and the norm
    of the model's basis (1 outside the two-blade mode; 0 at a singular configuration).

    Parameters
    ----------
    mode : int
        Contact mode index.
    r, rd : array_like, shape (6,)
        Shape and its rate.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    sgn : float
        +1 or -1, flipped at each singular configuration crossed.
    """
    Z, dZ = raw_basis(mode, r, P)
    Zd = dZ @ np.asarray(rd, float)
    if mode != 0:
        return Z, Zd, 1.0
    w = np.array([1.0 / P[4] ** 2, 1.0 / P[4] ** 2, 1.0])
    z, zd = Z[:, 0], Zd[:, 0]
    nn = float(w @ (z * z))
    n = math.sqrt(nn)
    if n == 0.0:
        return Z, Zd, 0.0
    nd = float(w @ (z * zd)) / n
    return (sgn * z / n)[:, None], (sgn * (zd / n - z * nd / nn))[:, None], n


def _bracket(xi, z):
    """[xi, z] in se(2) (body twists (v_x, v_y, omega))."""
    return np.array([-xi[2] * z[1] + z[2] * xi[1], xi[2] * z[0] - z[2] * xi[0], 0.0])


def connection(mode: int, r, rd, u, P, sgn: float):
    """Body velocity from shape, shape rate and momenta ``u`` (simulator basis).

    Parameters
    ----------
    mode : int
        Contact mode index.
    r, rd : array_like, shape (6,)
        Shape and its rate.
    u : array_like, shape (k,)
        Momenta along the simulator's basis.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    sgn : float
        Sign of the normalised basis.

    Returns
    -------
    xi : numpy.ndarray, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    mu : numpy.ndarray, shape (3,)
        Body momentum dl/dxi.
    Zt, Ztd : numpy.ndarray, shape (3, k)
        The basis and its rate.
    """
    rd = np.asarray(rd, float)
    Mb, Ab = body_terms(r, P)
    Zt, Ztd, _ = normalised_basis(mode, r, rd, P, sgn)
    down = blades_down(mode)
    S = np.vstack([Ab[down, :3], Zt.T @ Mb[:3, :3]])
    rhs = np.concatenate([-Ab[down, 3:] @ rd, np.asarray(u, float) - Zt.T @ Mb[:3, 3:] @ rd])
    xi = np.linalg.solve(S, rhs)
    mu = Mb[:3, :3] @ xi + Mb[:3, 3:] @ rd
    return xi, mu, Zt, Ztd


def reduced_rhs(mode: int, q, rd, y, P, sgn: float):
    """dy/dt of the reduced state y = (x, y, theta, u_1..u_k), and the body velocity.

    Parameters
    ----------
    mode : int
        Contact mode index.
    q : array_like, shape (9,)
        Configuration with the prescribed shape in q[3:].
    rd : array_like, shape (6,)
        Prescribed shape rate.
    y : array_like, shape (3 + k,)
        The state.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    sgn : float
        Sign of the normalised basis.
    """
    xi, mu, Zt, Ztd = connection(mode, q[3:], rd, y[3:], P, sgn)
    dy = np.empty(len(y))
    c, s = math.cos(y[2]), math.sin(y[2])
    dy[0] = c * xi[0] - s * xi[1]
    dy[1] = s * xi[0] + c * xi[1]
    dy[2] = xi[2]
    for j in range(Zt.shape[1]):
        dy[3 + j] = mu @ (Ztd[:, j] + _bracket(xi, Zt[:, j]))
    return dy, xi


def world_terms(q, qd, P):
    """World mass matrix (9, 9), bias Mdot qdot - dT/dq (9,), constraint rows (2, 9) and
    their rate times qdot (2,).

    Parameters
    ----------
    q, qd : array_like, shape (9,)
        Configuration and velocity.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    M, Om = np.empty((N_Q, N_Q)), np.empty((2, N_Q))
    h, Omd = np.empty(N_Q), np.empty(2)
    G.world_mass(q, P, M, Om)
    G.world_bias(q, qd, P, h, Omd)
    return M, h, Om, Omd


def _projector(M, Om, down):
    A = Om[down, :3]
    X = np.linalg.solve(M[:3, :3], A.T)
    Sp = np.linalg.pinv(A @ X, rcond=RCOND, hermitian=True) if down else np.zeros((0, 0))
    return A, X, Sp


def project(mode: int, q, qd, P) -> np.ndarray:
    """The group velocity of ``qd`` projected onto the constraints of the blades down, in
    the metric of M_gg (least squares, so a loss of rank is survived).

    Parameters
    ----------
    mode : int
        Contact mode index.
    q, qd : array_like, shape (9,)
        Configuration and velocity (shape rate prescribed in qd[3:]).
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    M, Om = np.empty((N_Q, N_Q)), np.empty((2, N_Q))
    G.world_mass(np.asarray(q, float), P, M, Om)
    down = blades_down(mode)
    qd = np.array(qd, float)
    if not down:
        return qd[:3]
    _, X, Sp = _projector(M, Om, down)
    for _ in range(2):
        qd[:3] -= X @ (Sp @ (Om[down] @ qd))
    return qd[:3]


def full_rhs(mode: int, q, qd, rdd, P):
    """dy/dt of the full state y = (x, y, theta, xdot, ydot, thetadot), and the body
    velocity.

    Parameters
    ----------
    mode : int
        Contact mode index.
    q : array_like, shape (9,)
        Configuration (prescribed shape in q[3:]).
    qd : array_like, shape (9,)
        Velocity (the state's group velocity, the prescribed shape rate in qd[3:]).
    rdd : array_like, shape (6,)
        Prescribed shape acceleration.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    q = np.asarray(q, float)
    qd = np.array(qd, float)
    qd[:3] = project(mode, q, qd, P)
    M, h, Om, Omd = world_terms(q, qd, P)
    down = blades_down(mode)
    a = np.linalg.solve(M[:3, :3], -h[:3] - M[:3, 3:] @ rdd)
    if down:
        A, X, Sp = _projector(M, Om, down)
        b = -Omd[down] - Om[down, 3:] @ rdd
        a = a + X @ (Sp @ (b - A @ a))
    dy = np.concatenate([qd[:3], a])
    c, s = math.cos(q[2]), math.sin(q[2])
    xi = np.array([c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], qd[2]])
    return dy, xi


def body_momentum(r, xi, rd, P) -> np.ndarray:
    """mu = dl/dxi [kg m/s, kg m/s, kg m^2/s].

    Parameters
    ----------
    r, rd : array_like, shape (6,)
        Shape and its rate.
    xi : array_like, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    Mb, _ = body_terms(r, P)
    return Mb[:3, :3] @ np.asarray(xi, float) + Mb[:3, 3:] @ np.asarray(rd, float)


def reduced_momenta(mode: int, r, rd, mu, P, sgn: float) -> np.ndarray:
    """The momenta u = Zt^T mu along the simulator's basis.

    Parameters
    ----------
    mode : int
        Contact mode index.
    r, rd : array_like, shape (6,)
        Shape and its rate.
    mu : array_like, shape (3,)
        Body momentum.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    sgn : float
        Sign of the normalised basis.
    """
    Zt, _, _ = normalised_basis(mode, r, rd, P, sgn)
    return Zt.T @ np.asarray(mu, float)


def full_impulse(mode: int, q, gd_minus, rd_minus, rd_plus, P) -> np.ndarray:
    """Group velocity just after a touchdown (or an impulsive start): the impulse acts
    along the constraints and the shape directions only (paper Eq. 16), solved over all
    nine coordinates by least squares:
    M_gg gd+ - A^T Lambda = M_gg gd- + M_gr (rd- - rd+),  A gd+ = -Omega_r rd+.

    Parameters
    ----------
    mode : int
        Contact mode index after the event.
    q : array_like, shape (9,)
        Configuration at the event.
    gd_minus : array_like, shape (3,)
        Group velocity just before [m/s, m/s, rad/s].
    rd_minus, rd_plus : array_like, shape (6,)
        Shape rate just before and just after.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    M, Om = np.empty((N_Q, N_Q)), np.empty((2, N_Q))
    G.world_mass(np.asarray(q, float), P, M, Om)
    down = blades_down(mode)
    k = len(down)
    K = np.zeros((3 + k, 3 + k))
    rhs = np.zeros(3 + k)
    K[:3, :3] = M[:3, :3]
    rhs[:3] = M[:3, :3] @ np.asarray(gd_minus, float) + M[:3, 3:] @ (
        np.asarray(rd_minus, float) - np.asarray(rd_plus, float))
    for row, blade in enumerate(down):
        K[:3, 3 + row] = -Om[blade, :3]
        K[3 + row, :3] = Om[blade, :3]
        rhs[3 + row] = -Om[blade, 3:] @ rd_plus
    return np.linalg.lstsq(K, rhs, rcond=1e-12)[0][:3]


def observe(mode: int, q, rd, xi, P) -> np.ndarray:
    """The observation (``rollerblader.dynamics.common.OBS_NAMES``): world velocity, the
    momenta along the model's basis of S_q (NaN past its dimension), kinetic energy [J]
    and the largest |v_Bi . a_i| [m/s] over the blades down.

    Parameters
    ----------
    mode : int
        Contact mode index.
    q : array_like, shape (9,)
        Configuration.
    rd : array_like, shape (6,)
        Shape rate.
    xi : array_like, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    q = np.asarray(q, float)
    Mb, Ab = body_terms(q[3:], P)
    v = np.concatenate([xi, rd])
    mv = Mb @ v
    obs = np.full(8, np.nan)
    c, s = math.cos(q[2]), math.sin(q[2])
    obs[0] = c * xi[0] - s * xi[1]
    obs[1] = s * xi[0] + c * xi[1]
    obs[2] = xi[2]
    Z, _ = raw_basis(mode, q[3:], P)
    obs[3:3 + Z.shape[1]] = Z.T @ mv[:3]
    obs[6] = 0.5 * float(v @ mv)
    down = blades_down(mode)
    obs[7] = float(np.max(np.abs(Ab[down] @ v))) if down else 0.0
    return obs


def kinetic_energy(P, r, xi, rd) -> float:
    """Kinetic energy [J] at shape r with body velocity xi and shape rate rd.

    Parameters
    ----------
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    r, rd : array_like, shape (6,)
        Shape and its rate.
    xi : array_like, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    """
    Mb, _ = body_terms(r, P)
    v = np.concatenate([xi, rd])
    return 0.5 * float(v @ Mb @ v)


def blade_points(q, P) -> np.ndarray:
    """World positions of the two contact points, rows (B1, B2) [m].

    Parameters
    ----------
    q : array_like, shape (9,)
        Configuration.
    P : numpy.ndarray, shape (6,)
        ``[M, Ic, Ip, m, b, Ib]``.
    """
    B = np.empty((2, 2))
    G.blade_points(np.asarray(q, float), P, B)
    return B
