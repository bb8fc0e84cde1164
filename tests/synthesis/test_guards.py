"""Synthesis accepts a gait only if it does what was asked: the guards of the acceptance.

A two-blade gait that moves the robot by 0.1 m in its first cycle from rest (found once by
``synthesize(Target(0.1, 0, 0, from_rest=1), "type2", choose=False)``, within the
hardware limits) leaves the robot moving at the cycle's end: it reaches a displacement
once but is not periodic. The search's reach step is pinned to the identity here, so that
``synthesize`` has to accept or refuse exactly this candidate: what is tested is its
acceptance, not whether the search could find another gait.
"""

from __future__ import annotations

import numpy as np
import pytest

from rollerblader.model.robot import Robot
from rollerblader.synthesis import Target, family, search, synthesize
from rollerblader.synthesis.limits import Limits
from rollerblader.synthesis.objective import Objective
from rollerblader.synthesis.search import DEFAULT_TOLERANCE, UnreachableTarget

X_ONCE = np.array([0.30847477389275446, 0.0384755201918488, -0.29366021887883365,
                   0.36001767044091015, -0.004399723662929299, -0.012714924442787295,
                   -0.3391851396878841, 0.010351531846249283, 0.026134575938251598,
                   0.36757021050646743, -0.03318503411013726, 0.012297251318390694])


@pytest.fixture(scope="module")
def first_cycle() -> np.ndarray:
    """The displacement of X_ONCE's first cycle from rest (x [m], y [m], theta [rad])."""
    obj = Objective(Robot(), family("type2"), Target(0.1, 0.0, 0.0, from_rest=1), Limits(),
                    "energy")
    e = obj.evaluate([X_ONCE])[0]
    assert e.ok, e.message
    assert abs(e.achieved[0] - 0.1) < 1e-6  # the candidate is what the docstring says
    return e.achieved


@pytest.fixture
def candidate_only(monkeypatch):
    """``synthesize`` judges its start as it is: the reach step returns its input."""
    monkeypatch.setattr(search, "_reach", lambda obj, x, max_nfev=60: np.asarray(x, float))


def _judge(target: Target) -> str:
    """'' if ``synthesize`` accepts X_ONCE for ``target``, else its refusal."""
    try:
        synthesize(target, "type2", start=X_ONCE, choose=False, check=False)
    except UnreachableTarget as exc:
        return str(exc)
    return ""


def test_a_gait_that_reaches_the_target_once_but_does_not_repeat_is_refused(
        first_cycle, candidate_only):
    # the same candidate, the same displacement: accepted as "the first cycle from rest"
    assert _judge(Target(*first_cycle, from_rest=1)) == ""
    # ... and refused as a periodic gait, its one shortfall named
    why = _judge(Target(*first_cycle))
    assert why, "a non-periodic gait was accepted for a periodic target"
    assert "not periodic" in why
    assert "% off" not in why  # refused for its periodicity, not its displacement


@pytest.mark.parametrize("miss, accepted", [(0.9 * DEFAULT_TOLERANCE, True),
                                            (5 * DEFAULT_TOLERANCE, False)])
def test_the_displacement_tolerance_is_held_at_its_boundary(first_cycle, candidate_only,
                                                            miss, accepted):
    # target = achieved / (1 + miss): the relative error of the achieved displacement
    # (size(achieved - target) / size(target)) is exactly ``miss``
    why = _judge(Target(*(first_cycle / (1 + miss)), from_rest=1))
    if accepted:
        assert why == "", f"{miss / DEFAULT_TOLERANCE:g} x the tolerance refused: {why}"
    else:
        assert why, f"{miss / DEFAULT_TOLERANCE:g} x the tolerance accepted"
        assert "0.5 % off" in why


def test_a_tolerance_given_is_the_one_held(first_cycle, candidate_only):
    t = Target(*(first_cycle / (1 + 5 * DEFAULT_TOLERANCE)), from_rest=1)
    synthesize(t, "type2", start=X_ONCE, choose=False, check=False,
               tolerance=10 * DEFAULT_TOLERANCE)  # 5 x inside 10 x: accepted
    with pytest.raises(UnreachableTarget, match="off"):
        synthesize(t, "type2", start=X_ONCE, choose=False, check=False,
                   tolerance=2 * DEFAULT_TOLERANCE)
