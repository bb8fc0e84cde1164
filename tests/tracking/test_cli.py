"""The command line: render -> track -> compare, calibrate, and one-line errors."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

pytest.importorskip("cv2")

from rollerblader.cli.main import main  # noqa: E402
from rollerblader.tracking import Calibration, demo_trajectory, read_experiment  # noqa: E402


def test_render_track_compare_pipeline_recovers_the_placement_and_start(tmp_path, capsys):
    sim = tmp_path / "sim.csv"
    demo_trajectory("wander", duration=4.0).to_csv(sim, meta={"period": "1.0"})
    video = tmp_path / "run.mp4"
    assert main(["render", str(sim), "--out", str(video), "--pre-roll", "0.8",
                 "--place", "0.4,-0.2,35", "--tilt", "10", "--truth",
                 str(tmp_path / "truth.csv"), "--no-progress"]) == 0
    cal = tmp_path / "run.calibration.json"
    assert cal.is_file()
    exp = tmp_path / "run.csv"
    assert main(["track", str(video), "--calibration", str(cal), "--out", str(exp),
                 "--preview", str(tmp_path / "preview.mp4"), "--plot",
                 str(tmp_path / "track.png"), "--lost", str(tmp_path / "lost.csv"),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "frames read" in out and (tmp_path / "preview.mp4").is_file()
    assert (tmp_path / "lost.csv").read_text().startswith("frame,t,status,reason")
    truth = read_experiment(tmp_path / "truth.csv")
    run = read_experiment(exp)
    k = run.extra["frame"].astype(int)
    assert np.hypot(run.x - truth.x[k], run.y - truth.y[k]).max() < 0.015
    report = tmp_path / "cmp.json"
    assert main(["compare", str(sim), str(exp), "--json", str(report), "--plot",
                 str(tmp_path / "cmp.png"), "--aligned", str(tmp_path / "aligned.csv")]) == 0
    d = json.loads(report.read_text())
    assert d["time_offset_s"] == pytest.approx(-0.8, abs=0.02)
    assert d["experiment_start_pose"]["x_m"] == pytest.approx(0.4, abs=0.005)
    assert d["experiment_start_pose"]["y_m"] == pytest.approx(-0.2, abs=0.005)
    assert d["experiment_start_pose"]["theta_rad"] == pytest.approx(math.radians(35), abs=0.01)
    assert d["rms_path_gap_m"] < 0.01
    assert (tmp_path / "cmp.png").stat().st_size > 20_000
    assert "final-pose gap" in capsys.readouterr().out


def test_calibrate_from_points_and_from_scale(tmp_path, capsys):
    truth = Calibration.pinhole((640, 480), view_width=2.0, tilt=0.3, yaw=0.2)
    floor = [(x, y) for x in (-0.6, 0.0, 0.6) for y in (-0.4, 0.4)]
    pix = truth.floor_to_image(np.array(floor))
    pts = tmp_path / "points.csv"
    pts.write_text("# measured with a tape\nx,y,u,v\n" + "".join(
        f"{x},{y},{u:.3f},{v:.3f}\n" for (x, y), (u, v) in zip(floor, pix, strict=True)))
    out = tmp_path / "cal.json"
    assert main(["calibrate", "--points", str(pts), "--out", str(out),
                 "--image-size", "640x480"]) == 0
    cal = Calibration.from_json(out)
    assert np.allclose(cal.floor_to_image(np.array(floor)), pix, atol=0.01)
    assert "6 points" in capsys.readouterr().out
    # the same with --point, and a check image with the grid drawn on it
    frame = tmp_path / "frame.png"
    import cv2
    cv2.imwrite(str(frame), np.full((480, 640, 3), 90, np.uint8))
    args = ["calibrate", "--out", str(tmp_path / "cal2.toml"), "--check-image", str(frame),
            "--overlay", str(tmp_path / "overlay.png")]
    for (x, y), (u, v) in zip(floor, pix, strict=True):
        args += [f"--point={x},{y},{u},{v}"]
    assert main(args) == 0
    assert (tmp_path / "overlay.png").stat().st_size > 1000
    # a .toml name gets TOML (read by from_toml; not JSON)
    assert tomllib.loads((tmp_path / "cal2.toml").read_text())["kind"] == "points"
    assert np.allclose(Calibration.from_toml(tmp_path / "cal2.toml").floor_to_image(
        np.array(floor)), pix, atol=0.01)
    assert main(["calibrate", "--scale", "250", "--origin", "320,240", "--out",
                 str(tmp_path / "flat.json")]) == 0
    assert Calibration.from_json(tmp_path / "flat.json").floor_to_image([0, 1]) == \
        pytest.approx([320, -10])


def test_a_mistyped_calibration_point_is_caught(tmp_path, capsys):
    truth = Calibration.from_scale(200, (320, 240))
    floor = [(x, y) for x in (-1, 0, 1) for y in (-0.5, 0.0, 0.5)]
    args = ["calibrate", "--out", str(tmp_path / "c.json")]
    for i, ((x, y), (u, v)) in enumerate(zip(floor, truth.floor_to_image(np.array(floor)),
                                             strict=True)):
        args += [f"--point={x},{y},{u + (25 if i == 4 else 0)},{v}"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "point 5" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "c.json").exists()


@pytest.mark.parametrize("argv, message", [
    (["track", "missing.mp4", "--scale", "200", "--origin", "0,0", "--out", "x.csv"],
     "no such file"),
    (["track", "VIDEO", "--out", "x.csv"], "--calibration FILE"),
    (["track", "VIDEO", "--scale", "200", "--origin", "0", "--out", "x.csv"], "--origin"),
    (["calibrate", "--out", "c.json", "--point", "0,0,1,1", "--point", "1,0,2,1",
      "--point", "2,0,3,1", "--point", "3,0,4,1"], "one line"),
    (["calibrate", "--out", "c.json"], "exactly one of"),
    (["render", "demo:zigzag", "--out", "x.mp4"], "demo:undulate"),
    (["render", "demo:circle", "--out", "x.gif"], "video file"),
    (["compare", "nope.csv", "nope.csv"], "no such file"),
])
def test_bad_input_is_one_line_on_stderr_and_exit_status_2(tmp_path, monkeypatch, capsys,
                                                           argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "VIDEO").write_bytes(b"")
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
