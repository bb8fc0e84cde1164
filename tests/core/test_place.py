"""trajectory.place: a run from the origin moved rigidly to a pose and a start time."""

import math

import numpy as np

from rollerblader.trajectory import Trajectory, place


def _run_from_origin(n: int = 9) -> Trajectory:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, n)
    q = rng.normal(size=(n, 7))
    q[0, :3] = 0.0
    qd = rng.normal(size=(n, 7))
    contacts = rng.random((n, 2)) < 0.5
    return Trajectory(t, q, qd, contacts, {"energy": rng.random(n)})


def test_place_moves_the_start_to_the_pose_and_keeps_the_motion_relative_to_the_robot():
    traj = _run_from_origin()
    pose = np.array([1.5, -0.7, 2.2])
    out = place(traj, pose, 4.0)
    np.testing.assert_allclose(out.q[0, :3], pose, atol=1e-15)
    np.testing.assert_allclose(out.t, traj.t + 4.0)
    # rigid: distances between the samples of O, the shape and the body velocity are kept
    d0 = np.linalg.norm(traj.q[:, None, :2] - traj.q[None, :, :2], axis=-1)
    d1 = np.linalg.norm(out.q[:, None, :2] - out.q[None, :, :2], axis=-1)
    np.testing.assert_allclose(d1, d0, atol=1e-12)
    np.testing.assert_allclose(out.q[:, 3:], traj.q[:, 3:])
    np.testing.assert_allclose(out.body_velocity, traj.body_velocity, atol=1e-12)
    # a point one metre ahead along the start heading lands one metre along the pose's
    ahead = place(Trajectory(np.array([0.0, 1.0]), np.array([[0.0] * 7, [1.0] + [0.0] * 6]),
                             np.zeros((2, 7)), np.ones((2, 2), bool)), pose, 0.0)
    np.testing.assert_allclose(ahead.q[1, :2], pose[:2] + [math.cos(2.2), math.sin(2.2)],
                               atol=1e-15)
    assert np.array_equal(out.contacts, traj.contacts)


def test_place_leaves_its_input_alone():
    traj = _run_from_origin()
    before = traj.q.copy(), traj.qdot.copy(), traj.t.copy()
    place(traj, (0.3, 0.2, -1.0), 2.0)
    for a, b in zip(before, (traj.q, traj.qdot, traj.t), strict=True):
        assert np.array_equal(a, b)
