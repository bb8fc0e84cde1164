"""The two-blade connection fields, height functions and the small-loop estimate.

Expected values come from elsewhere than the code under test: ReducedDynamics itself, the
simulated motion, the model's mirror symmetry, and the exact simulated displacement."""

import json
import math

import numpy as np
import pytest

from rollerblader import Robot, RollerbladerError
from rollerblader.cli.main import main
from rollerblader.dynamics import ReducedDynamics
from rollerblader.geometry import (
    ShapeSlice,
    SinusoidalLoop,
    compare_with_simulation,
    connection_fields,
    height_function,
    local_connection,
    se2_bracket,
)
from rollerblader.simulation import simulate

ROBOT = Robot()
NAMES = ("gamma1", "d1", "gamma2", "d2")
GG = ShapeSlice(("gamma1", "gamma2"), (("d1", 0.345), ("d2", 0.345)))
DD = ShapeSlice(("d1", "d2"), (("gamma1", 0.3), ("gamma2", -0.2)))


def _slice(vary, r):
    return ShapeSlice(vary, tuple((n, r[NAMES.index(n)]) for n in NAMES if n not in vary))


def test_fields_agree_with_reduced_dynamics_at_random_points():
    rng = np.random.default_rng(1)
    dyn = ReducedDynamics(ROBOT, "both")
    for _ in range(6):
        r = np.array([rng.uniform(0.1, 0.8), rng.uniform(0.25, 0.45),
                      rng.uniform(-0.8, -0.1), rng.uniform(0.25, 0.45)])
        A, B = dyn.connection(r)
        i, j = rng.choice(4, 2, replace=False)
        sl = _slice((NAMES[i], NAMES[j]), r)
        Ac, Ic = local_connection(ROBOT, sl, r[i], r[j])
        np.testing.assert_allclose(Ac, A[:, [i, j]], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Ic, B[:, 0], rtol=1e-12, atol=1e-12)
    f = connection_fields(ROBOT, DD, (0.3, 0.4), (0.3, 0.4), grid=3)
    A, B = dyn.connection([0.3, 0.35, -0.2, 0.4])
    np.testing.assert_allclose(f.A[:, :, 2, 1], A[:, [1, 3]], rtol=1e-12)
    np.testing.assert_allclose(f.Iinv[:, 2, 1], B[:, 0], rtol=1e-12)


@pytest.mark.parametrize("k", range(4))
def test_field_is_the_simulated_motion_of_a_tiny_shape_step(k):
    # xi = -A rdot from rest: a tiny step of one shape variable moves the robot by -A_k dr
    r0 = np.array([0.35, 0.33, -0.25, 0.37])
    eps = 1e-4
    from rollerblader.gaits.gait import Gait
    from rollerblader.gaits.sinusoidal import Sinusoid, SinusoidalLeg

    s = [Sinusoid(x, eps if n == k else 0.0) for n, x in enumerate(r0)]
    gait = Gait("step", SinusoidalLeg(s[0], s[1]), SinusoidalLeg(s[2], s[3]), 1.0)
    res = simulate(ROBOT, gait, cycles=0.02, rate=1000.0)
    dr = eps * math.sin(2 * math.pi * res.t[-1])
    moved = res.q[-1, :3] / dr                      # theta ~ 1e-5: body frame = world frame
    A = local_connection(ROBOT, _slice((NAMES[k], NAMES[(k + 1) % 4]), r0),
                         r0[k], r0[(k + 1) % 4])[0]
    np.testing.assert_allclose(moved, -A[:, 0], rtol=2e-3, atol=2e-3 * np.abs(A).max())


def test_height_function_is_antisymmetric_under_swapping_the_variables():
    for sl, (u, v) in ((GG, (0.4, -0.1)), (DD, (0.3, 0.4))):
        F = height_function(ROBOT, sl, u, v)
        Fs = height_function(ROBOT, ShapeSlice(sl.vary[::-1], sl.fixed), v, u)
        assert np.abs(F).max() > 0.1
        np.testing.assert_allclose(Fs, -F, rtol=1e-6, atol=1e-8)


