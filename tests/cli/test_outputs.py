"""A command's outputs are checked before any work, written all or none, never two on one
path, never over an input, with the extension the writer makes; '-' is standard output."""

import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import files

from rollerblader import ParameterError, Trajectory
from rollerblader._io import Outputs


def one_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("argv, says", [
    (["--out", "good.csv", "--plot", "/sys/bad.png"],
     "--plot: got '/sys/bad.png', expected a path outside /sys"),
    (["--out", "/proc/x.csv"], "--out: got '/proc/x.csv', expected a path outside /proc"),
    (["--out", "good.csv", "--json", "sub.json"], "--json: got 'sub.json', expected a file "
                                                  "name, not an existing folder"),
    (["--out", "nodir/x.csv"], "--out: got 'nodir/x.csv', expected a path in an existing "
                               "folder ('nodir' does not exist)"),
    (["--plot", "same.png", "--gait-plot", "same.png"],
     "--gait-plot: got 'same.png', expected a path different from --plot 'same.png'"),
    (["--plot", "same.png", "--gait-plot", "./sub/../same.png"],
     "expected a path different from --plot 'same.png'"),
    (["--json", "x.csv"], "--json: got 'x.csv', expected a file name ending in .json"),
    (["--out", "x.txt"], "--out: got 'x.txt', expected a file name ending in .csv"),
    (["--plot", "x.jpg"], "--plot: got 'x.jpg', expected a file name ending in .png, .svg, "
                          ".pdf"),
    (["--animate", "x.avi"], "--animate: got 'x.avi', expected a file name ending in .gif, "
                             ".mp4"),
    (["--out", "-", "--json", "-"], "--json: got '-', expected a file name (--out already "
                                    "writes to standard output)"),
    (["--plot", "-"], "--plot: got '-', expected a file name (standard output, '-', is not "
                      "possible for this output)"),
    (["--out", "/dev/null"], "--out: got '/dev/null', expected a file name ending in .csv"),
])
def test_bad_outputs_are_refused_before_the_run_and_nothing_is_written(cli, tmp_path, argv,
                                                                      says):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub.json").mkdir()
    code, out, err = cli("simulate", "symmetric", "--cycles", "1000", *argv)
    assert code == 2 and says in one_line(err), err
    assert files(tmp_path) == [] and out == ""  # the 1000 cycles did not run


def test_a_device_is_not_an_output_file(tmp_path):
    with pytest.raises(ParameterError, match=r"--out: got '/dev/null', expected a regular "
                                             r"file, not a device or pipe"):
        Outputs().add("--out", "/dev/null")


def test_an_output_never_overwrites_an_input(cli, tmp_path):
    (tmp_path / "g.toml").write_text("")
    code, _, err = cli("compare", "a.csv", "b.csv", "--aligned", "a.csv")
    assert code == 2 and "--aligned: got 'a.csv', expected a path different from the input " \
        "'a.csv'" in one_line(err)


def test_render_refuses_a_container_it_does_not_write_and_names_those_it_does(cli, tmp_path):
    code, _, err = cli("render", "demo:circle", "--out", "v.gif")
    line = one_line(err)
    assert code == 2 and "--out: got 'v.gif', expected a video file name ending in " in line
    for ext in (".mp4", ".mov", ".mkv", ".avi"):
        assert ext in line
    assert files(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder "
                    "(the read-only /sys case above covers the same check)")
