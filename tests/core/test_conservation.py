"""Conservation laws and exact solutions with the shape frozen or the blades lifted."""

import numpy as np
import pytest

from rollerblader import Robot
from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg
from rollerblader.simulation import SingularConfigurationError, simulate

ROBOT = Robot()


def frozen(g1, d1, g2, d2, down=(True, True)):
    return Gait("frozen", SinusoidalLeg(Sinusoid(g1), Sinusoid(d1), down[0]),
                SinusoidalLeg(Sinusoid(g2), Sinusoid(d2), down[1]))


def axle_intersection(g1, d1, g2, d2, b=ROBOT.b):
    """Where the two axle lines meet, in the body frame (independent of the package)."""
    p1, u1 = np.array([0, b]), np.array([-np.sin(g1), np.cos(g1)])
    p2, u2 = np.array([0, -b]), np.array([np.sin(g2), -np.cos(g2)])
    s = np.linalg.solve(np.column_stack([u1, -u2]), p2 - p1)
    return p1 + s[0] * u1


@pytest.mark.parametrize("form", ["reduced", "full"])
def test_frozen_shape_turns_at_constant_rate_about_the_axle_intersection(form):
    g1, d1, g2, d2 = 0.4, 0.35, -0.1, 0.3
    c = axle_intersection(g1, d1, g2, d2)
    w = 1.7
    xi0 = (w * c[1], -w * c[0], w)  # v_O = w x (O - c)
    res = simulate(ROBOT, frozen(g1, d1, g2, d2), cycles=3, formulation=form,
                   initial_velocity=xi0)
    assert np.abs(res.qdot[:, 2] - w).max() < 1e-9
    assert np.abs(res.energy - res.energy[0]).max() < 1e-9 * res.energy[0]
    # O stays on the circle about the (world-fixed) centre of rotation
    centre = c  # at t = 0 the body and world frames coincide
    radius = np.hypot(*(res.q[:, :2] - centre).T)
    assert np.abs(radius - np.hypot(*centre)).max() < 1e-9


def test_frozen_shape_with_parallel_axles_translates_along_the_rolling_direction():
    g = 0.3
    v = 0.8
    xi0 = (v * np.cos(g), v * np.sin(g), 0.0)
    res = simulate(ROBOT, frozen(g, 0.3, g, 0.35), cycles=2, initial_velocity=xi0)
    assert np.abs(res.qdot[:, 2]).max() < 1e-12
    assert np.abs(res.qdot[:, 0] - xi0[0]).max() < 1e-9
    assert np.abs(res.qdot[:, 1] - xi0[1]).max() < 1e-9


@pytest.mark.parametrize("form", ["reduced", "full"])
def test_no_blade_down_conserves_the_spatial_momentum(form):
    """With both blades lifted nothing but the casters (ideal) touches the ground: the
    linear and angular momentum in the world frame are conserved while the legs move."""
    left = SinusoidalLeg(Sinusoid(0.2, 0.3, 1.0, 0.4), Sinusoid(0.3, 0.05, 0.7), down=False)
    right = SinusoidalLeg(Sinusoid(-0.1, 0.2, 0.9), Sinusoid(0.33, 0.04, 1.0, 1.0), down=False)
    gait = Gait("floating", left, right)
    res = simulate(ROBOT, gait, cycles=2, formulation=form, initial_velocity=(0.1, -0.2, 0.5))
    # body momenta along the body axes -> world linear momentum, and angular about origin
    th = res.q[:, 2]
    px, py, pth = res.momenta.T
    Px = np.cos(th) * px - np.sin(th) * py
    Py = np.sin(th) * px + np.cos(th) * py
    L0 = pth + res.q[:, 0] * Py - res.q[:, 1] * Px
    for arr in (Px, Py, L0):
        assert np.abs(arr - arr[0]).max() < 1e-9


def test_incompatible_shape_velocity_at_a_singular_configuration_is_an_error():
    left = SinusoidalLeg(Sinusoid(0.0, 0.3), Sinusoid(0.345, 0.075))  # d1dot != 0 at t = 0
    right = SinusoidalLeg(Sinusoid(0.0, -0.3), Sinusoid(0.345, 0.075))
    with pytest.raises(SingularConfigurationError, match=r"t = 0 s.*d1dot"):
        simulate(ROBOT, Gait("bad", left, right), cycles=1)


def test_initial_velocity_that_breaks_a_constraint_is_refused():
    from rollerblader import ParameterError

    with pytest.raises(ParameterError, match="initial_velocity.*slide"):
        simulate(ROBOT, frozen(0.4, 0.3, -0.4, 0.3), initial_velocity=(0.0, 1.0, 0.0))


def test_held_singular_configuration_is_an_error():
    with pytest.raises(SingularConfigurationError, match="whole interval"):
        simulate(ROBOT, frozen(0.0, 0.3, 0.0, 0.3))
