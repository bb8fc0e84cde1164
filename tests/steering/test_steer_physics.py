"""Physics of the steerable robot: both formulations agree, the blades roll along their
steered direction, energy is conserved without actuator work, mirror symmetry, singular
configurations (docs/steering.md)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.gaits.gait import Gait
from rollerblader.gaits.sinusoidal import Sinusoid, SinusoidalLeg
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation import simulate
from rollerblader.simulation.singular import SingularConfigurationError

TOL = dict(rtol=1e-12, atol=1e-14)
STEER = Steering(BladeSteering(0.2, 0.3, 0.0), BladeSteering(-0.1, 0.2, 1.0))


def _steered_gait1():
    return replace(get_gait("gait1"), steering=STEER)


@pytest.mark.parametrize("Ib", [0.0, 0.002])
def test_reduced_and_full_agree_with_steering_and_contact_changes(Ib):
    gait = _steered_gait1()
    a = simulate(Robot(Ib=Ib), gait, cycles=2, formulation="reduced", rate=50, **TOL)
    b = simulate(Robot(Ib=Ib), gait, cycles=2, formulation="full", rate=50, **TOL)
    kinds = [e.kind for e in a.event_log]
    assert "touchdown" in kinds and "liftoff" in kinds
    assert np.max(np.abs(a.q - b.q)) <= 1e-9
    assert np.max(np.abs(a.qdot - b.qdot)) <= 1e-9
    assert np.max(np.abs(a.q[-1, :2])) > 0.1  # it went somewhere


def _blade_velocity_along_axle(res):
    """v_Bi . a_i at every sample, from the convention (not from the model's code):
    B_i = O + R(theta) c_i + d_i w_i, a_i = R(delta_i) w_i."""
    b = res.robot.b
    x, y, th, g1, d1, g2, d2 = res.q.T
    xd, yd, thd, g1d, d1d, g2d, d2d = res.qdot.T
    out = []
    for side, (g, d, gd, dd) in enumerate(((g1, d1, g1d, d1d), (g2, d2, g2d, d2d))):
        sgn = 1.0 if side == 0 else -1.0
        w = sgn * np.stack([-np.sin(th + g), np.cos(th + g)], axis=1)
        Jw = np.stack([-w[:, 1], w[:, 0]], axis=1)
        c = sgn * b * np.stack([-np.sin(th), np.cos(th)], axis=1)  # R(theta) c_i
        Jc = np.stack([-c[:, 1], c[:, 0]], axis=1)
        v = (np.stack([xd, yd], axis=1) + thd[:, None] * Jc + dd[:, None] * w
             + (d * (thd + gd))[:, None] * Jw)
        e = res.steering[:, side]
        a = np.stack([np.cos(e) * w[:, 0] - np.sin(e) * w[:, 1],
                      np.sin(e) * w[:, 0] + np.cos(e) * w[:, 1]], axis=1)
        out.append(np.sum(v * a, axis=1))
    return np.stack(out, axis=1)


def test_blades_down_never_slide_along_their_steered_axles():
    res = simulate(Robot(), _steered_gait1(), cycles=2, rate=200, **TOL)
    slide = _blade_velocity_along_axle(res)
    down = res.contacts
    assert down[:, 0].any() and (~down[:, 0]).any()
    assert np.max(np.abs(slide[down])) < 1e-9
    # a lifted blade does slide along its axle (the check can fail)
    assert np.max(np.abs(slide[~down])) > 1e-3


def _held_gait(Ib_steer=(0.4, -0.3)):
    left = SinusoidalLeg(Sinusoid(0.3), Sinusoid(0.35))
    right = SinusoidalLeg(Sinusoid(-0.2), Sinusoid(0.3))
    return Gait("held", left, right, 1.0,
                steering=Steering(BladeSteering(Ib_steer[0]), BladeSteering(Ib_steer[1])))


def _icr_and_velocity(robot, gait, omega):
    """The body velocity of a rotation at rate omega about the intersection of the two
    steered axle lines (body frame, from the convention)."""
    r = gait.shape(0.0).r
    e = (gait.steering.left.offset, gait.steering.right.offset)
    b = robot.b
    pts, dirs = [], []
    for side, (g, d) in enumerate(((r[0], r[1]), (r[2], r[3]))):
        sgn = 1.0 if side == 0 else -1.0
        w = sgn * np.array([-math.sin(g), math.cos(g)])
        pts.append(np.array([0.0, sgn * b]) + d * w)
        c, s = math.cos(e[side]), math.sin(e[side])
        dirs.append(np.array([c * w[0] - s * w[1], s * w[0] + c * w[1]]))
    k = np.linalg.solve(np.column_stack([dirs[0], -dirs[1]]), pts[1] - pts[0])
    icr = pts[0] + k[0] * dirs[0]
    return icr, np.array([omega * icr[1], -omega * icr[0], omega])


@pytest.mark.parametrize("Ib", [0.0, 0.003])
def test_energy_is_conserved_and_the_robot_turns_about_the_axles_intersection(Ib):
    robot = Robot(Ib=Ib)
    gait = _held_gait()
    icr, xi0 = _icr_and_velocity(robot, gait, 0.8)
    for formulation in ("reduced", "full"):
        res = simulate(robot, gait, cycles=1, formulation=formulation, rate=50,
                       initial_velocity=xi0, **TOL)
        e = res.energy
        assert np.max(np.abs(e - e[0])) <= 1e-10 * e[0]
        # the world position of the body point icr stays where it started
        th = res.q[:, 2]
        px = res.q[:, 0] + np.cos(th) * icr[0] - np.sin(th) * icr[1]
        py = res.q[:, 1] + np.sin(th) * icr[0] + np.cos(th) * icr[1]
        assert np.max(np.hypot(px - px[0], py - py[0])) < 1e-9
        assert abs(res.q[-1, 2] - 0.8) < 1e-9


def test_a_velocity_the_steered_blades_refuse_is_an_error():
    from rollerblader import ParameterError

    _, xi0 = _icr_and_velocity(Robot(), _held_gait(), 0.8)
    with pytest.raises(ParameterError, match="initial_velocity"):
        simulate(Robot(), _held_gait(), cycles=0.1, initial_velocity=xi0 + [0.01, 0, 0])


def test_mirrored_gait_mirrors_the_trajectory():
    gait = _steered_gait1()
    mirror = gait.mirrored()
    assert mirror.steering.left.offset == -STEER.right.offset
    a = simulate(Robot(), gait, cycles=1, rate=50, rtol=1e-11, atol=1e-13)
    b = simulate(Robot(), mirror, cycles=1, rate=50, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(a.q[:, 0] - b.q[:, 0])) < 1e-9
    assert np.max(np.abs(a.q[:, 1] + b.q[:, 1])) < 1e-9
    assert np.max(np.abs(a.q[:, 2] + b.q[:, 2])) < 1e-9
    assert np.max(np.abs(a.steering[:, 0] + b.steering[:, 1])) < 1e-12
    assert np.max(np.abs(a.q[:, 1])) > 1e-2  # not trivially symmetric


def _through_singular(d2_amplitude):
    """Legs along body y, blades steered through delta = 0 together at t = 0, 0.5 and 1:
    there both axle lines lie on the body y axis."""
    d1 = Sinusoid(0.345, 0.075, 1.0, 1.5 * math.pi)
    d2 = Sinusoid(0.345, d2_amplitude, 1.0, 1.5 * math.pi if d2_amplitude == 0.075 else 0.0)
    return Gait("through", SinusoidalLeg(Sinusoid(0.0), d1), SinusoidalLeg(Sinusoid(0.0), d2),
                1.0, steering=Steering(BladeSteering(0.0, 0.3), BladeSteering(0.0, 0.2)))


def test_singular_configurations_with_compatible_rates_are_passed_by_both_formulations():
    gait = _through_singular(0.075)  # d1' + d2' = 0 where the axles coincide
    a = simulate(Robot(), gait, cycles=1, formulation="reduced", rate=100, **TOL)
    b = simulate(Robot(), gait, cycles=1, formulation="full", rate=100, **TOL)
    assert np.all(np.isfinite(a.qdot))
    assert np.max(np.abs(a.q - b.q)) <= 1e-9
    assert a.start.singular
    assert np.max(np.abs(np.diff(a.qdot[:, :3], axis=0))) < 0.2  # no velocity spike


def test_a_singular_configuration_the_rates_cannot_pass_is_an_error_with_time_and_cause():
    gait = _through_singular(0.05)  # d2' != -d1' at t = 0
    with pytest.raises(SingularConfigurationError, match=r"t = 0 s.*infinite velocity"):
        simulate(Robot(), gait, cycles=1)


@pytest.mark.parametrize("formulation", ["reduced", "full"])
def test_a_touchdown_with_the_shape_at_rest_does_not_add_energy(formulation):
    # gait1's strokes end at rest; the blades held turned (delta' = 0) and spinning (Ib)
    gait = replace(get_gait("gait1"), steering=Steering(BladeSteering(0.5),
                                                        BladeSteering(-0.3)))
    res = simulate(Robot(Ib=0.002), gait, cycles=2, formulation=formulation, rate=20,
                   rtol=1e-10, atol=1e-12)
    downs = [e for e in res.event_log if e.kind == "touchdown"]
    assert len(downs) >= 3
    for e in downs:
        assert e.energy_after <= e.energy_before + 1e-12
    assert any(e.energy_after < e.energy_before - 1e-6 for e in downs)  # and some is lost
