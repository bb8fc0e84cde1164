"""Leg kinematics: forward/inverse round trips, the belt coupling, limits and errors."""

from __future__ import annotations

import math

import hardware_support as hs  # the tests' own derivations (tests/hardware)
import numpy as np
import pytest

from rollerblader._validation import ParameterError
from rollerblader.hardware.legs import (
    GEAR,
    LegGeometry,
    ReachError,
    default_leg_file,
    read_leg_file,
)
from rollerblader.hardware.lift import LiftProfile

LEG = LegGeometry()


def workspace(n: int = 2000, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(-0.9, 0.9, n), rng.uniform(0.25, 0.44, n),
                     rng.uniform(0.0, 0.06, n)], -1)


def test_inverse_then_forward_returns_the_target():
    task = workspace()
    joints = LEG.inverse(task[:, 0], task[:, 1], task[:, 2])
    assert not np.isnan(joints).any()
    np.testing.assert_allclose(LEG.forward(joints), task, atol=1e-12)


def test_forward_then_inverse_returns_the_joints_on_the_knee_up_branch():
    rng = np.random.default_rng(2)
    joints = np.stack([rng.uniform(-1, 1, 500), rng.uniform(0.2, 1.5, 500),
                       rng.uniform(-2.6, -0.4, 500)], -1)
    task = LEG.forward(joints)
    back = LEG.inverse(task[:, 0], task[:, 1], task[:, 2])
    np.testing.assert_allclose(back, joints, atol=1e-10)


def test_servo_angles_and_blade_pose_are_inverse_maps():
    task = workspace(300, seed=5)
    servo = LEG.servo_angles(task[:, 0], task[:, 1], task[:, 2])
    np.testing.assert_allclose(LEG.blade_pose(servo), task, atol=1e-12)
    # against the law of cosines on the leg file's dimensions (tests/hardware_support)
    np.testing.assert_allclose(LEG.servo_angles(task[:, 0], task[:, 1], task[:, 2]),
                               hs.servo_angles(task[:, 0], task[:, 1], task[:, 2]),
                               atol=1e-12)
    np.testing.assert_allclose(LEG.inverse(task[:, 0], task[:, 1], task[:, 2]),
                               hs.joint_angles(task[:, 0], task[:, 1], task[:, 2]),
                               atol=1e-12)


def test_contact_point_of_the_linkage_is_at_d_and_height():
    task = workspace(50)
    joints = LEG.inverse(task[:, 0], task[:, 1], task[:, 2])
    pts = LEG.points(joints)
    np.testing.assert_allclose(pts["contact"][:, 0], task[:, 1], atol=1e-12)
    np.testing.assert_allclose(pts["contact"][:, 1], task[:, 2], atol=1e-12)
    # link lengths are what the geometry says
    np.testing.assert_allclose(np.linalg.norm(pts["knee"] - pts["hip"], axis=1), LEG.thigh)
    np.testing.assert_allclose(np.linalg.norm(pts["ankle"] - pts["knee"], axis=1), LEG.shank)


def test_second_belt_keeps_the_blade_bracket_horizontal():
    task = workspace(200)
    pts = LEG.points(LEG.inverse(task[:, 0], task[:, 1], task[:, 2]))
    offset = pts["axle"] - pts["ankle"]
    np.testing.assert_allclose(offset, np.tile([LEG.bracket_length, -LEG.bracket_drop],
                                               (200, 1)), atol=1e-12)


def test_servo3_sets_beta3_the_shank_angle_with_the_horizontal():
    task = workspace(300)
    joints = LEG.inverse(task[:, 0], task[:, 1], task[:, 2])
    servo = LEG.servo_from_joints(joints)
    pts = LEG.points(joints)
    shank = pts["ankle"] - pts["knee"]
    beta3 = np.arctan2(shank[:, 1], shank[:, 0])
    np.testing.assert_allclose(servo[:, 2], GEAR * (beta3 - LEG.beta3_zero), atol=1e-12)
    np.testing.assert_allclose(beta3, joints[:, 1] + joints[:, 2], atol=1e-12)


def test_turning_servo2_alone_leaves_the_shank_angle_unchanged():
    """The belt: with servo 3 still, joint 3 turns by -u2 so beta3 stays put."""
    servo = np.array([[0.1, s2, 0.3] for s2 in np.linspace(-0.5, 0.5, 11)])
    joints = LEG.joints_from_servo(servo)
    pts = LEG.points(joints)
    shank = pts["ankle"] - pts["knee"]
    beta3 = np.arctan2(shank[:, 1], shank[:, 0])
    np.testing.assert_allclose(beta3, beta3[0], atol=1e-12)
    assert np.ptp(joints[:, 2]) == pytest.approx(1.0)  # alpha3 moved by -1 rad overall