def test_mirror_symmetry_maps_the_fields():
    # y -> -y: leg 1 at (gamma, d) <-> leg 2 at (-gamma, d); xi -> M xi, M = diag(1, -1, -1).
    # In the (gamma1, gamma2) slice (u, v) -> (-v, -u), rdot -> P rdot with P = [[0, -1],
    # [-1, 0]], so A'(-v, -u) P = M A(u, v); P reverses orientation, so F' = -M F.
    M = np.diag([1.0, -1.0, -1.0])
    P = np.array([[0.0, -1.0], [-1.0, 0.0]])
    a = ShapeSlice(("gamma1", "gamma2"), (("d1", 0.31), ("d2", 0.39)))
    b = ShapeSlice(("gamma1", "gamma2"), (("d1", 0.39), ("d2", 0.31)))
    for u, v in ((0.4, -0.1), (0.6, 0.3), (-0.2, -0.5)):
        A, I = local_connection(ROBOT, a, u, v)
        Am, Im = local_connection(ROBOT, b, -v, -u)
        np.testing.assert_allclose(Am @ P, M @ A, rtol=1e-9, atol=1e-12)
        sign = np.sign(Im[2] * (M @ I)[2])            # the basis of S_q has its own sign
        np.testing.assert_allclose(sign * Im, M @ I, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(height_function(ROBOT, b, -v, -u),
                                   -M @ height_function(ROBOT, a, u, v), rtol=1e-5, atol=1e-7)


def test_se2_bracket_is_the_matrix_commutator():
    def hat(x):
        return np.array([[0, -x[2], x[0]], [x[2], 0, x[1]], [0, 0, 0]])

    a, b = np.array([0.3, -1.2, 0.7]), np.array([-0.5, 0.4, 2.0])
    c = hat(a) @ hat(b) - hat(b) @ hat(a)
    np.testing.assert_allclose(se2_bracket(a, b), [c[0, 2], c[1, 2], c[1, 0]], atol=1e-15)


def _errors(rows, which):
    return np.array([r.relative_error(which) for r in rows])


def test_estimate_converges_to_the_simulated_displacement_in_a_slice_with_a_bracket():
    # the Lie-bracket term is a large part of F here, so a wrong sign would not converge
    A, _ = local_connection(ROBOT, DD, 0.345, 0.345)
    F = height_function(ROBOT, DD, 0.345, 0.345)
    assert np.linalg.norm(se2_bracket(A[:, 0], A[:, 1])) > 0.3 * np.linalg.norm(F[:2])
    rows = compare_with_simulation(ROBOT, SinusoidalLoop(DD, (0.345, 0.345), (0.06, 0.04)),
                                   [0.25, 0.125, 0.0625])
    e = _errors(rows, "total")
    ratios = e[1:] / e[:-1]
    assert np.all((ratios > 0.35) & (ratios < 0.65)), e     # relative error ~ amplitude
    assert e[-1] < 0.06, e


def test_height_alone_misses_the_momentum_drift_of_an_uneven_loop():
    # an uneven loop: the momentum term's drift is of the same (second) order, so the
    # height integral alone stays wrong by a fixed fraction while the full estimate converges
    rows = compare_with_simulation(ROBOT, SinusoidalLoop(GG, (0.3, -0.3), (0.2, 0.1)),
                                   [0.25, 0.125])
    eh, et = _errors(rows, "height"), _errors(rows, "total")
    assert np.all(eh > 1.0), eh
    assert 0.35 < et[1] / et[0] < 0.65 and et[1] < 0.04, et
    # the even circle: the drift cancels over the cycle, the height alone converges too
    rows = compare_with_simulation(ROBOT, SinusoidalLoop(GG, (0.3, -0.3), (0.2, 0.2)),
                                   [0.25, 0.125])
    eh = _errors(rows, "height")
    assert 0.35 < eh[1] / eh[0] < 0.65 and eh[1] < 0.04, eh


def test_singular_points_are_masked_where_the_axle_lines_coincide():
    f = connection_fields(ROBOT, GG, (-0.4, 0.4), (-0.4, 0.4), grid=5)
    assert f.singular.sum() == 1 and f.singular[2, 2]
    assert np.isnan(f.A[:, :, 2, 2]).all() and np.isnan(f.height[:, 2, 2]).all()
    assert np.isfinite(f.A[:, :, ~f.singular]).all()
    # with gamma2 = 0 fixed, every point with gamma1 = 0 is singular (any d1)
    g = connection_fields(ROBOT, ShapeSlice(("gamma1", "d1"), (("gamma2", 0.0), ("d2", 0.3))),
                          (-0.4, 0.4), (0.25, 0.45), grid=5)
    assert g.singular[:, 2].all() and g.singular.sum() == 5
    with pytest.raises(RollerbladerError, match="singular"):
        local_connection(ROBOT, GG, 0.0, 0.0)


def test_cli_writes_the_fields_and_names_a_bad_flag(tmp_path, capsys):
    png, js = tmp_path / "f.png", tmp_path / "f.json"
    assert main(["connection", "--vary", "gamma1,gamma2", "--at", "d1=0.345,d2=0.345",
                 "--range=-0.4:0.4,-0.4:0.4", "--grid", "5", "--out", str(png),
                 "--json", str(js)]) == 0
    assert png.stat().st_size > 10_000
    data = json.loads(js.read_text())
    assert data["singular"][2][2] == 1 and data["xi_theta"]["height"][2][2] is None
    A, _ = local_connection(ROBOT, GG, -0.4, 0.2)
    assert data["xi_y"]["connection_u"][3][0] == pytest.approx(-A[1, 0], rel=1e-12)
    capsys.readouterr()
    for argv, flag in ((["--vary", "gamma1,x"], "--vary"), (["--at", "d1=0.9,d2=0.3"], "--at d1"),
                       (["--grid", "2"], "--grid"), (["--range", "0:1"], "--range")):
        base = {"--vary": "gamma1,gamma2", "--at": "d1=0.3,d2=0.3"}
        base[argv[0]] = argv[1]
        args = ["connection"] + [x for kv in base.items() for x in kv]
        if argv[0] not in ("--vary", "--at"):
            args = ["connection", "--vary", "gamma1,gamma2", "--at", "d1=0.3,d2=0.3", *argv]
        bad = tmp_path / "bad.png"
        assert main(args + ["--out", str(bad)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and flag + ":" in err, err
        assert not bad.exists()


def test_estimate_and_motion_do_not_depend_on_the_loops_period():
    # the reduced equations are homogeneous of degree 2 in (rdot, p): time scale drops out
    from rollerblader.geometry import estimate_loop

    fast = SinusoidalLoop(GG, (0.3, -0.3), (0.05, 0.025), period=1.0)
    slow = SinusoidalLoop(GG, (0.3, -0.3), (0.05, 0.025), period=2.5)
    a, b = estimate_loop(ROBOT, fast), estimate_loop(ROBOT, slow)
    np.testing.assert_allclose(b.height, a.height, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(b.momentum, a.momentum, rtol=1e-9, atol=1e-15)
    da = simulate(ROBOT, fast.gait(), cycles=1.0).cycle_displacements()[0]
    db = simulate(ROBOT, slow.gait(), cycles=1.0).cycle_displacements()[0]
    np.testing.assert_allclose(db, da, rtol=1e-6, atol=1e-12)


def test_connection_has_a_pole_at_the_singular_point_along_d_only():
    # approaching gamma1 = gamma2 = 0 along a ray: the d columns of A and Iinv grow like
    # 1/|gamma|, the gamma columns keep their value along the ray (bounded, direction-dependent)
    def at(g):
        sl = ShapeSlice(("d1", "d2"), (("gamma1", g), ("gamma2", 0.5 * g)))
        Ad, I = local_connection(ROBOT, sl, 0.33, 0.36)
        sl = ShapeSlice(("gamma1", "gamma2"), (("d1", 0.33), ("d2", 0.36)))
        Ag, _ = local_connection(ROBOT, sl, g, 0.5 * g)
        return np.abs(Ad).max(), np.abs(I).max(), Ag

    (d1, i1, g1), (d2, i2, g2) = at(1e-2), at(1e-3)
    assert d2 / d1 == pytest.approx(10.0, rel=0.02) and i2 / i1 == pytest.approx(10.0, rel=0.02)
    np.testing.assert_allclose(g2, g1, rtol=0.02, atol=1e-3)
