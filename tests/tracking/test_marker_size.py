"""A marker of another size than ``--marker-side`` (issue 8, item 7): the detector says
so with the size it appears to have, and ``track`` without the flag measures it."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("cv2")

from tracking_support import POS_MAX, camera  # noqa: E402

from rollerblader.cli.main import main  # noqa: E402
from rollerblader.tracking import (  # noqa: E402
    CameraEffects,
    MarkerDetector,
    MarkerSpec,
    Renderer,
    RenderOptions,
    read_experiment,
)

CLEAN = CameraEffects(noise=0.0, blur=0.0, lighting=0.0)


@pytest.mark.parametrize("drawn, given", [(0.12, 0.08), (0.05, 0.08), (0.08, 0.12)])
def test_a_clean_square_of_another_size_is_reported_with_its_size(drawn, given):
    cal = camera()
    ren = Renderer(cal, RenderOptions(effects=CLEAN, marker=MarkerSpec(side=drawn)))
    det = MarkerDetector(cal, MarkerSpec(side=given))
    q = np.array([0.3, 0.1, 0.4, 0.2, 0.33, -0.2, 0.33])
    d = det.detect(ren.draw(q)[0])
    assert d.status == "wrong_size", d.reason
    assert d.apparent_side == pytest.approx(drawn, rel=0.01)
    assert f"side {100 * drawn:.1f} cm" in d.detail
    fit = det.measure_side(ren.draw(q)[0])
    assert fit.side == pytest.approx(drawn, rel=0.01)
    assert math.hypot(fit.x - q[0], fit.y - q[1]) < 0.002


def test_an_orange_disc_is_still_no_marker_of_any_size():
    import cv2
    cal = camera()
    ren = Renderer(cal, RenderOptions(effects=CLEAN))
    img = ren._background.copy()
    u, v = cal.floor_to_image(np.array([0.3, 0.1]))
    cv2.circle(img, (int(u), int(v)), 25, (0, 128, 255), -1)   # orange in BGR
    d = MarkerDetector(cal).detect(img)
    assert not d.ok and d.apparent_side is None


@pytest.fixture(scope="module")
def video_012(tmp_path_factory):
    """The renderer's synthetic video of a 0.12 m marker, through the command line."""
    tmp = tmp_path_factory.mktemp("marker012")
    video = tmp / "run.mp4"
    assert main(["render", "demo:wander", "--demo-duration", "3", "--out", str(video),
                 "--marker-side", "0.12", "--truth", str(tmp / "truth.csv"),
                 "--no-progress"]) == 0
    return tmp, video, tmp / "run.calibration.json"


def test_tracking_without_the_flag_measures_the_side_and_tracks(video_012, capsys):
    tmp, video, cal = video_012
    capsys.readouterr()
    out = tmp / "measured.csv"
    assert main(["track", str(video), "--calibration", str(cal), "--out", str(out),
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "marker side 12.0 cm, measured in 5 of the first 5 frames" in text
    run, truth = read_experiment(out), read_experiment(tmp / "truth.csv")
    assert float(run.meta["marker_side"]) == pytest.approx(0.12, rel=0.01)
    k = run.extra["frame"].astype(int)
    assert len(run) == len(truth)
    assert np.hypot(run.x - truth.x[k], run.y - truth.y[k]).max() < POS_MAX


@pytest.mark.parametrize("flag", ["0.08", "0.1"])
def test_tracking_with_a_wrong_flag_names_the_size_seen_and_the_flag(video_012, capsys,
                                                                     flag):
    tmp, video, cal = video_012
    capsys.readouterr()
    out = tmp / f"wrong-{flag}.csv"
    code = main(["track", str(video), "--calibration", str(cal), "--out", str(out),
                 "--marker-side", flag, "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    frames = len(read_experiment(tmp / "truth.csv"))          # every frame of the video
    assert f"An orange square 12.0 cm across was found in {frames} frame(s)" in err
    assert f"the marker's side is {100 * float(flag):.1f} cm: give --marker-side 0.120" in err
    assert "not a clean square" not in err
    assert not out.exists()
