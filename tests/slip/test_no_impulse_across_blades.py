"""With finite friction no impulse acts across a blade (docs/slip.md): where the ideal
model changes the velocity instantly through a blade's constraint (the impulsive start at
a singular configuration, a jump of the shape rate), the blade slides and the change takes
time; as mu grows the ideal jump comes back."""

from __future__ import annotations

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.simulation import simulate

GAIT = get_gait("symmetric-paper")  # starts at gamma1 = gamma2 = 0, a singular shape


def test_from_rest_at_a_singular_shape_the_robot_accelerates_over_time():
    ideal = simulate(Robot(), GAIT, cycles=1, formulation="full", rate=1000)
    assert ideal.start.energy_after > 4.0  # the ideal model's impulsive start
    res = simulate(Robot(mu=1.0), GAIT, cycles=1, rate=1000)
    start = res.event_log[0]
    # only the legs' own recoil at t = 0+: no jump through the blades
    assert start.energy_after < 0.05 * ideal.start.energy_after
    slips = [e for e in res.event_log if e.kind == "slip" and e.t == 0.0]
    assert len(slips) == 2  # both blades slide from the start, symmetrically
    # the body's speed builds up over a finite time (not all at t = 0)
    speed = np.abs(res.qdot[:, 0])
    assert speed[0] < 0.2 * np.abs(ideal.qdot[1:, 0]).max()
    assert speed[200] > 2 * speed[0]
    # and the run covers far less than the ideal one in its first cycle
    assert abs(res.q[-1, 0]) < 0.5 * abs(ideal.q[-1, 0])
    eb = res.energy_balance
    assert abs(eb["residual"]) <= 1e-8 * eb["scale"]
    # mirror symmetry survives the slide
    np.testing.assert_allclose(res.q[:, 1:3], 0.0, atol=1e-9)


def test_the_ideal_jump_comes_back_as_friction_grows():
    ideal = simulate(Robot(), GAIT, cycles=1, formulation="full")
    gaps = [abs(simulate(Robot(mu=mu), GAIT, cycles=1).q[-1, 0] - ideal.q[-1, 0])
            for mu in (10.0, 1e3, 1e5)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 5e-3


@pytest.mark.parametrize("mu", [0.5, 1e6])
def test_a_start_away_from_singular_shapes_is_unchanged(mu):
    """gait2 starts with its shape at rest: no impulse either way, the same start."""
    exact = simulate(Robot(), get_gait("gait2"), cycles=0.2, formulation="full")
    res = simulate(Robot(mu=mu), get_gait("gait2"), cycles=0.2)
    assert res.event_log[0].energy_after == pytest.approx(exact.start.energy_after,
                                                          abs=1e-12)


# -- the steered slip plant ---------------------------------------------------------------
def test_steering_held_at_zero_with_slip_is_the_fixed_blade_slip_plant():
    import dataclasses

    from rollerblader.gaits.steering import Steering

    g = get_gait("gait2")
    fixed = simulate(Robot(mu=0.5, rolling=0.01), g, cycles=2)
    steered = simulate(Robot(mu=0.5, rolling=0.01),
                       dataclasses.replace(g, steering=Steering()), cycles=2)
    assert type(steered).__name__ == "SteerSlipResult"
    assert steered.summary()["plant"] == "slip" and "steering" in steered.summary()
    np.testing.assert_allclose(steered.q, fixed.q, atol=1e-9)
    assert [e.kind for e in steered.event_log] == [e.kind for e in fixed.event_log]
    assert fixed.summary()["slip_events"] > 0  # the comparison covers slides


def test_steering_with_friction_growing_tends_to_exact_steering():
    g = get_gait("steer-sideways")
    exact = simulate(Robot(), g, cycles=1, formulation="full")
    gaps = [float(np.abs(simulate(Robot(mu=mu), g, cycles=1).q[-1, :3]
                         - exact.q[-1, :3]).max()) for mu in (1.0, 1e3, 1e6)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-3
    slipped = simulate(Robot(mu=0.3), g, cycles=1)
    assert slipped.summary()["slip_events"] > 0
    eb = slipped.energy_balance
    assert abs(eb["residual"]) <= 1e-8 * eb["scale"]
