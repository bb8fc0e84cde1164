"""Servo loads (hardware.loads): joint torques of the 3-DOF leg against hand-derived
moment balances and the leg's energy, the HS-805BB torque rating, and the gravity-assist
spring against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader._validation import ParameterError
from rollerblader.cli.main import main
from rollerblader.gaits import get_gait
from rollerblader.hardware import LegGeometry, Rig, check_gait
from rollerblader.hardware.loads import (
    HS805BB_TORQUE,
    OZ_IN,
    G,
    LoadSeries,
    Spring,
    best_spring,
    gait_loads,
    generalised,
    joint_torques,
    servo_torques,
)

LEG = LegGeometry()
POSES = [(0.2, math.radians(50), math.radians(-100)), (-0.4, math.radians(70),
         math.radians(-130)), (0.0, math.radians(10), math.radians(-40))]


def _moments(leg: LegGeometry, joints, blade_weight: bool):
    """Servo torques holding a still leg, from moment balances of the weights about the
    ankle, knee and hip axes (lever arms from the leg's own points)."""
    p = leg.points(np.array(joints))
    x = {k: v[0] for k, v in p.items()}
    thigh_c = 0.5 * (x["hip"] + x["knee"])
    shank_c = 0.5 * (x["knee"] + x["ankle"])
    mb = leg.blade_mass if blade_weight else 0.0
    m_ankle = G * mb * (x["axle"] - x["ankle"])                      # the levelling belt
    m_knee = G * (leg.shank_mass * (shank_c - x["knee"]) + mb * (x["axle"] - x["knee"]))
    m_hip = G * (leg.thigh_mass * (thigh_c - x["hip"]) + leg.shank_mass * (shank_c - x["hip"])
                 + mb * (x["axle"] - x["hip"]))
    tau_beta3 = m_knee - m_ankle     # the belt from servo 3 holds the shank and blade
    tau_alpha2 = m_hip - m_knee      # servo 2 holds what the knee's belts do not
    return np.array([0.0, tau_alpha2, tau_beta3 / 2.0])  # servo 3 through its 2:1 gear


@pytest.mark.parametrize("joints", POSES)
def test_static_torques_of_a_lifted_leg_match_the_moment_balance(joints):
    q = generalised(np.array(joints))
    got = servo_torques(joint_torques(LEG, q, np.zeros(3), np.zeros(3), down=False))
    np.testing.assert_allclose(got, _moments(LEG, joints, blade_weight=True), atol=1e-13)


@pytest.mark.parametrize("joints", POSES)
def test_a_blade_on_the_ground_leaves_only_the_links_weight_on_the_servos(joints):
    q = generalised(np.array(joints))
    got = servo_torques(joint_torques(LEG, q, np.zeros(3), np.zeros(3), down=True))
    np.testing.assert_allclose(got, _moments(LEG, joints, blade_weight=False), atol=1e-13)


def test_holding_the_thigh_up_takes_positive_torque_at_servos_2_and_3():
    # the sign convention: + raises the thigh (servo 2) and the shank (servo 3)
    q = generalised(np.array([0.0, math.radians(45), math.radians(-90)]))
    tq = servo_torques(joint_torques(LEG, q, np.zeros(3), np.zeros(3)))
    assert tq[1] > 0 and tq[2] > 0 and tq[0] == 0.0


def _energy(leg: LegGeometry, traj, t: np.ndarray, dt: float = 1e-6) -> np.ndarray:
    """Kinetic + potential energy of the lifted leg at times ``t`` along ``traj`` (t ->
    q (n, 3), ...), from the 3D positions of its points; velocities by central
    differences over +-dt."""
    def pts(qq):
        j = np.stack([qq[..., 0], qq[..., 1], qq[..., 2] - qq[..., 1]], -1)
        p = leg.points(j)
        out = {}
        for k in ("hip", "knee", "ankle", "axle"):
            r, z = p[k][..., 0], p[k][..., 1]
            out[k] = np.stack([r * np.cos(qq[..., 0]), r * np.sin(qq[..., 0]), z], -1)
        return out
    pm, p0, pp = pts(traj(t - dt)[0]), pts(traj(t)[0]), pts(traj(t + dt)[0])
    v = {k: (pp[k] - pm[k]) / (2 * dt) for k in p0}

    def rod(m, a, b):  # a uniform thin bar whose ends move at v[a], v[b]
        return m / 6.0 * (np.sum(v[a] ** 2, -1) + np.sum(v[a] * v[b], -1)
                          + np.sum(v[b] ** 2, -1))
    T = (rod(leg.thigh_mass, "hip", "knee") + rod(leg.shank_mass, "knee", "ankle")
         + 0.5 * leg.blade_mass * np.sum(v["axle"] ** 2, -1))
    z = {k: p0[k][..., 2] for k in p0}
    V = G * (leg.thigh_mass * 0.5 * (z["hip"] + z["knee"])
             + leg.shank_mass * 0.5 * (z["knee"] + z["ankle"]) + leg.blade_mass * z["axle"])
    return T + V


def test_lifted_leg_power_equals_the_rate_of_its_energy():
    # a motion of all three joints at once: the generalised forces' power must be dE/dt
    w = 2 * math.pi * np.array([1.3, 2.0, 1.7])
    q0 = np.array([0.1, math.radians(55), math.radians(-50)])
    amp = np.array([0.5, 0.35, 0.3])
    ph = np.array([0.0, 0.7, 1.9])

    def traj(t):
        arg = np.outer(t, w) + ph
        return q0 + amp * np.sin(arg), amp * w * np.cos(arg), -amp * w**2 * np.sin(arg)

    t = np.linspace(0.0, 1.0, 401)
    q, qd, qdd = traj(t)
    power = np.sum(joint_torques(LEG, q, qd, qdd) * qd, axis=-1)
    h = 1e-4
    dEdt = (_energy(LEG, traj, t + h) - _energy(LEG, traj, t - h)) / (2 * h)
    assert np.abs(power).max() > 1.0  # a motion with real power in it
    np.testing.assert_allclose(power, dEdt, rtol=0, atol=1e-4 * np.abs(power).max())


def test_rated_torque_of_the_hs805bb():
    assert HS805BB_TORQUE.rated_torque(6.0) == pytest.approx(320 * 0.00706155, rel=1e-12)
    assert HS805BB_TORQUE.rated_torque(4.8) == pytest.approx(275 * OZ_IN, rel=1e-12)
    assert HS805BB_TORQUE.rated_torque(5.4) == pytest.approx(297.5 * OZ_IN, rel=1e-12)
    with pytest.raises(ParameterError, match="voltage: got 7.2"):
        HS805BB_TORQUE.rated_torque(7.2)


def _series(tau: np.ndarray, angle: np.ndarray) -> LoadSeries:
    n = len(tau)
    torque = np.zeros((n, 6))
    ang = np.zeros((n, 6))
    torque[:, 1], ang[:, 1] = tau, angle
    return LoadSeries(np.arange(n, dtype=float), torque, ang, np.zeros((n, 2), bool))


def test_spring_lowers_a_held_torque_by_its_own_torque():
    s = np.full(5, 0.3)
    loads = _series(np.full(5, 0.8), s)
    spring = Spring("left2", stiffness=0.5, preload=0.6)
    after = loads.with_springs(spring)
    np.testing.assert_allclose(after.torque[:, 1], 0.8 - (0.6 - 0.5 * 0.3), atol=1e-15)
    assert after.report().peak("left2").peak == pytest.approx(0.35, abs=1e-15)


def test_best_spring_cancels_a_torque_linear_in_the_angle():
    s = np.linspace(-0.3, 0.4, 50)
    loads = _series(0.7 - 1.3 * s, s)
    for method in ("minimax", "lstsq"):
        sp = best_spring(loads, "left2", method)
        assert sp.stiffness == pytest.approx(1.3, abs=1e-9)
        assert sp.preload == pytest.approx(0.7, abs=1e-9)
        assert loads.with_springs(sp).report().peak("left2").peak < 1e-9


def test_minimax_spring_meets_the_chebyshev_closed_form_for_a_cosine_load():
    # tau = A cos(s + c) is concave on the range: the best line has the chord's slope m,
    # touches the curve's parallel tangent at xi, and leaves a peak error of half the gap
    A, c, lo, hi = 0.9, 0.2, 0.0, 1.0
    s = np.linspace(lo, hi, 20001)
    loads = _series(A * np.cos(s + c), s)
    f = lambda x: A * math.cos(x + c)  # noqa: E731
    m = (f(hi) - f(lo)) / (hi - lo)
    xi = math.asin(-m / A) - c
    E = (f(xi) - (f(lo) + m * (xi - lo))) / 2.0
    sp = best_spring(loads, "left2")
    assert sp.stiffness == pytest.approx(-m, abs=1e-6)
    peak = loads.with_springs(sp).report().peak("left2").peak
    assert peak == pytest.approx(E, abs=1e-7)
    # least squares cannot beat minimax on the peak
    ls = best_spring(loads, "left2", "lstsq")
    assert loads.with_springs(ls).report().peak("left2").peak >= peak - 1e-12


def test_servos_2_and_3_carry_the_lifted_leg():
    # paper: servos 2 and 3 carry most of the load when a leg is lifted
    rig = Rig.load()
    check = check_gait(get_gait("gait2"), rig, 1, 4.8)
    loads = gait_loads(check.series, rig.leg)
    up = ~loads.down[:, 0]
    tq = np.abs(loads.torque[:, :3])
    assert tq[up, 1].mean() > 2.0 * tq[~up, 1].mean()
    assert tq[up, 2].mean() > 2.0 * tq[~up, 2].mean()
    assert tq[:, 0].max() < 1e-9  # gamma held: servo 1 carries nothing
    rep = loads.report(4.8)
    assert rep.ok and rep.peak("left2").peak > rep.peak("left3").peak > 0.1


def test_servo_check_prints_torques_and_springs(tmp_path, capsys):
    plot = tmp_path / "check.png"
    code = main(["servo", "check", "gait2", "--plot", str(plot)])
    out = capsys.readouterr().out
    assert code == 0
    assert "peak servo torques of gait 'gait2'" in out and "rated 1.942 N m" in out
    assert "left2   spring" in out and "lower)" in out
    assert plot.stat().st_size > 10_000


def test_servo_check_takes_springs_and_refuses_bad_ones(capsys):
    code = main(["servo", "check", "gait2", "--spring", "left2:0.274:0.456"])
    out = capsys.readouterr().out
    assert code == 0 and "with springs on left2" in out
    lines = out.splitlines()
    i = next(k for k, x in enumerate(lines) if "with springs on left2" in x)
    assert lines[i + 3].split()[0] == "left2"
    assert float(lines[i + 3].split()[1]) < 0.40   # 0.919 N m without it
    code = main(["servo", "check", "gait2", "--spring", "left2:-1:0.5"])
    err = capsys.readouterr().err
    assert code == 2
    assert "--spring: got 'left2:-1:0.5'" in err and len(err.strip().splitlines()) == 1


def test_bad_spring_and_method_name_the_field():
    with pytest.raises(ParameterError, match="spring.stiffness: got -1.0"):
        Spring("left2", stiffness=-1.0)
    with pytest.raises(ParameterError, match="spring.servo: got 'left4'"):
        Spring("left4")
    with pytest.raises(ParameterError, match="method: got 'l1'"):
        best_spring(_series(np.ones(3), np.zeros(3)), "left2", "l1")
    with pytest.raises(ParameterError, match="leg.blade_mass: got -0.1"):
        LegGeometry(blade_mass=-0.1)
