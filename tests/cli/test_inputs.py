"""Files that are not what they should be (binary, a folder, random bytes, random TOML)
are refused with one line that names the file and what was expected, exit status 2, and
leave no output file."""

import math
import tomllib

import pytest
from cli_helpers import PNG, files
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rollerblader import Robot, RollerbladerError, Trajectory, load_gait
from rollerblader._io import dumps_toml
from rollerblader.hardware.calibration import Calibration as ServoCalibration
from rollerblader.hardware.legs import read_leg_file
from rollerblader.tracking.calibration import Calibration as CameraCalibration
from rollerblader.tracking.experiment import read_experiment


def one_error_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


# -- binary files, through the commands a user runs --------------------------------------
@pytest.mark.parametrize("argv, name, expected", [
    (["simulate", "symmetric", "--robot", "bad.toml", "--out", "o.csv"], "robot file",
     "TOML"),
    (["simulate", "bad.toml", "--out", "o.csv"], "gait file", "TOML"),
    (["render", "bad.csv", "--out", "o.mp4"], "trajectory file", "CSV"),
    (["servo", "check", "gait1", "--calibration", "bad.toml", "--plot", "o.png"],
     "calibration file", "TOML"),
    (["servo", "check", "gait1", "--leg", "bad.toml", "--plot", "o.png"], "leg file",
     "TOML"),
])
def test_a_binary_file_is_one_line_naming_it_and_exit_2(cli, tmp_path, argv, name,
                                                         expected):
    bad = next(a for a in argv if a.startswith("bad."))
    (tmp_path / bad).write_bytes(PNG)
    code, out, err = cli(*argv)
    line = one_error_line(err)
    assert code == 2
    assert f"{name} '{bad}'" in line and "not a text file" in line, line
    assert "PNG image" in line and f"expected {expected}" in line, line
    assert files(tmp_path) == [bad]  # no output, no temporary file


@pytest.mark.parametrize("argv, name", [
    (["simulate", "symmetric", "--robot", "."], "robot file '.'"),
    (["simulate", "symmetric", "--robot", "/tmp"], "robot file '/tmp'"),
    (["render", ".", "--out", "o.mp4"], "trajectory file '.'"),
])
def test_a_folder_given_for_an_input_file_is_called_a_folder(cli, argv, name):
    code, _, err = cli(*argv)
    line = one_error_line(err)
    assert code == 2 and name in line and "is a folder" in line, line
    assert "no such file" not in line


def test_a_missing_file_is_called_missing(cli):
    code, _, err = cli("simulate", "symmetric", "--robot", "nope.toml")
    assert code == 2 and "robot file 'nope.toml': no such file" in one_error_line(err)


# -- fuzz: random bytes and random TOML to every file reader ------------------------------
READERS = {
    "robot": Robot.from_toml,
    "gait": load_gait,
    "servo calibration": ServoCalibration.from_toml,
    "leg": read_leg_file,
    "camera calibration (TOML)": CameraCalibration.from_toml,
}
TEXT_READERS = {  # readers of other formats, for random bytes: (reader, file suffix)
    "camera calibration (JSON)": (CameraCalibration.from_json, ".json"),
    "experiment": (read_experiment, ".csv"),
    "trajectory": (Trajectory.from_csv, ".csv"),
}


def _call(reader, path):
    """The reader's answer: a value, or a RollerbladerError (any other exception fails)."""
    try:
        reader(path)
    except RollerbladerError as exc:
        message = str(exc)
        assert "\n" not in message and message, message
        assert "np.float64(" not in message and "np.int64(" not in message, message


keys = st.one_of(st.sampled_from(["M", "Ic", "Ip", "m", "b", "robot", "left", "right",
                                  "period", "name", "gamma", "d", "type", "phases",
                                  "servo", "homography", "format", "version", "offset",
                                  "amplitude", "kind", "duration", "channel", "L1"]),
                 st.from_regex(r"[A-Za-z_][A-Za-z0-9_-]{0,8}", fullmatch=True))
scalars = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                    st.booleans(), st.text(max_size=8), st.sampled_from(["stroke", "PUSH",
                                                                         "sinusoidal"]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(keys, inner, max_size=4)), max_leaves=12)
tables = st.dictionaries(keys, values, max_size=6)

