"""Contact transitions (paper Eqs. 16-17; docs/conventions.md, Contact transitions), in
both formulations.

* Touchdown (a constraint is added, or a start from given velocities): an impulse acts
  along the constraints and the shape directions only, so the momentum along every
  direction of the new S_q is conserved and the prescribed shape rate is taken on.
* Liftoff (a constraint is removed): velocities are continuous; the new momenta are
  evaluated from them.

* A jump of the prescribed shape rate (a join in a gait sequence), with or without a
  contact change at that instant: the same law as a touchdown, with the constraints of the
  blades down just after the instant and the shape rates just before and after it
  (docs/conventions.md; applied once per instant).

A start from rest is a touchdown from a state at rest. The reduced versions work with the
fibre bases and momenta; the full versions solve the impulse equations over all
coordinates, M(q) (qdot+ - qdot-) = Omega^T Lambda + (shape impulses), with
Omega qdot+ = 0, by least squares (so they survive a loss of rank). They share nothing but
the generated mass matrix and constraint rows. Every function serves both models: the
fixed blades (shape of 4 variables, parameters ``[M, Ic, Ip, m, b]``) and the steerable
ones (6 variables, ``[M, Ic, Ip, m, b, Ib]``).
"""

from __future__ import annotations

import numpy as np

from ..frames import body_from_world, world_from_body
from ..model.kernels import model_body_terms, model_world_mass
from .common import mode_blades, normalised_basis


def body_momentum(r, xi, rd, P) -> np.ndarray:
    """mu = dl/dxi, the body-frame momentum of the group directions.

    Parameters
    ----------
    r : array_like, shape (n,)
        Shape [rad, m, rad, m(, rad, rad)].
    xi : array_like, shape (3,)
        Body velocity [m/s, m/s, rad/s].
    rd : array_like, shape (n,)
        Shape rate [rad/s, m/s, rad/s, m/s(, rad/s, rad/s)].
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    """
    r = np.asarray(r, float)
    n = 3 + len(r)
    Mb, Ab = np.empty((n, n)), np.empty((2, n))
    model_body_terms(r, P, Mb, Ab)
    return Mb[:3, :3] @ xi + Mb[:3, 3:] @ rd


def reduced_momenta(mode: int, r, rd, mu, P, sgn: float) -> np.ndarray:
    """Momenta (simulator basis) of body momentum ``mu`` in ``mode``: u = Zt^T mu.

    Parameters
    ----------
    mode : int
        Contact mode index.
    r : array_like, shape (n,)
        Shape [rad, m, rad, m(, rad, rad)].
    rd : array_like, shape (n,)
        Shape rate [rad/s, m/s, rad/s, m/s(, rad/s, rad/s)].
    mu : numpy.ndarray, shape (3,)
        Body momentum dl/dxi [kg m/s, kg m/s, kg m^2/s].
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    sgn : float
        Sign of the normalised basis (see ``normalised_basis``).
    """
    Zt, Ztd = np.empty((3, 3)), np.empty((3, 3))
    k, n = normalised_basis(mode, np.asarray(r, float), np.asarray(rd, float), P, sgn, Zt,
                            Ztd)
    return Zt[:, :k].T @ mu


def full_impulse(mode: int, q, gd_minus, rd_minus, rd_plus, P) -> np.ndarray:
    """Group velocity just after a touchdown, an impulsive start or a jump of the shape
    rate, in the full formulation.

    Solves M_gg gd+ - Omega_g^T Lambda = M_gg gd- + M_gr (rd- - rd+),
    Omega_g gd+ = -Omega_r rd+  (blades down after), in the least-squares sense.

    Parameters
    ----------
    mode : int
        Contact mode index after the event.
    q : array_like, shape (3 + n,)
        Configuration at the event [m, m, rad, rad, m, rad, m(, rad, rad)].
    gd_minus : array_like, shape (3,)
        Group velocity just before [m/s, m/s, rad/s].
    rd_minus, rd_plus : array_like, shape (n,)
        Shape rate just before and just after [rad/s, m/s, rad/s, m/s(, rad/s, rad/s)].
    P : numpy.ndarray, shape (5,) or (6,)
        Robot parameters ``[M, Ic, Ip, m, b(, Ib)]``.
    """
    q = np.asarray(q, float)
    nq = len(q)
    M, Om = np.empty((nq, nq)), np.empty((2, nq))
    model_world_mass(q, P, M, Om)
    down = [i for i, d in enumerate(mode_blades(mode)) if d]
    k = len(down)
    K = np.zeros((3 + k, 3 + k))
    rhs = np.zeros(3 + k)
    K[:3, :3] = M[:3, :3]
    rhs[:3] = M[:3, :3] @ gd_minus + M[:3, 3:] @ (np.asarray(rd_minus) - np.asarray(rd_plus))
    for row, blade in enumerate(down):
        K[:3, 3 + row] = -Om[blade, :3]
        K[3 + row, :3] = Om[blade, :3]
        rhs[3 + row] = -Om[blade, 3:] @ rd_plus
    sol = np.linalg.lstsq(K, rhs, rcond=1e-12)[0]
    return sol[:3]


def world_velocity(theta: float, xi) -> np.ndarray:
    """Group velocity (xdot, ydot, thetadot) from the body velocity.

    Parameters
    ----------
    theta : float
        Heading [rad].
    xi : array_like, shape (3,)
        Body velocity (xi_x, xi_y, xi_theta) [m/s, m/s, rad/s].
    """
    return world_from_body(theta, np.asarray(xi[:3], dtype=float))


def body_velocity(theta: float, gd) -> np.ndarray:
    """Body velocity from the group velocity (xdot, ydot, thetadot).

    Parameters
    ----------
    theta : float
        Heading [rad].
    gd : array_like, shape (3,)
        Group velocity (xdot, ydot, thetadot) [m/s, m/s, rad/s].
    """
    return body_from_world(theta, np.asarray(gd[:3], dtype=float))
