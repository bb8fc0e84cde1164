"""The reduced equations as objects: consistent with each other and with the simulator."""

import numpy as np
import pytest

from rollerblader import Robot, RollerbladerError, get_gait
from rollerblader.dynamics.connection import ReducedDynamics
from rollerblader.simulation import simulate

ROBOT = Robot()
R = np.array([0.35, 0.3, -0.2, 0.4])


@pytest.mark.parametrize("mode", ["both", "left", "right", "none"])
def test_connection_inverts_the_momentum_definition(mode):
    dyn = ReducedDynamics(ROBOT, mode)
    rng = np.random.default_rng(3)
    rdot, p = rng.normal(size=4), rng.normal(size=dyn.dim)
    xi = dyn.body_velocity(R, rdot, p)
    assert np.allclose(dyn.momenta(R, xi, rdot), p, atol=1e-12)
    # the velocity satisfies the constraints of the blades down
    v = np.concatenate([xi, rdot])
    assert np.allclose(dyn.constraints(R) @ v, 0.0, atol=1e-12)


@pytest.mark.parametrize("mode", ["both", "left", "none"])
def test_momentum_coefficients_reproduce_the_momentum_rate(mode):
    dyn = ReducedDynamics(ROBOT, mode)
    s_rr, s_pr, s_pp = dyn.momentum_coefficients(R)
    rng = np.random.default_rng(4)
    for _ in range(5):
        rdot, p = rng.normal(size=4), rng.normal(size=dyn.dim)
        eq14 = (0.5 * np.einsum("i,jik,k->j", rdot, s_rr, rdot)
                + np.einsum("i,jik,k->j", p, s_pr, rdot)
                + np.einsum("i,jik,k->j", p, s_pp, p))
        assert np.allclose(eq14, dyn.momentum_rate(R, rdot, p), atol=1e-10)


def test_api_velocity_matches_the_simulation():
    res = simulate(ROBOT, get_gait("asymmetric"), cycles=1)
    dyn = ReducedDynamics(ROBOT, "both")
    for k in (13, 57, 88):
        r, rdot = res.q[k, 3:], res.qdot[k, 3:]
        xi = dyn.body_velocity(r, rdot, [res.momenta[k, 0]])
        assert np.allclose(xi, res.body_velocity[k], atol=1e-9)


def test_momentum_rate_matches_the_simulated_momentum():
    res = simulate(ROBOT, get_gait("asymmetric"), cycles=1, rate=1000)
    dyn = ReducedDynamics(ROBOT, "both")
    k = 400
    dp = (res.momenta[k + 1, 0] - res.momenta[k - 1, 0]) / (res.t[k + 1] - res.t[k - 1])
    rate = dyn.momentum_rate(res.q[k, 3:], res.qdot[k, 3:], [res.momenta[k, 0]])[0]
    assert abs(dp - rate) < 1e-5 * max(1.0, abs(rate))


def test_connection_at_a_singular_configuration_is_a_clear_error():
    with pytest.raises(RollerbladerError, match="singular"):
        ReducedDynamics(ROBOT, "both").connection([0.0, 0.3, 0.0, 0.3])