def test_an_unwritable_folder_is_refused_before_the_run(cli, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        code, _, err = cli("simulate", "symmetric", "--cycles", "1000", "--out", "ro/x.csv")
    finally:
        ro.chmod(0o755)
    assert code == 2 and "--out: got 'ro/x.csv', expected a path in a folder that can be " \
        "written to (Permission denied)" in one_line(err)
    assert list(ro.iterdir()) == []


def test_a_failure_after_the_checks_leaves_no_output_and_no_temporary_file(cli, tmp_path):
    (tmp_path / "bad.toml").write_text("M = -1\n")
    code, _, err = cli("simulate", "symmetric", "--robot", "bad.toml", "--out", "good.csv",
                       "--plot", "good.png")
    assert code == 2 and "robot.M: got -1" in one_line(err)
    assert files(tmp_path) == ["bad.toml"]


def test_ctrl_c_inside_the_work_leaves_none_of_the_outputs(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with Outputs() as outs:
            a = outs.add("--out", tmp_path / "a.csv", (".csv",))
            b = outs.add("--plot", tmp_path / "b.png", (".png",))
            a.write_text("t,x\n")
            b.write_bytes(b"png")
            raise KeyboardInterrupt
    assert files(tmp_path) == []


def test_all_outputs_appear_together_at_the_end(tmp_path):
    with Outputs() as outs:
        a = outs.add("--out", tmp_path / "a.csv", (".csv",))
        a.write_text("t,x\n0,1\n")
        assert not (tmp_path / "a.csv").exists()  # not yet: only the temporary file
    assert (tmp_path / "a.csv").read_text() == "t,x\n0,1\n" and files(tmp_path) == ["a.csv"]


def test_the_csv_to_standard_output_is_a_trajectory_and_the_summary_goes_to_stderr(
        cli, tmp_path):
    code, out, err = cli("simulate", "symmetric", "--cycles", "0.5", "--rate", "20",
                         "--out", "-")
    assert code == 0, err
    assert out.startswith("t,x,y,theta,"), out[:200]
    assert "final pose" in err and "wrote csv" in err and "standard output" in err
    (tmp_path / "copy.csv").write_text(out)
    traj = Trajectory.from_csv(tmp_path / "copy.csv")
    assert traj.t[0] == 0.0 and traj.t[-1] == pytest.approx(0.5)
    assert len(traj) == 11  # 0, 0.05, ..., 0.5 s at 20 Hz
    assert files(tmp_path) == ["copy.csv"]  # no temporary file left anywhere here


def test_json_to_standard_output_is_json(cli):
    import json

    code, out, err = cli("simulate", "symmetric", "--cycles", "0.25", "--json", "-",
                         "--quiet")
    assert code == 0, err
    assert isinstance(json.load(io.StringIO(out)), dict)


def test_readme_main_command_writes_a_png(tmp_path):
    """The README's main command, in a subprocess, as a user types it."""
    exe = Path(sys.executable).with_name("rollerblader")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "rollerblader.cli.main"]
    proc = subprocess.run(cmd + ["simulate", "symmetric", "--cycles", "3", "--plot",
                                 "symmetric.png"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stderr
    png = tmp_path / "symmetric.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert "wrote plot" in proc.stdout and files(tmp_path) == ["symmetric.png"]


def test_a_direct_output_is_checked_like_the_others_and_never_renamed_over(tmp_path):
    """The world's camera calibration is written by the command itself while it runs: the
    set checks it, and neither its end nor a failure touches the file."""
    with pytest.raises(ParameterError, match=r"--cal: got '.*c.txt', expected a file name "
                                             r"ending in \.json"):
        Outputs().add("--cal", tmp_path / "c.txt", (".json",), direct=True)
    with pytest.raises(ParameterError, match="standard output"):
        Outputs().add("--cal", "-", (".json",), stdout=True, direct=True)
    for fail in (False, True):
        with pytest.raises(KeyboardInterrupt) if fail else contextlib.nullcontext():
            with Outputs() as outs:
                real = outs.add("--cal", tmp_path / "c.json", (".json",), direct=True)
                assert real == tmp_path / "c.json"  # no temporary file beside it:
                assert files(tmp_path) == ([] if not fail else ["c.json"])
                real.write_text('{"kind": "scale"}\n')
                if fail:
                    raise KeyboardInterrupt
        assert files(tmp_path) == ["c.json"]
        assert (tmp_path / "c.json").read_text() == '{"kind": "scale"}\n'
