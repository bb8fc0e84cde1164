"""One singular scan per plant, used by every caller: it reports the instants where that
plant's two-blade constraints lose rank, and no others, checked against the smallest
singular value of the constraint rows' group part sampled densely along fixed and steered
paths (steer-sideways included, where the fixed blades' scan would mark thousands)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.dynamics import steered as D
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation.plants import singular_instants, steered_path
from rollerblader.studio.engine import run_gait

ROBOT = Robot()
P6 = D.steer_params(ROBOT)
N_DENSE = 20001


def _sigma_min(gait):
    """Smallest singular value of the two constraint rows' group part (theta column per
    metre of b: dimensionless) at N_DENSE instants of one cycle, steering included."""
    path = steered_path(gait)
    t = np.linspace(0.0, gait.period, N_DENSE)
    r = path(t).r
    out = np.empty(N_DENSE)
    for i in range(N_DENSE):
        _, Ab = D.body_terms(r[i], P6)
        A = Ab[:, :3] * np.array([1.0, 1.0, 1.0 / ROBOT.b])
        out[i] = np.linalg.svd(A, compute_uv=False)[-1]
    return t, out


def _steered_gait1():
    g = get_gait("gait1")
    return dataclasses.replace(g, name="gait1-steered", steering=Steering(
        left=BladeSteering(0.2, 0.3, 0.0), right=BladeSteering(-0.1, 0.25, 1.0)))


def _crossing_gait():
    """symmetric with both blades steered by the same small sinusoid: the axle lines
    still coincide where the legs line up (gamma1 = gamma2 = 0, delta1 = delta2 = 0 at
    the same instants), with steering moving them elsewhere."""
    g = get_gait("symmetric")
    s = BladeSteering(0.0, 0.2, 0.0, 2)
    return dataclasses.replace(g, name="symmetric-steered",
                               steering=Steering(left=s, right=s.mirrored()))


GAITS = [get_gait("symmetric"), get_gait("antisymmetric"), get_gait("asymmetric"),
         get_gait("steer-sideways"), _steered_gait1(), _crossing_gait()]


@pytest.mark.parametrize("gait", GAITS, ids=[g.name for g in GAITS])
def test_scan_reports_exactly_where_the_constraints_lose_rank(gait):
    times = singular_instants(ROBOT, gait, 0.0, gait.period)
    t, smin = _sigma_min(gait)
    dt = t[1] - t[0]
    # each reported instant is a rank loss
    for ts in times:
        path = steered_path(gait)
        _, Ab = D.body_terms(path(float(ts)).r, P6)
        A = Ab[:, :3] * np.array([1.0, 1.0, 1.0 / ROBOT.b])
        assert np.linalg.svd(A, compute_uv=False)[-1] < 1e-6, f"{gait.name} at {ts}"
    # and every dense local minimum that comes near zero is reported
    left = np.concatenate([[np.inf], smin[:-1]])
    right = np.concatenate([smin[1:], [np.inf]])
    slope = np.max(np.abs(np.diff(smin))) / dt
    near = np.nonzero((smin <= left) & (smin <= right) & (smin < 2 * slope * dt))[0]
    dense = [t[i] for i in near]
    # a minimum at the period's end is the next cycle's t = 0
    dense = sorted({round(x % gait.period, 9) for x in dense})
    reported = sorted({round(float(x) % gait.period, 9) for x in times})
    assert len(dense) == len(reported), (gait.name, dense, reported)
    for a, b in zip(dense, reported, strict=True):
        assert abs(a - b) <= 2 * dt


def test_studio_marks_the_plants_own_singular_instants():
    """The page's marks come from the same scan as the run: none for steer-sideways
    (the studio once marked 5,121 there), the symmetric gait's own for symmetric."""
    view = run_gait(get_gait("steer-sideways"), cycles=1)
    assert view["singular"] == []
    view = run_gait(get_gait("symmetric"), cycles=1)
    expected = singular_instants(ROBOT, get_gait("symmetric"), 0.0, 1.0)
    assert len(view["singular"]) == len(expected) >= 2
