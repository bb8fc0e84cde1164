"""What the paper saw (docs/slip.md): a weak leg curves a straight gait, and how weight
trades blade traction against caster friction. Expected values are derived from the
constraints or from scaling, not from earlier runs."""

from __future__ import annotations

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.gaits.scaling import scale_strokes
from rollerblader.simulation import simulate


def _mean_shape(gait, n=4096):
    t = np.arange(n) * gait.period / n
    return np.asarray(gait.shape(t).r).mean(axis=0)


def _weak(gain, side=0):
    gait = get_gait("symmetric")
    gains = (gain, 1.0) if side == 0 else (1.0, gain)
    return scale_strokes(gait, gains, _mean_shape(gait))


def _pivot_speeds(gait, n=20000):
    """Forward speed of each leg's pivot that its blade's constraint fixes when the
    platform does not move sideways (heading 0): (u - b w) sin g1 = d1',
    (u + b w) sin(-g2) = d2' (docs/conventions.md, "Nonholonomic constraints") [m/s]."""
    t = (np.arange(n) + 0.5) * gait.period / n
    s = gait.shape(t)
    return s.rdot[:, 1] / np.sin(s.r[:, 0]), s.rdot[:, 3] / np.sin(-s.r[:, 2])


def _turn(gait, cycles=3):
    return simulate(Robot(), gait, cycles=cycles).cycle_displacements()[-1]


def test_stroke_scaling_keeps_the_cycle_mean_shape_not_the_start_shape():
    gait = get_gait("symmetric")
    mean = _mean_shape(gait)
    assert mean == pytest.approx([0.0, 0.345, 0.0, 0.345], abs=1e-12)  # sinusoid offsets
    assert abs(gait.shape(0.0).r[1] - mean[1]) > 0.07  # d starts at its trough
    assert _mean_shape(_weak(0.8)) == pytest.approx(mean, abs=1e-12)


def test_weak_left_leg_turns_the_robot_left_more_as_its_gain_falls():
    # Derived sign: a weaker left stroke makes the left pivot's constrained forward speed
    # |d1'/sin g1| smaller than the right's (sin(g x) > g sin x for 0 < g < 1), so the
    # platform yaws counter-clockwise (towards the weak side), like a differential drive.
    v1, v2 = _pivot_speeds(_weak(0.9))
    predicted = np.mean(v2 - v1)
    assert predicted > 0
    turns = [_turn(_weak(g))[2] for g in (1.0, 0.95, 0.9, 0.8)]
    assert abs(turns[0]) < 1e-9
    assert np.sign(turns[2]) == np.sign(predicted)
    assert np.all(np.diff(turns) > 1e-3)  # grows monotonically as the gain falls


def test_weak_right_leg_is_the_exact_mirror_of_a_weak_left_leg():
    left, right = _turn(_weak(0.85, 0)), _turn(_weak(0.85, 1))
    assert right == pytest.approx(left * np.array([1.0, -1.0, -1.0]), abs=1e-9)


@pytest.mark.parametrize("M", [1.0, 8.0])
def test_ideal_symmetric_progress_is_kinematic_and_independent_of_mass(M):
    # On its axis (y = theta = 0) the blade constraint gives x' = d1'/sin g1 exactly, so
    # the displacement per cycle is the cycle integral of that, whatever the masses.
    gait = get_gait("symmetric")
    v1, v2 = _pivot_speeds(gait)
    assert v1 == pytest.approx(v2, abs=1e-12)
    expected = float(np.mean(v1)) * gait.period
    got = simulate(Robot(M=M), gait, cycles=2).cycle_displacements()[-1]
    assert got == pytest.approx([expected, 0.0, 0.0], abs=1e-6)


@pytest.mark.parametrize("gait", ["symmetric", "gait2"])
def test_uniform_mass_scaling_leaves_a_coulomb_plant_unchanged(gait):
    # Every force of the plant but the viscous ones is proportional to the weight and the
    # inertia to the masses, so scaling all masses by k leaves the motion as it is.
    robot = Robot(mu=0.3, caster_coulomb=0.05, rolling=0.01)
    a = simulate(robot, get_gait(gait), cycles=2).cycle_displacements()
    b = simulate(robot.scaled(2.5), get_gait(gait), cycles=2).cycle_displacements()
    assert b == pytest.approx(a, abs=1e-8)
    # a mass-independent (viscous) force breaks it: the check can fail
    c = simulate(Robot(mu=0.3, caster_viscous=2.0), get_gait(gait), cycles=2)
    d = simulate(Robot(mu=0.3, caster_viscous=2.0).scaled(2.5), get_gait(gait), cycles=2)
    assert np.abs(c.cycle_displacements() - d.cycle_displacements()).max() > 1e-3


def test_ideal_motion_is_unchanged_by_uniform_mass_scaling():
    gait = get_gait("asymmetric")  # its path depends on the mass ratios
    a = simulate(Robot(), gait, cycles=2).cycle_displacements()
    b = simulate(Robot().scaled(0.3), gait, cycles=2).cycle_displacements()
    c = simulate(Robot(M=6.0), gait, cycles=2).cycle_displacements()
    assert b == pytest.approx(a, abs=1e-9)
    assert np.abs(c - a).max() > 1e-2


def _settled_dx(robot, cycles=100):
    # (from rest the blades slide at the singular start instead of taking the ideal
    # model's impulse, so the pace builds up over some 50 cycles before it settles)
    d = simulate(robot, get_gait("symmetric"), cycles=cycles, rate=1, max_samples=100)\
        .cycle_displacements()[:, 0]
    assert abs(d[-1] - d[-2]) < 1e-6, "not settled"
    return d[-1]


def test_fixed_share_a_heavier_platform_goes_further_below_the_ideal_pace():
    ideal = simulate(Robot(), get_gait("symmetric"), cycles=2).cycle_displacements()[-1, 0]
    dx = [_settled_dx(Robot(M=M, mu=0.3, caster_coulomb=0.05)) for M in (1.0, 3.0, 8.0)]
    assert np.all(np.diff(dx) > 1e-2)
    assert dx[-1] < ideal - 1e-2


def test_the_robot_stalls_when_caster_friction_outgrows_traction_whatever_the_mass():
    # caster Coulomb force / blades' lateral limit = c_c (1 - 2 s) / (2 mu s), s = share
    def robot(M, share, ratio):
        return Robot(M=M, mu=0.3, blade_load=share,
                     caster_coulomb=ratio * 0.3 * 2 * share / (1 - 2 * share))
    moving = _settled_dx(robot(3.0, 0.25, 0.15))
    stalled = [_settled_dx(robot(3.0, 0.25, 0.24)), _settled_dx(robot(6.0, 0.205, 0.24))]
    assert moving > 1.4
    assert max(stalled) < 0.15 * moving  # a tenth of the pace: stalled, not slowed