# About 100 examples per kind of input, spread over the readers (each reader's cheap
# checks run in well under a millisecond; Hypothesis keeps the failures it finds).
FUZZ = settings(max_examples=30, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


@pytest.mark.parametrize("reader", list(READERS), ids=list(READERS))
@FUZZ
@given(data=st.binary(max_size=200))
def test_random_bytes_never_raise_anything_but_a_one_line_error(tmp_path, reader, data):
    p = tmp_path / "fuzz.toml"
    p.write_bytes(data)
    _call(READERS[reader], p)


@pytest.mark.parametrize("reader", list(TEXT_READERS), ids=list(TEXT_READERS))
@FUZZ
@given(data=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode)))
def test_random_bytes_to_csv_and_json_readers_give_one_line_errors(tmp_path, reader, data):
    read, suffix = TEXT_READERS[reader]
    p = tmp_path / f"fuzz{suffix}"
    p.write_bytes(data)
    _call(read, p)


@pytest.mark.parametrize("reader", list(READERS), ids=list(READERS))
@FUZZ
@given(table=tables)
def test_random_toml_never_raises_anything_but_a_one_line_error(tmp_path, reader, table):
    p = tmp_path / "fuzz.toml"
    text = dumps_toml(table)
    tomllib.loads(text)  # the generator writes valid TOML: the readers see real tables
    p.write_text(text)
    _call(READERS[reader], p)


@FUZZ
@given(data=st.one_of(st.binary(max_size=300), st.text(
    alphabet=st.sampled_from("t,x,y,theta\n0123456789.-e#nai "), max_size=300)))
def test_random_trajectory_csv_never_raises_anything_but_a_one_line_error(tmp_path, data):
    p = tmp_path / "fuzz.csv"
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    _call(Trajectory.from_csv, p)


@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(table=tables)
def test_a_random_robot_file_runs_or_is_refused_leaving_no_output(cli, tmp_path, table):
    for f in tmp_path.glob("*"):
        f.unlink()
    (tmp_path / "r.toml").write_text(dumps_toml(table))
    code, _, err = cli("simulate", "symmetric", "--robot", "r.toml", "--cycles", "0.01",
                       "--out", "o.csv")
    if code == 2:
        one_error_line(err)
        assert files(tmp_path) == ["r.toml"]
    else:
        assert code == 0 and files(tmp_path) == ["o.csv", "r.toml"]


# -- robot files keep every setting or say why not ----------------------------------------
@pytest.mark.parametrize("text, says", [
    ("M = 4.0\n[robot]\nb = 0.13\n", "M: got 4.0, expected it inside the [robot] table"),
    ("[robot]\nb = 0.13\n[extra]\nx = 1\n", "extra: got a table (keys x), expected only "
                                           "the [robot] table"),
    ("[robot]\nb = 0.13\n[robott]\nM = 1\n", "robott: got a table"),
    ("foo = 1\n", "foo: got 1, expected one of the parameters M, Ic, Ip, m, b"),
    ("[robot]\nmass = 3\n", "robot.mass: got 3, expected one of the known fields"),
])
def test_a_robot_file_refuses_what_it_would_otherwise_drop(cli, tmp_path, text, says):
    (tmp_path / "r.toml").write_text(text)
    code, _, err = cli("simulate", "symmetric", "--robot", "r.toml", "--out", "o.csv")
    line = one_error_line(err)
    assert code == 2 and f"robot file 'r.toml': {says}" in line, line
    assert files(tmp_path) == ["r.toml"]


@pytest.mark.parametrize("text", ["M = 4.0\nb = 0.13\n", "[robot]\nM = 4.0\nb = 0.13\n"])
def test_both_forms_of_a_robot_file_read_every_setting(tmp_path, text):
    (tmp_path / "r.toml").write_text(text)
    r = Robot.from_toml(tmp_path / "r.toml")
    assert (r.M, r.b) == (4.0, 0.13) and r.m == Robot().m


# -- messages in the user's words ----------------------------------------------------------
@pytest.mark.parametrize("value, shown", [
    (float("nan"), "got nan,"), (-1.0, "got -1.0,"), (-2.5, "got -2.5,"),
    (float("inf"), "got inf,"),
])
def test_numpy_numbers_are_shown_as_plain_numbers(value, shown):
    import numpy as np

    for v in (value, np.float64(value)):
        with pytest.raises(RollerbladerError) as exc:
            Robot(M=v)
        assert shown in str(exc.value) and "np." not in str(exc.value)
    with pytest.raises(RollerbladerError, match=r"robot\.M: got -1, expected"):
        Robot(M=np.int64(-1))


