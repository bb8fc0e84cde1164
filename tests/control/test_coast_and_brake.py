"""The built-in ``coast`` and ``brake``: coasting keeps the energy and the momentum,
braking stops the robot from every velocity of the range with its two touchdowns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import ParameterError, Robot
from rollerblader.gaits import gait_sequence, get_gait
from rollerblader.gaits.braking import BRAKE_TIMES, REFERENCE_SHAPE, brake_for
from rollerblader.hardware import Rig
from rollerblader.hardware.playback import check_gait
from rollerblader.hardware.servo_model import ServoDynamics, follow
from rollerblader.simulation import simulate

ROBOT = Robot()
M, IC, IP, MB, B = ROBOT.params
M_TOT = M + 2 * MB


def blades(q):
    """World positions of the two blades (docs/conventions.md, "Geometry"), for samples q (n, 7)."""
    x, y, th, g1, d1, g2, d2 = q.T
    b1 = np.stack([x - B * np.sin(th) - d1 * np.sin(th + g1),
                   y + B * np.cos(th) + d1 * np.cos(th + g1)], axis=1)
    b2 = np.stack([x + B * np.sin(th) + d2 * np.sin(th + g2),
                   y - B * np.cos(th) - d2 * np.cos(th + g2)], axis=1)
    return b1, b2


def centre_of_mass(q):
    b1, b2 = blades(q)
    return (M * q[:, :2] + MB * (b1 + b2)) / M_TOT


def linear_momentum(q, gd):
    """p = M v_O + m (v_B1 + v_B2) with the shape held (v_B = v_O + omega J (B - O))."""
    b1, b2 = blades(q[None, :])
    o = q[:2]
    p = M_TOT * gd[:2]
    for bk in (b1[0], b2[0]):
        rel = bk - o
        p = p + MB * gd[2] * np.array([-rel[1], rel[0]])
    return p


# -- coast -----------------------------------------------------------------------------------
def test_coast_alone_lifts_both_blades_and_holds_the_reference_shape():
    g = get_gait("coast")
    assert g.duty_factors == (0.0, 0.0)
    r = g.shape(np.linspace(0, 1, 11))
    assert np.all(r.r == np.array(REFERENCE_SHAPE)) and np.all(r.rdot == 0)
    res = simulate(ROBOT, g, cycles=2)  # from rest nothing moves
    assert np.abs(res.q[:, :3]).max() == 0.0


@pytest.mark.parametrize("xi", [(0.5, -0.2, 1.5), (0.8, 0.3, 0.0), (0.0, 0.0, -2.0)])
def test_coast_keeps_the_energy_and_rolls_as_the_momentum_dictates(xi):
    res = simulate(ROBOT, get_gait("coast"), cycles=3, initial_velocity=xi)
    assert not res.contacts.any()
    e = res.energy
    assert np.abs(e - e[0]).max() < 1e-9
    # no force in the plane: the centre of mass moves in a straight line at the velocity
    # it had at the start, and the platform turns at its starting rate
    com = centre_of_mass(res.q)
    th0 = 0.0
    v0 = np.array([xi[0] * math.cos(th0) - xi[1] * math.sin(th0),
                   xi[0] * math.sin(th0) + xi[1] * math.cos(th0)])
    v_com = linear_momentum(res.q[0], np.array([*v0, xi[2]])) / M_TOT
    assert np.abs(com - (com[0] + np.outer(res.t, v_com))).max() < 1e-9
    assert np.abs(res.qdot[:, 2] - xi[2]).max() < 1e-9
    # so O runs round a circle about the centre of mass (or along a line, not turning)
    radius = np.hypot(*(res.q[:, :2] - com).T)
    assert np.abs(radius - radius[0]).max() < 1e-9


def test_coast_in_a_sequence_holds_the_shape_where_the_previous_segment_ended():
    seq = gait_sequence([("gait2", 5), ("coast", 3)])
    end = get_gait("gait2").path.before(5.0).r
    assert tuple(seq.parts[1].gait.shape(0.3).r) == tuple(end)
    res = simulate(ROBOT, seq)
    # (the last sample, t = 8 s, is right-continuous: the wrap's touchdown has acted)
    k = (res.t >= 5.0) & (res.t < 8.0 - 1e-9)
    assert not res.contacts[k].any()
    assert np.abs(res.energy[k] - res.energy[k][0]).max() < 1e-9
    assert res.energy[k][0] > 0.01  # it rolls on


# -- brake -----------------------------------------------------------------------------------
def velocity_grid():
    out = []
    for speed in (0.0, 0.4, 1.0):
        for ang in np.radians([0, 60, 135, 200, 270]):
            for w in (-2.0, 0.0, 1.0, 2.0):
                if speed == 0.0 and (ang != 0 or w == 0.0):
                    continue
                out.append((speed * math.cos(ang), speed * math.sin(ang), w))
    return out


def test_brake_stops_the_robot_from_every_velocity_of_the_range():
    g = get_gait("brake")
    worst = 0.0
    grid = velocity_grid()
    assert len(grid) == 43
    for xi in grid:
        res = simulate(ROBOT, g, initial_velocity=xi)
        e0 = res.start.energy_after
        assert e0 == pytest.approx(res.start.energy_before, rel=1e-12)  # blades up
        worst = max(worst, res.energy[-1] / e0)
        # at rest from the second touchdown on (the platform turns a little in place
        # while leg 2 returns in the air, and is at rest again at the end)
        hold = (res.t >= BRAKE_TIMES[2] + 1e-9) & (res.t <= BRAKE_TIMES[3])
        assert np.abs(res.qdot[hold, :3]).max() < 1e-9
        assert np.abs(res.qdot[-1, :3]).max() < 1e-9
        com = centre_of_mass(res.q[res.t >= BRAKE_TIMES[2]])
        assert np.abs(com - com[0]).max() < 1e-9
    assert worst <= 0.01
    assert worst < 1e-20  # the two touchdowns remove all of it, up to round-off


def test_the_first_touchdown_leaves_a_translation_along_the_parallel_blades():
    xi = (0.6, -0.5, 1.7)
    res = simulate(ROBOT, get_gait("brake"), initial_velocity=xi)
    td = [e for e in res.events if e.kind == "touchdown"]
    assert [e.t for e in td] == pytest.approx([BRAKE_TIMES[0]] * 2 + [BRAKE_TIMES[2]] * 2)
    first = td[1]  # after both blades are down
    k = int(np.argmin(np.abs(res.t - first.t)))
    q = res.q[k]
    assert q[3] == pytest.approx(q[5])  # legs parallel
    gd_after = np.array(first.qdot_after[:3])
    assert abs(gd_after[2]) < 1e-12  # no rotation left
    u = np.array([math.cos(q[2] + q[3]), math.sin(q[2] + q[3])])
    assert abs(gd_after[0] * u[1] - gd_after[1] * u[0]) < 1e-12  # along the blades
    # the touchdown keeps the linear momentum along u and removes the rest
    p = linear_momentum(q, np.array(td[0].qdot_before[:3]))
    assert first.energy_after == pytest.approx((p @ u) ** 2 / (2 * M_TOT), rel=1e-9)
    assert td[-1].energy_after < 1e-20


def test_brake_in_a_sequence_stops_a_rolling_robot():
    seq = gait_sequence([("gait2", 5), ("coast", 3), ("brake", 1)])
    res = simulate(ROBOT, seq)
    k8 = int(np.argmin(np.abs(res.t - 8.0)))
    assert res.energy[k8] > 0.01
    assert res.energy[-1] <= 1e-20 * res.energy[k8]
    assert seq.parts[2].gait.parts[0].gait.shape(0.0).r == pytest.approx(
        get_gait("gait2").path.before(5.0).r)


@pytest.mark.parametrize("shape", [(0.0, 0.3, -0.5, 0.4), (0.7, 0.42, 0.2, 0.27)])
def test_a_brake_designed_for_another_start_shape_stops_the_robot(shape):
    g = brake_for(ROBOT, shape)
    assert tuple(g.shape(0.0).r) == pytest.approx(shape)
    assert tuple(g.path.before(g.period).r) == pytest.approx(shape)
    for xi in [(1.0, 0.0, 0.0), (0.0, -0.7, 2.0)]:
        res = simulate(ROBOT, g, initial_velocity=xi)
        assert res.energy[-1] < 1e-20 * res.start.energy_after


def test_a_shape_with_both_legs_near_gamma_zero_has_no_brake():
    with pytest.raises(ParameterError, match=r"^brake\.shape: .*two touchdowns stop"):
        brake_for(ROBOT, (0.05, 0.3, -0.02, 0.3))


def test_the_fixed_brake_on_robots_30_percent_off_still_meets_the_bound():
    # only the ratios of the masses matter (scaling every one by 1.3 changes nothing);
    # a platform 30 % heavier or a platform inertia 30 % lower moves the second
    # touchdown's best angle by under 0.01 rad
    assert simulate(Robot(M=1.3 * M, m=1.3 * MB, Ic=1.3 * IC, Ip=1.3 * IP),
                    get_gait("brake"), initial_velocity=(1.0, 0.0, 2.0)).energy[-1] < 1e-20
    def second_angle(rob):
        swing = brake_for(rob).parts[2]
        return swing.gait.path.before(swing.duration).r[2]

    for rob in (Robot(M=1.3 * M), Robot(Ic=0.7 * IC)):
        assert 1e-4 < abs(second_angle(rob) - second_angle(ROBOT)) < 0.01
        res = simulate(rob, get_gait("brake"), initial_velocity=(1.0, 0.0, 2.0))
        frac = res.energy[-1] / res.start.energy_after
        assert 1e-12 < frac < 0.01  # not exact any more, far inside the bound
        tuned = simulate(rob, brake_for(rob), initial_velocity=(1.0, 0.0, 2.0))
        assert tuned.energy[-1] < 1e-20 * tuned.start.energy_after


def test_servo_lag_is_out_of_scope_a_lagging_brake_fails_the_bound():
    # servos that lag by 60 ms are still moving at the touchdowns and short of the
    # second touchdown's angle: documented as out of scope (docs/control.md)
    lagged = follow(get_gait("brake"), ServoDynamics(tau=0.06, space="shape"), tol=1e-6,
                    max_knots=1024).gait
    res = simulate(ROBOT, lagged, initial_velocity=(1.0, 0.0, 2.0))
    assert res.energy[-1] / res.start.energy_after > 0.01


def test_brake_and_coast_are_inside_the_prototypes_servo_limits():
    rig = Rig.load()
    for name in ("brake", "coast"):
        report = check_gait(get_gait(name), rig).speeds
        assert report.refusal() is None, name


def test_the_turn_in_the_air_is_geometric():
    # while leg 2 swings with both blades up after the first touchdown, the platform
    # turns by the integral of the zero-momentum connection along the path (quadrature),
    # whatever the robot's speed
    from rollerblader.gaits.braking import air_turn

    g = get_gait("brake")
    a = g.parts[2].gait.shape(0.0).r
    b = g.parts[2].gait.path.before(g.parts[2].duration).r
    expected = air_turn(ROBOT.params, a, b, 1)
    assert 0.1 < expected < 0.4
    t0, t1 = BRAKE_TIMES[1], BRAKE_TIMES[2]
    for xi in [(0.2, 0.0, 0.0), (1.0, -0.3, 2.0)]:
        res = simulate(ROBOT, g, initial_velocity=xi)
        k0, k1 = (int(np.argmin(np.abs(res.t - t))) for t in (t0, t1))
        assert res.q[k1, 2] - res.q[k0, 2] == pytest.approx(expected, abs=1e-9)