def test_joint_speeds_obey_the_belt_equations():
    """alpha2' = u2 and alpha3' = u3/2 - u2, checked against a finite difference of the
    joints along a servo motion, and against the closed forms."""
    t = np.linspace(0.0, 1.0, 2001)
    servo = np.stack([0.2 * np.sin(3 * t), 0.4 * np.sin(5 * t), -0.6 * np.cos(4 * t)], -1)
    u = np.stack([0.6 * np.cos(3 * t), 2.0 * np.cos(5 * t), 2.4 * np.sin(4 * t)], -1)
    joints = LEG.joints_from_servo(servo)
    fd = np.gradient(joints, t, axis=0)
    w = LEG.joint_rates_from_servo(u)
    np.testing.assert_allclose(w[5:-5], fd[5:-5], atol=1e-5)
    np.testing.assert_allclose(w[:, 1], u[:, 1])
    np.testing.assert_allclose(w[:, 2], u[:, 2] / 2 - u[:, 1])
    np.testing.assert_allclose(LEG.servo_rates(w), u, atol=1e-12)


def test_joint_rates_invert_the_legs_jacobian():
    task = workspace(100, seed=3)
    joints = LEG.inverse(task[:, 0], task[:, 1], task[:, 2])
    rates = np.random.default_rng(4).normal(size=(100, 3))
    w = LEG.joint_rates(joints, rates)
    np.testing.assert_allclose(LEG.task_rates(joints, w), rates, atol=1e-10)
    # and the Jacobian is the derivative of forward kinematics
    h = 1e-7
    for k in range(3):
        dj = np.zeros(3)
        dj[k] = h
        fd = (LEG.forward(joints + dj) - LEG.forward(joints - dj)) / (2 * h)
        e = np.zeros((100, 3))
        e[:, k] = 1.0
        np.testing.assert_allclose(LEG.task_rates(joints, e), fd, atol=1e-7)


def test_default_leg_reaches_the_reference_gaits_range_on_the_ground_and_lifted():
    lift = LiftProfile()
    for h in (0.0, lift.clearance, 2 * lift.clearance):
        d = np.linspace(0.27, 0.42, 61)
        task = np.stack([np.full_like(d, 0.4), d, np.full_like(d, h)], -1)
        LEG.solve("left", task)  # raises if any is out of reach or past a limit
    lo, hi = LEG.reach_range(0.0)
    assert lo < 0.27 - 0.05 and hi > 0.42 + 0.05  # with a margin either side


def test_out_of_reach_error_names_leg_time_and_target():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    task = np.array([[0.0, 0.35, 0.0], [0.0, 0.40, 0.0], [0.3, 0.70, 0.0], [0.0, 0.80, 0.0]])
    with pytest.raises(ReachError) as err:
        LEG.solve("right", task, t, "in gait 'x'")
    msg = str(err.value)
    assert "right leg" in msg and "t=0.2000 s" in msg and "d=0.7000 m" in msg
    assert "gamma=17.19 deg" in msg and "the links reach" in msg
    assert "2 samples out of reach" in msg
    assert err.value.leg == "right" and err.value.target == (0.3, 0.7, 0.0)


def test_joint_limit_error_names_the_joint_and_its_limits():
    with pytest.raises(ReachError, match=r"joint alpha1 \(gamma\) would be 68.75 deg, its "
                                         r"limits are -60.0..60.0 deg"):
        LEG.solve("left", [[1.2, 0.35, 0.0]], [0.5])
    # pulled in too close, the thigh would have to lean back past vertical
    with pytest.raises(ReachError, match=r"joint alpha2 \(hip\) would be 91.08 deg"):
        LEG.solve("left", [[0.0, 0.19, 0.0]], [0.5])
    # a knee limit tighter than the links
    stiff = LegGeometry(alpha3_limits=(math.radians(-120), math.radians(-20)))
    with pytest.raises(ReachError, match=r"joint alpha3 \(knee\) would be -131.3"):
        stiff.solve("left", [[0.0, 0.27, 0.0]], [0.5])


def test_default_leg_file_matches_the_documented_defaults():
    leg, poses = read_leg_file(default_leg_file())
    assert leg == LegGeometry()
    assert {"safe", "lifted"} <= set(poses)


def test_leg_file_refuses_unknown_keys_and_bad_values(tmp_path):
    p = tmp_path / "leg.toml"
    p.write_text("[leg]\nthigh = 0.2\nshin = 0.3\n")
    with pytest.raises(ParameterError, match=r"leg.shin"):
        read_leg_file(p)
    p.write_text("[leg]\nthigh = -0.2\n")
    with pytest.raises(ParameterError, match=r"leg.thigh: got -0.2"):
        read_leg_file(p)
    p.write_text("[leg]\nalpha3_limits_deg = [-170.0, 0.0]\n")
    with pytest.raises(ParameterError, match="alpha3_limits"):
        read_leg_file(p)


def test_leg_geometry_round_trips_through_its_table():
    leg = LegGeometry(thigh=0.21, alpha2_zero=math.radians(55))
    assert LegGeometry.from_dict(leg.to_dict()) == leg
