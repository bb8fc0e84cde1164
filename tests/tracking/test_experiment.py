"""Experiment files: writing, and reading the real world's mess."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import RollerbladerError
from rollerblader.tracking import Experiment, read_experiment, write_experiment
from rollerblader.trajectory import Trajectory


def _exp(n: int = 30) -> Experiment:
    t = np.linspace(0, 2.9, n)
    return Experiment(t, 0.1 * t, np.sin(t), 2.0 * t, {"frame_rate": "10", "camera": "test"},
                      {"frame": np.arange(n)})


def test_written_experiment_reads_back_with_its_metadata(tmp_path):
    exp = _exp()
    write_experiment(tmp_path / "e.csv", exp)
    text = (tmp_path / "e.csv").read_text()
    assert text.startswith("# format: rollerblader.experiment\n")
    assert "\nt,x,y,theta,frame\n" in text
    back = read_experiment(tmp_path / "e.csv")
    for name in ("t", "x", "y", "theta"):
        assert np.allclose(getattr(back, name), getattr(exp, name))
    assert back.meta["frame_rate"] == "10" and back.meta["camera"] == "test"
    assert np.array_equal(back.extra["frame"], exp.extra["frame"]) and back.dropped == 0


def test_rows_with_missing_values_are_dropped_and_counted(tmp_path):
    p = tmp_path / "e.csv"
    p.write_text("t,x,y,theta\n0,0,0,0\n0.1,,0,0\n0.2,0.02,nan,0\n0.3,0.03,0,0.1\n"
                 "0.4,0.04,0,NA\n0.5,0.05,0,0.2\n")
    exp = read_experiment(p)
    assert np.allclose(exp.t, [0, 0.3, 0.5]) and exp.dropped == 3
    assert "3 row(s) with missing values" in exp.meta["read_notes"]
    assert exp.gaps(factor=1.1) == [(0.0, 0.3)]


def test_theta_wrapped_at_pi_is_unwrapped(tmp_path):
    t = np.arange(0, 3, 0.1)
    theta = 2.5 * t                                   # goes past pi twice
    wrapped = np.angle(np.exp(1j * theta))
    p = tmp_path / "e.csv"
    p.write_text("t,x,y,theta\n" + "".join(f"{a},0,0,{b}\n" for a, b in zip(t, wrapped, strict=True)))
    exp = read_experiment(p)
    assert np.allclose(exp.theta, theta, atol=1e-12)


def test_units_in_the_header_or_metadata_and_uneven_timing(tmp_path):
    p = tmp_path / "e.csv"
    p.write_text("# length_unit: mm\n"
                 "time [s]; x; y; heading [deg]\n"
                 "0.00; 0; 0; 0\n0.09; 10; 5; 90\n0.21; 20; 5; 180\n0.30; 30; 0; 190\n")
    exp = read_experiment(p)
    assert np.allclose(exp.t, [0, 0.09, 0.21, 0.30])
    assert np.allclose(exp.x, [0, 0.01, 0.02, 0.03])
    assert np.allclose(exp.theta, np.radians([0, 90, 180, 190]))
    # the caller may say what the file does not
    q = tmp_path / "f.csv"
    q.write_text("t\tx\ty\ttheta\n0\t1\t2\t30\n1\t1\t2\t60\n")
    exp = read_experiment(q, angle_unit="deg", length_unit="cm")
    assert np.allclose(exp.theta, np.radians([30, 60])) and np.allclose(exp.x, 0.01)


def test_side_file_metadata_is_read(tmp_path):
    p = tmp_path / "run.csv"
    p.write_text("# frame_rate: 10\nt,x,y,theta\n0,0,0,0\n1,1,0,0\n")
    (tmp_path / "run.meta.json").write_text('{"frame_rate": 9, "marker_side": 0.08}')
    exp = read_experiment(p)
    assert exp.meta["frame_rate"] == "10"          # the file's own header wins
    assert exp.meta["marker_side"] == "0.08"


def test_truncated_last_line_and_repeated_rows_are_left_out(tmp_path):
    p = tmp_path / "e.csv"
    p.write_text("t,x,y,theta\n0,0,0,0\n0.1,1,0,0\n0.1,1,0,0\n0.2,2,0,0\n0.3,3")
    exp = read_experiment(p)
    assert np.allclose(exp.t, [0, 0.1, 0.2]) and exp.dropped == 2


@pytest.mark.parametrize("text, message", [
    ("", "no header"),
    ("t,x,y\n0,0,0\n1,1,1\n", "no column 'theta'"),
    ("t,x,y,theta\n0,0,0,0\n0.1,abc,0,0\n", r"line 3, column 'x': 'abc' is not a number"),
    ("t,x,y,theta\n0,0,0,0\n0.2,1,0,0\n0.1,2,0,0\n", "line 4: time"),
    ("t,x,y,theta\n0,0,0,0\n", "at least 2"),
    ("t,x,y,theta\n0,0,0,0,5\n0.1,0,0,0\n", "line 2 has 5 values"),
    ("0,0,0,0\n0.1,0,0,0\n", "is numbers, not a header"),
    ("# angle_unit: gradians\nt,x,y,theta\n0,0,0,0\n1,0,0,0\n", "angle_unit"),
])
def test_unusable_files_give_one_line_errors_naming_the_problem(tmp_path, text, message):
    p = tmp_path / "e.csv"
    p.write_text(text)
    with pytest.raises(RollerbladerError, match=message):
        read_experiment(p)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(RollerbladerError, match="no such file"):
        read_experiment(tmp_path / "nope.csv")


def test_simulation_trajectory_csv_reads_as_an_experiment(tmp_path):
    n = 11
    t = np.linspace(0, 1, n)
    q = np.column_stack([t, 0 * t, 4 * t, 0.1 + 0 * t, 0.3 + 0 * t, -0.1 + 0 * t,
                         0.3 + 0 * t])
    Trajectory(t, q, np.gradient(q, t, axis=0), np.ones((n, 2), bool)).to_csv(
        tmp_path / "sim.csv", meta={"period": "1.0"})
    exp = read_experiment(tmp_path / "sim.csv")
    assert np.allclose(exp.theta, 4 * t) and exp.meta["period"] == "1.0"
    assert np.allclose(exp.extra["gamma1"], 0.1)


def test_interpolation_does_not_bridge_long_gaps():
    exp = Experiment([0.0, 0.1, 0.2, 1.2, 1.3], [0, 1, 2, 12, 13], [0] * 5, [0] * 5)
    p = exp.at([0.05, 0.7, 1.25, 2.0], max_gap=0.5)
    assert p[0, 0] == pytest.approx(0.5) and p[2, 0] == pytest.approx(12.5)
    assert np.isnan(p[1]).all() and np.isnan(p[3]).all()


def test_rigid_motion_of_an_experiment():
    exp = _exp()
    moved = exp.transformed(1.0, -2.0, math.pi / 2)
    assert np.allclose(moved.x, 1.0 - exp.y) and np.allclose(moved.y, -2.0 + exp.x)
    assert np.allclose(moved.theta, exp.theta + math.pi / 2)


def test_writing_into_a_missing_directory_fails_cleanly(tmp_path):
    with pytest.raises(RollerbladerError, match="does not exist"):
        write_experiment(tmp_path / "nope" / "e.csv", _exp())
    assert list(tmp_path.iterdir()) == []


def test_a_simulations_repeated_event_time_keeps_the_state_after_the_event(tmp_path):
    p = tmp_path / "sim.csv"
    p.write_text("t,x,y,theta,xdot\n0,0,0,0,0\n0.5,0.1,0,0,0.3\n0.5,0.1,0,0,0.1\n"
                 "1,0.2,0,0,0.1\n")
    exp = read_experiment(p)
    assert np.allclose(exp.t, [0, 0.5, 1]) and np.allclose(exp.extra["xdot"], [0, 0.1, 0.1])
    assert exp.dropped == 0 and "events" in exp.meta["read_notes"]
    p.write_text("t,x,y,theta\n0,0,0,0\n0.5,0.1,0,0\n0.5,0.2,0,0\n1,0.3,0,0\n")
    with pytest.raises(RollerbladerError, match="pose differs"):
        read_experiment(p)
    t = np.array([0.0, 0.5, 0.5, 1.0])
    q = np.zeros((4, 7))
    q[:, 0] = [0, 0.1, 0.1, 0.2]
    traj = Trajectory(t, q, np.zeros((4, 7)), np.ones((4, 2), bool))
    assert np.allclose(Experiment.from_trajectory(traj).t, [0, 0.5, 1])


def test_an_unwrapped_file_keeps_a_real_turn_of_more_than_pi_across_a_gap(tmp_path):
    p = tmp_path / "e.csv"
    p.write_text("# theta: unwrapped\nt,x,y,theta\n0,0,0,0\n0.1,0,0,0.2\n2.0,0,0,3.9\n")
    assert np.allclose(read_experiment(p).theta, [0, 0.2, 3.9])
