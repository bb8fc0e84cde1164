"""The steerable blades on the one compiled engine: its right-hand sides agree with the
independent NumPy formulation of the steerable model, the steered blades never slide
along their axles as docs/steering.md's convention draws them (with steering large enough that
a sign error in one blade's rotation shows by metres per second), and the blades' spin
inertia Ib acts through the steering rate as angular momentum says it must."""

from __future__ import annotations

import numpy as np
import pytest
from test_steer_physics import _blade_velocity_along_axle as _slide  # the convention's

from rollerblader import Robot, get_gait
from rollerblader.dynamics import steered as D
from rollerblader.dynamics.full import full_rhs
from rollerblader.dynamics.reduced import reduced_rhs
from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation import simulate

TOL = dict(rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("mode", [0, 1, 2, 3])
def test_compiled_formulations_equal_the_numpy_steered_model(mode):
    """At random states and shapes the compiled (shape-length dispatched) reduced and full
    right-hand sides equal dynamics.steered's NumPy ones."""
    rng = np.random.default_rng(7 + mode)
    P = D.steer_params(Robot(Ib=0.003))
    k = (1, 2, 2, 3)[mode]
    for _ in range(20):
        r = np.array([rng.uniform(0.2, 0.6), rng.uniform(0.25, 0.42),
                      rng.uniform(-0.6, -0.2), rng.uniform(0.25, 0.42),
                      rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2)])
        rd, rdd = rng.normal(size=6), rng.normal(size=6)
        q = np.concatenate([rng.normal(size=3), r])
        u = rng.normal(size=k)
        y = np.concatenate([q[:3], u])
        dy, xi = np.empty(3 + k), np.empty(3)
        assert reduced_rhs(mode, q, rd, y, P, 1.0, dy, xi) != 0.0
        dy_np, xi_np = D.reduced_rhs(mode, q, rd, y, P, 1.0)
        np.testing.assert_allclose(dy, dy_np, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(xi, xi_np, rtol=1e-10, atol=1e-10)
        gd = rng.normal(size=3)
        qd = np.concatenate([gd, rd])
        dyf, xif = np.empty(6), np.empty(3)
        full_rhs(mode, q, qd, rdd, P, dyf, xif)
        dyf_np, xif_np = D.full_rhs(mode, q, qd, rdd, P)
        np.testing.assert_allclose(dyf, dyf_np, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(xif, xif_np, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("formulation", ["reduced", "full"])
def test_steer_sideways_blades_roll_along_their_steered_directions(formulation):
    res = simulate(Robot(), get_gait("steer-sideways"), cycles=2, rate=200,
                   formulation=formulation, **TOL)
    slide = _slide(res)
    assert np.max(np.abs(slide[res.contacts])) < 1e-9
    # the margin a sign error in one blade's rotation would have to hide in: the blade
    # speeds times sin(2 delta) are of order 0.1 m/s here
    speed = np.hypot(res.qdot[:, 0], res.qdot[:, 1])
    big = np.abs(np.sin(2 * res.steering)).max(axis=0)
    assert speed.max() > 0.3 and big.min() > 0.5


def _spinning_blade(Ib):
    """Both blades lifted, legs held straight out (gamma = 0, d = 0.345): only the left
    blade's steering moves, delta1 = 0.6 sin(2 pi t)."""
    legs = [SinusoidalLeg(Sinusoid(0.0), Sinusoid(0.345), down=False) for _ in range(2)]
    return Gait("spin", legs[0], legs[1], 1.0,
                steering=Steering(left=BladeSteering(0.0, 0.6, 0.0)))


@pytest.mark.parametrize("formulation", ["reduced", "full"])
def test_a_steered_blade_spinning_in_the_air_turns_the_platform_back(formulation):
    """No blade down: the angular momentum about the centre of mass (at O, by symmetry)
    is conserved: (Ic + 2 Ip + 2 Ib + 2 m (b + d)^2) thetadot + Ib delta1dot = 0, so
    theta(t) = -Ib (delta1(t) - delta1(0)) / I. Without the steering rate in the blade's
    spin energy the platform would not turn at all."""
    robot = Robot(Ib=0.004)
    res = simulate(robot, _spinning_blade(robot.Ib), cycles=1, rate=100,
                   formulation=formulation, **TOL)
    inertia = robot.Ic + 2 * robot.Ip + 2 * robot.Ib + 2 * robot.m * (robot.b + 0.345) ** 2
    expected = -robot.Ib * (res.steering[:, 0] - res.steering[0, 0]) / inertia
    np.testing.assert_allclose(res.q[:, 2], expected, atol=1e-9)
    assert np.abs(expected).max() > 1e-3  # the check is not empty
    np.testing.assert_allclose(res.q[:, :2], 0.0, atol=1e-9)  # the centre of mass stays


def test_a_sequence_of_steering_gaits_runs_each_member_as_alone(tmp_path):
    """steer-sideways x2 then its mirror image x1 (which starts with the same legs and
    the mirrored steering: a jump of delta at the join, refused), and steer-sideways x1
    then steer-sideways x1: the sequence moves as its members do, each from where the
    last ended, and both formulations agree."""
    from rollerblader import ParameterError
    from rollerblader.gaits import gait_sequence

    g = get_gait("steer-sideways")
    seq = gait_sequence([(g, 2), (g, 1)], name="sideways-3")
    assert seq.steers
    a = simulate(Robot(), seq, cycles=1, rate=50, **TOL)
    b = simulate(Robot(), g, cycles=3, rate=50, **TOL)
    np.testing.assert_allclose(a.q[-1], b.q[-1], atol=1e-9)
    np.testing.assert_allclose(a.steering, b.steering, atol=1e-12)
    full = simulate(Robot(), seq, cycles=1, rate=50, formulation="full", **TOL)
    np.testing.assert_allclose(full.q[-1], a.q[-1], atol=1e-8)
    with pytest.raises(ParameterError, match="delta1 would jump"):
        gait_sequence([(g, 1), (g.mirrored(), 1)], name="bad")
