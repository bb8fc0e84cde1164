"""``Trajectory.to_csv`` then ``Trajectory.from_csv`` gives back the values (issue 8, item
12), every column including the extra ones, to the precision the file format promises."""

from __future__ import annotations

import numpy as np

from rollerblader import Robot, get_gait
from rollerblader.simulation import simulate
from rollerblader.trajectory import CSV_HEADER, Trajectory

# The CSV holds 12 significant digits (trajectory.write_csv_rows): a value comes back
# within half a unit of its 12th digit, 5e-12 relative.
REL = 0.5e-11


def close(read: np.ndarray, orig: np.ndarray) -> bool:
    read, orig = np.asarray(read, float), np.asarray(orig, float)
    same_nan = np.array_equal(np.isnan(read), np.isnan(orig))
    ok = np.isnan(orig) | (np.abs(read - orig) <= REL * np.abs(orig))
    return bool(same_nan and ok.all())


def made_up(n: int = 200, seed: int = 3) -> Trajectory:
    """Values of every magnitude and sign (not a simulation), with extra columns."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.integers(-9, 6, size=(n, 1))
    t = np.cumsum(rng.uniform(0.001, 0.2, n))
    q = rng.normal(size=(n, 7)) * scale
    qdot = rng.normal(size=(n, 7)) * scale
    contacts = rng.random((n, 2)) > 0.3
    extra = {"energy": rng.uniform(0, 5, n) * scale[:, 0],
             "p2": np.where(rng.random(n) < 0.2, np.nan, rng.normal(size=n)),
             "residual": np.abs(rng.normal(size=n)) * 1e-15,
             "exact": np.round(rng.uniform(-50, 50, n)) / 8.0}   # binary fractions
    return Trajectory(t, q, qdot, contacts, extra)


def test_every_column_of_a_made_up_trajectory_round_trips(tmp_path):
    orig = made_up()
    path = tmp_path / "traj.csv"
    orig.to_csv(path, meta={"gait": "made-up", "period": "1.0"})
    back = Trajectory.from_csv(path)
    assert back.columns == orig.columns == list(CSV_HEADER) + ["energy", "p2", "residual",
                                                               "exact"]
    assert close(back.t, orig.t)
    assert close(back.q, orig.q) and close(back.qdot, orig.qdot)
    assert np.array_equal(back.contacts, orig.contacts)
    for name in orig.extra:
        assert close(back.extra[name], orig.extra[name]), name
    assert np.array_equal(back.extra["exact"], orig.extra["exact"])   # exact in 12 digits
    # and not better than the format allows by luck: some value did move
    assert np.any(back.q != orig.q)


def test_a_simulation_round_trips_through_its_csv(tmp_path):
    res = simulate(Robot(), get_gait("gait1"), cycles=1)
    orig = res.trajectory
    path = tmp_path / "sim.csv"
    orig.to_csv(path)
    back = Trajectory.from_csv(path)
    assert len(back) == len(orig) and back.columns == orig.columns
    for name in orig.columns:
        a, b = back.column(name), orig.column(name)
        if b.dtype == bool:
            assert np.array_equal(a, b), name
        else:
            assert close(a, b), name
    assert not back.contacts.all() and back.contacts.any()      # gait1 lifts its blades


def test_a_hand_written_csv_with_only_t_x_y_theta_gets_the_documented_fill(tmp_path):
    path = tmp_path / "min.csv"
    path.write_text("# made by hand\nt,x,y,theta,tag\n0,1.5,-2,0.25,7\n0.5,1.75,-2.5,0.5,8\n")
    back = Trajectory.from_csv(path)
    assert back.t.tolist() == [0.0, 0.5]
    assert back.q[:, :3].tolist() == [[1.5, -2.0, 0.25], [1.75, -2.5, 0.5]]
    assert (back.q[:, 3:] == 0).all() and np.isnan(back.qdot).all() and back.contacts.all()
    assert back.extra["tag"].tolist() == [7.0, 8.0]


def test_the_promised_precision_is_what_the_writer_uses(tmp_path):
    # one value that needs all 17 digits: it comes back rounded to 12 digits, no better
    digits = 12
    v = 0.1234567890123456789
    orig = Trajectory(np.array([0.0, 1.0]), np.full((2, 7), v), np.zeros((2, 7)),
                      np.ones((2, 2), bool))
    orig.to_csv(tmp_path / "p.csv")
    back = Trajectory.from_csv(tmp_path / "p.csv")
    assert back.q[0, 0] == float(f"{v:.{digits}g}")
