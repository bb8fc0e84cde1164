"""The mechanics derived from the geometry agree with the model's worked-out formulas."""

import numpy as np
import sympy as sp

from rollerblader.model import codegen
from rollerblader.model import symbolic as S
from rollerblader.model.kernels import body_terms, world_terms


def test_derived_constraints_equal_the_models_section_4():
    s = S.symbols()
    x, y, th, g1, d1, g2, d2 = s.q
    b = s.params[4]
    # The two lines of docs/conventions.md (Nonholonomic constraints), typed here as the independent reference.
    expected = sp.Matrix([
        [-sp.sin(th + g1), sp.cos(th + g1), b * sp.sin(g1), 0, 1, 0, 0],
        [sp.sin(th + g2), -sp.cos(th + g2), b * sp.sin(g2), 0, 0, 0, 1],
    ])
    diff = (S.constraint_forms() - expected).applyfunc(sp.simplify)
    assert diff == sp.zeros(2, 7)


def test_generated_kernels_are_current():
    assert codegen.TARGET.read_text() == codegen.generate()


def test_mass_matrix_is_symmetric_positive_definite_and_invariant():
    rng = np.random.default_rng(1)
    P = np.array([3.0, 0.04, 0.005, 0.35, 0.12])
    for _ in range(20):
        q = rng.uniform(-1, 1, 7)
        q[4] = q[6] = 0.3
        M, h, Om, Omd = np.empty((7, 7)), np.empty(7), np.empty((2, 7)), np.empty(2)
        world_terms(q, np.zeros(7), P, M, h, Om, Omd)
        assert np.allclose(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        # SE(2) invariance: the body-frame matrix is the world one rotated
        Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
        body_terms(q[3:], P, Mb, Ab)
        c, s_ = np.cos(q[2]), np.sin(q[2])
        T = np.eye(7)
        T[:2, :2] = [[c, -s_], [s_, c]]  # qdot = T (xi, rdot)
        assert np.allclose(T.T @ M @ T, Mb, atol=1e-12)
        assert np.allclose(Om @ T, Ab, atol=1e-12)


def test_kinetic_energy_matches_point_masses_and_inertias():
    """The generated mass matrix against an independent finite-difference computation of
    the blade velocities from the geometry of docs/conventions.md (Geometry)."""
    rng = np.random.default_rng(2)
    M_, Ic, Ip, m, b = 3.0, 0.04, 0.005, 0.35, 0.12
    P = np.array([M_, Ic, Ip, m, b])

    def blades(q):
        x, y, th, g1, d1, g2, d2 = q
        O = np.array([x, y])
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        w1 = np.array([-np.sin(th + g1), np.cos(th + g1)])
        w2 = np.array([np.sin(th + g2), -np.cos(th + g2)])
        return O + R @ [0, b] + d1 * w1, O + R @ [0, -b] + d2 * w2

    for _ in range(10):
        q = rng.uniform(-1, 1, 7)
        qd = rng.uniform(-1, 1, 7)
        eps = 1e-6
        v = [(bp - bm) / (2 * eps) for bp, bm in zip(blades(q + eps * qd), blades(q - eps * qd), strict=True)]
        T = (0.5 * M_ * (qd[0] ** 2 + qd[1] ** 2) + 0.5 * Ic * qd[2] ** 2
             + 0.5 * Ip * ((qd[2] + qd[3]) ** 2 + (qd[2] + qd[5]) ** 2)
             + 0.5 * m * (v[0] @ v[0] + v[1] @ v[1]))
        M, h, Om, Omd = np.empty((7, 7)), np.empty(7), np.empty((2, 7)), np.empty(2)
        world_terms(q, qd, P, M, h, Om, Omd)
        assert abs(0.5 * qd @ M @ qd - T) < 1e-8


def test_fibre_bases_are_annihilated_by_the_constraints():
    for mode, blades in S.MODE_BLADES.items():
        Z = S.fibre_basis(mode)
        A = S.body_constraints()[:, :3]
        for i in blades:
            assert (A[i, :] * Z).applyfunc(sp.simplify) == sp.zeros(1, Z.cols)
        assert Z.rank() == 3 - len(blades)


def test_robot_reads_from_toml_and_refuses_unknown_keys(tmp_path):
    import pytest

    from rollerblader import ParameterError, Robot

    p = tmp_path / "r.toml"
    p.write_text("[robot]\nM = 4.5\nb = 0.1\n")
    r = Robot.from_toml(p)
    assert (r.M, r.b, r.m) == (4.5, 0.1, Robot().m)
    p.write_text("[robot]\nmass = 4.5\n")
    with pytest.raises(ParameterError, match=r"robot\.mass: got 4\.5, expected one of"):
        Robot.from_toml(p)