def test_a_missing_field_says_missing_not_none(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text("[left]\ngamma = 0.3\nd = 0.3\n")
    with pytest.raises(RollerbladerError) as exc:
        load_gait(p)
    msg = str(exc.value)
    assert msg == f"gait file '{p}': gait.right: missing, expected this field to be present"


def test_a_stroke_leg_takes_any_sequence_of_phases():
    from rollerblader.gaits.stroke import Phase, StrokeLeg

    phases = [Phase("PUSH", 0.5), Phase("RETURN", 0.5)]
    as_list = StrokeLeg(0.4, phases)
    assert as_list == StrokeLeg(0.4, tuple(phases)) and as_list.phases == tuple(phases)
    with pytest.raises(RollerbladerError, match=r"left\.phases: got \[\], expected at least "
                                                r"one phase"):
        from rollerblader import Gait
        Gait("g", StrokeLeg(0.4, []), StrokeLeg(-0.4, phases))


def test_phase_durations_that_do_not_add_up_are_listed():
    from rollerblader import Gait
    from rollerblader.gaits.stroke import Phase, StrokeLeg

    with pytest.raises(RollerbladerError) as exc:
        Gait("g", StrokeLeg(0.4, [Phase("PUSH", 0.25), Phase("RETURN", 0.5)]),
             StrokeLeg(-0.4, [Phase("PUSH", 0.5), Phase("RETURN", 0.5)]))
    assert str(exc.value) == ("gait.left.phases: got [0.25, 0.5], expected durations that "
                              "add up to 1 (one cycle), not 0.75")
    assert not math.isclose(0.25 + 0.5, 1.0)


def test_a_calibration_error_names_the_file_and_the_field_apart(cli, tmp_path):
    import json

    from rollerblader.tracking.calibration import Calibration

    cal = Calibration.from_scale(500.0, (320.0, 240.0))
    data = json.loads(json.dumps(cal.to_dict()))
    data["x"] = 1
    (tmp_path / "badcal.json").write_text(json.dumps(data))
    code, _, err = cli("track", "v.mp4", "--calibration", "badcal.json", "--out", "o.csv")
    line = one_error_line(err)
    assert code == 2 and line.startswith("rollerblader track: error: calibration file "
                                         "'badcal.json': calibration.x: got 1, expected")
    assert "badcal.json.x" not in line and files(tmp_path) == ["badcal.json"]


def test_experiment_times_are_plain_numbers_in_messages(cli, tmp_path):
    (tmp_path / "sim.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n")
    (tmp_path / "exp.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,0\n0.5,0,0,0\n")
    code, _, err = cli("compare", "sim.csv", "exp.csv")
    line = one_error_line(err)
    assert code == 2 and "line 4: time 0.5 is not after the time 1.0 of line 3" in line, line
    assert "np." not in line


@pytest.mark.parametrize("argv, name", [
    (["calibrate", "--points", "pts.csv", "--out", "c.json"], "points file 'pts.csv'"),
    (["compare", "pts.csv", "pts.csv"], "experiment file 'pts.csv'"),
])
def test_binary_points_and_experiment_files_are_one_line(cli, tmp_path, argv, name):
    (tmp_path / "pts.csv").write_bytes(PNG)
    code, _, err = cli(*argv)
    line = one_error_line(err)
    assert code == 2 and f"{name}: not a text file (it looks like a PNG image)" in line, line
    assert files(tmp_path) == ["pts.csv"]


def test_render_writes_the_container_its_name_says(cli, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    for name, head in (("v.mov", b"ftypqt  "), ("v.mp4", b"ftypisom"), ("v.mkv", None)):
        code, _, err = cli("render", "demo:circle", "--demo-duration", "0.5", "--out", name,
                           "--no-progress")
        assert code == 0, err
        data = (tmp_path / name).read_bytes()
        if head is not None:
            assert data[4:12] == head, data[:16]
        else:
            assert data[:4] == b"\x1aE\xdf\xa3"  # Matroska (EBML)


def test_the_one_toml_writer_round_trips_a_servo_calibration(tmp_path):
    cal = ServoCalibration.from_toml(None)
    cal.to_toml(tmp_path / "c.toml")
    assert "[servo.left1]" in (tmp_path / "c.toml").read_text()
    assert ServoCalibration.from_toml(tmp_path / "c.toml").servos == cal.servos
