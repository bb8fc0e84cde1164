"""The steerable model is derived from the geometry and reduces to the base model at
delta = 0 (docs/steering.md, Derivation)."""

import math

import numpy as np
import sympy as sp

from rollerblader.dynamics import steered as D
from rollerblader.model import steer as T
from rollerblader.model import symbolic as S
from rollerblader.model.robot import Robot

P = D.steer_params(Robot(Ib=0.003))


def _at_zero(expr):
    s = T.symbols()
    return expr.subs({s.q[7]: 0, s.q[8]: 0, s.params[5]: 0})


def test_mass_matrix_at_zero_steering_and_inertia_is_the_base_one_padded():
    M9 = _at_zero(T.mass_matrix())
    M7 = S.mass_matrix()
    assert (M9[:7, :7] - M7).applyfunc(sp.simplify) == sp.zeros(7, 7)
    assert M9[7:, :] == sp.zeros(2, 9) and M9[:, 7:] == sp.zeros(9, 2)


def test_constraints_at_zero_steering_are_the_base_ones():
    Om9 = _at_zero(T.constraint_forms())
    assert (Om9[:, :7] - S.constraint_forms()).applyfunc(sp.simplify) == sp.zeros(2, 7)
    assert Om9[:, 7:] == sp.zeros(2, 2)


def test_fibre_bases_at_zero_steering_are_the_base_ones():
    for mode in ("both", "left", "right"):
        diff = (_at_zero(T.fibre_basis(mode)) - S.fibre_basis(mode)).applyfunc(sp.simplify)
        assert diff == sp.zeros(*diff.shape), mode


def test_steered_constraint_is_the_velocity_along_the_turned_axle_worked_out_by_hand():
    # v_B1 . R(delta1) w1 with w1 = (-sin(theta+gamma1), cos(theta+gamma1)), worked out:
    # the axle is at angle theta + gamma1 + delta1 + pi/2; the pivot's velocity b thetadot
    # along -x_body adds b sin(gamma1 + delta1) thetadot, the leg's swing d1 (thetadot +
    # gamma1dot) along J w1 adds d1 sin(delta1) (thetadot + gamma1dot), the reach cos(delta1) d1dot.
    s = T.symbols()
    x, y, th, g1, d1, g2, d2, e1, e2 = s.q
    xd, yd, thd, g1d, d1d, g2d, d2d, e1d, e2d = s.qd
    b = s.params[4]
    by_hand = (-sp.sin(th + g1 + e1) * xd + sp.cos(th + g1 + e1) * yd
               + (b * sp.sin(g1 + e1) + d1 * sp.sin(e1)) * thd + d1 * sp.sin(e1) * g1d
               + sp.cos(e1) * d1d)
    derived = (T.constraint_forms()[0, :] * sp.Matrix(s.qd))[0]
    assert sp.simplify(sp.expand_trig(derived - by_hand)) == 0


def test_blade_spin_inertia_enters_the_mass_matrix_as_derived():
    s = T.symbols()
    M = T.mass_matrix()
    Ib = s.params[5]
    # theta row: Ic + 2 Ip + 2 Ib + blade terms; delta1 column: Ib (theta, gamma1, delta1)
    assert sp.simplify(M[7, 7] - Ib) == 0
    assert sp.simplify(M[2, 7] - Ib) == 0 and sp.simplify(M[3, 7] - Ib) == 0
    assert M[4, 7] == 0 and M[5, 7] == 0 and M[7, 8] == 0


def test_generated_kernels_are_current():
    from rollerblader.model import steer_codegen

    assert steer_codegen.TARGET.read_text() == steer_codegen.generate()


def _coincident_configuration(g1, d1, g2, d2):
    """Steering angles that put both axle lines on the line through both blades (body
    frame, from the convention: B_i = c_i + d_i w_i, a_i = R(delta_i) w_i)."""
    b = Robot().b
    w1 = np.array([-math.sin(g1), math.cos(g1)])
    w2 = np.array([math.sin(g2), -math.cos(g2)])
    B1 = np.array([0.0, b]) + d1 * w1
    B2 = np.array([0.0, -b]) + d2 * w2
    u = B1 - B2
    ang = math.atan2(u[1], u[0])

    def turn(w):  # delta with R(delta) w parallel to u, folded into (-pi/2, pi/2]
        dl = ang - math.atan2(w[1], w[0])
        return (dl + math.pi / 2) % math.pi - math.pi / 2
    return turn(w1), turn(w2)


def test_two_blade_basis_and_connection_vanish_where_the_steered_axles_coincide():
    g1, d1, g2, d2 = 0.3, 0.33, -0.2, 0.38
    e1, e2 = _coincident_configuration(g1, d1, g2, d2)
    assert abs(e1) > 0.1 and abs(e2) > 0.1  # a singular configuration off gamma = 0
    r = np.array([g1, d1, g2, d2, e1, e2])
    Z, _ = D.raw_basis(0, r, P)
    assert np.max(np.abs(Z)) < 1e-14
    Mb, Ab = D.body_terms(r, P)
    assert np.linalg.matrix_rank(Ab[:, :3], tol=1e-12) == 1
    # elsewhere (steered a little off the line) the connection is regular
    r[4] += 0.05
    Z, _ = D.raw_basis(0, r, P)
    Mb, Ab = D.body_terms(r, P)
    S3 = np.vstack([Ab[:, :3], Z.T @ Mb[:3, :3]])
    assert abs(np.linalg.det(S3)) > 1e-6
