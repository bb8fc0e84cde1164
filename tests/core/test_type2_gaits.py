"""Physical claims about the Type II (both blades down) reference gaits."""

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.simulation import simulate

ROBOT = Robot()


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in ("symmetric", "antisymmetric", "asymmetric", "symmetric-paper"):
        for form in ("reduced", "full"):
            out[name, form] = simulate(ROBOT, get_gait(name), cycles=5, formulation=form)
    return out


@pytest.mark.parametrize("form", ["reduced", "full"])
def test_symmetric_gait_stays_on_axis_and_moves_forward(runs, form):
    res = runs["symmetric", form]
    assert np.abs(res.q[:, 1]).max() <= 1e-9
    assert np.abs(res.q[:, 2]).max() <= 1e-9
    assert res.q[-1, 0] > 1.0  # forwards (+x), several metres in 5 cycles


@pytest.mark.parametrize("form", ["reduced", "full"])
def test_antisymmetric_gait_turns_in_place(runs, form):
    res = runs["antisymmetric", form]
    assert np.abs(res.q[:, :2]).max() <= 1e-9
    assert abs(res.q[-1, 2]) > 1.0


def test_reduced_and_full_agree_on_asymmetric_over_five_cycles(runs):
    a, b = runs["asymmetric", "reduced"], runs["asymmetric", "full"]
    assert np.abs(a.q[:, :3] - b.q[:, :3]).max() <= 1e-8
    assert np.abs(a.qdot[:, :3] - b.qdot[:, :3]).max() <= 1e-6


@pytest.mark.parametrize("name", ["symmetric", "antisymmetric"])
def test_reduced_and_full_agree_on_symmetric_gaits_away_from_singular_instants(runs, name):
    a, b = runs[name, "reduced"], runs[name, "full"]
    # singular instants at every half cycle (gamma1 = gamma2 = 0)
    away = np.abs(((a.t + 0.25) % 0.5) - 0.25) > 0.02
    assert np.abs(a.q[away, :3] - b.q[away, :3]).max() <= 1e-8
    assert np.abs(a.qdot[away, :3] - b.qdot[away, :3]).max() <= 1e-6


@pytest.mark.parametrize("name", ["symmetric", "antisymmetric"])
def test_passing_singular_instants_gives_bounded_smooth_velocities(runs, name):
    res = runs[name, "reduced"]
    assert np.all(np.isfinite(res.qdot))
    xi = res.body_velocity
    # no spike: the sampled velocity changes by a bounded amount per sample
    jumps = np.abs(np.diff(xi, axis=0)).max(axis=0)
    typical = np.abs(xi).max(axis=0) + 1e-12
    assert np.all(jumps <= 0.1 * typical + 1e-9)


def test_symmetric_gait_starts_impulsively_at_the_limit_velocity(runs):
    res = runs["symmetric", "reduced"]
    start = res.start
    assert start.singular and start.kind == "start"
    assert start.energy_before == 0.0 and start.energy_after > 0.0
    # the t -> 0+ limit: with xi_y = xi_theta = 0 the blade constraint gives
    # xi_x = d1dot / sin(gamma1) -> d1ddot(0) / gamma1dot(0) (L'Hopital)
    s = get_gait("symmetric").shape(0.0)
    assert abs(res.body_velocity[0, 0] - s.rddot[1] / s.rdot[0]) < 1e-7
    assert abs(res.energy[0] - start.energy_after) < 1e-12


def test_paper_signs_move_the_robot_backwards_by_the_same_distance(runs):
    fwd = runs["symmetric", "reduced"].q[-1, 0]
    back = runs["symmetric-paper", "reduced"].q[-1, 0]
    assert fwd > 0 and back < 0
    assert abs(fwd + back) <= 1e-9


def test_scaling_all_masses_leaves_the_trajectory_unchanged():
    gait = get_gait("asymmetric")
    a = simulate(ROBOT, gait, cycles=2)
    b = simulate(ROBOT.scaled(7.3), gait, cycles=2)
    assert np.abs(a.q - b.q).max() <= 1e-9
    assert abs(b.energy[-1] / a.energy[-1] - 7.3) < 1e-8


def test_asymmetric_path_depends_on_the_masses():
    gait = get_gait("asymmetric")
    a = simulate(ROBOT, gait, cycles=1)
    b = simulate(Robot(m=1.0), gait, cycles=1)
    assert np.abs(a.q[-1, :3] - b.q[-1, :3]).max() > 1e-3


def test_constraints_hold_along_the_run(runs):
    for res in runs.values():
        assert res.residual.max() <= 1e-9


def test_samples_are_on_the_requested_grid():
    res = simulate(ROBOT, get_gait("asymmetric"), cycles=1.005, rate=50)
    assert res.t[0] == 0.0 and abs(res.t[-1] - 1.005) < 1e-15
    assert np.allclose(res.t[:-1], np.arange(len(res.t) - 1) / 50)
