"""With the blades not steered the steerable simulator reproduces the fixed-blade one
(docs/steering.md, What was checked)."""

from dataclasses import replace

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation import simulate
from rollerblader.simulation.steering import SteerResult

TOL = dict(rtol=1e-12, atol=1e-14)


def _gap(a, b):
    return max(float(np.max(np.abs(a.q - b.q))), float(np.max(np.abs(a.qdot - b.qdot))))


@pytest.mark.parametrize("name", ["symmetric", "antisymmetric", "asymmetric", "gait1",
                                  "gait2"])
@pytest.mark.parametrize("formulation", ["reduced", "full"])
def test_zero_steering_reproduces_the_fixed_blade_model(name, formulation):
    gait = get_gait(name)
    base = simulate(Robot(), gait, cycles=1, formulation=formulation, rate=50, **TOL)
    steered = simulate(Robot(), replace(gait, steering=Steering()), cycles=1,
                       formulation=formulation, rate=50, **TOL)
    assert isinstance(steered, SteerResult) and not isinstance(base, SteerResult)
    assert _gap(base, steered) <= 1e-10
    assert [e.kind for e in steered.event_log] == [e.kind for e in base.event_log]
    assert np.all(steered.steering == 0.0)


def test_blade_inertia_without_steering_adds_to_the_legs_inertia():
    # with delta = 0 each blade turns with its leg at theta' + gamma_i', so Ib adds to Ip
    # (a fact of the Lagrangian, checked here through both simulators)
    gait = get_gait("asymmetric")
    a = simulate(Robot(Ib=0.004), gait, cycles=1, rate=50, **TOL)
    b = simulate(Robot(Ip=Robot().Ip + 0.004), gait, cycles=1, rate=50, **TOL)
    c = simulate(Robot(), gait, cycles=1, rate=50, **TOL)
    assert isinstance(a, SteerResult) and not isinstance(b, SteerResult)
    assert _gap(a, b) <= 1e-10
    assert _gap(a, c) > 1e-3  # and it does change the motion


def test_blade_inertia_with_steering_changes_the_motion_smoothly():
    gait = replace(get_gait("asymmetric"),
                   steering=Steering(BladeSteering(0.1, 0.3), BladeSteering(-0.2, 0.25, 1.0)))
    ends = [simulate(Robot(Ib=ib), gait, cycles=1, rate=10, rtol=1e-10, atol=1e-12).q[-1, :3]
            for ib in (0.0, 1e-4, 2e-4)]
    d1, d2 = ends[1] - ends[0], ends[2] - ends[1]
    assert np.linalg.norm(d1) > 1e-6
    assert np.linalg.norm(d2 - d1) < 0.05 * np.linalg.norm(d1)  # linear for small Ib
