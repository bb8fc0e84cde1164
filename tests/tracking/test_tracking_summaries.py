"""One convention for the tracking results: ``summary()`` is a JSON-ready dict, ``report()``
(and ``str()``) the text for the terminal; the writers are ``to_csv`` / ``lost_to_csv``
(TrackResult) and ``to_json`` / ``to_toml`` with ``from_json`` / ``from_toml``
(Calibration). The track here is built frame by frame, so every expected count is known."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from rollerblader import RollerbladerError
from rollerblader.tracking import (
    Calibration,
    FrameRecord,
    MarkerFit,
    TrackerOptions,
    TrackResult,
    read_experiment,
)

OK = 8
OCCLUDED = (3, 4, 5)             # frames hidden
WRONG_SIZE = {9: 0.12, 11: 0.13}  # frames with a square of another size: its side [m]


def _track(seconds: float = 0.5) -> TrackResult:
    recs = []
    for k in range(OK + len(OCCLUDED) + len(WRONG_SIZE)):
        t = 0.1 * k
        if k in OCCLUDED:
            recs.append(FrameRecord(k, t, "occluded", "test"))
        elif k in WRONG_SIZE:
            recs.append(FrameRecord(k, t, "wrong_size", "", apparent_side=WRONG_SIZE[k]))
        else:
            fit = MarkerFit(0.05 * k, -0.02 * k, 0.0, 0.08, 1.0, 0.1, 1.0, np.zeros((4, 2)))
            recs.append(FrameRecord(k, t, "ok", "", fit, theta=0.01 * k))
    return TrackResult(tuple(recs), Calibration.from_scale(250.0, (320.0, 240.0)),
                       TrackerOptions(), fps=10.0, source="test.mp4", seconds=seconds)


def test_track_summary_counts_every_frame_by_status():
    res = _track()
    s = res.summary()
    assert json.loads(json.dumps(s)) == s
    n = OK + len(OCCLUDED) + len(WRONG_SIZE)
    assert s["frames"] == n and s["tracked"] == OK and s["lost"] == n - OK
    assert s["statuses"] == {"ok": OK, "occluded": len(OCCLUDED), "wrong_size": 2}
    assert s["frames_per_second"] == pytest.approx(n / 0.5)
    assert s["source"] == "test.mp4" and s["marker_side_m"] == 0.08
    assert s["apparent_side_m"] == pytest.approx(0.125)  # median of 0.12 and 0.13 m
    assert s["apparent_side_frames"] == 2
    lines = res.report().splitlines()
    assert str(res) == res.report()
    assert lines[0] == f"{n} frames read, {OK} tracked, {n - OK} left out (26 frames/s)"
    assert lines[1] == "       3  marker partly hidden"
    assert lines[2] == "       2  blob is not the marker's size"
    assert "--marker-side 0.125" in lines[3]


def test_an_untimed_track_has_no_rate():
    res = _track(seconds=0.0)
    assert res.summary()["frames_per_second"] is None
    assert res.report().splitlines()[0] == "13 frames read, 8 tracked, 5 left out"


def test_track_writers_write_the_tracked_and_the_lost_frames(tmp_path):
    res = _track()
    res.to_csv(tmp_path / "run.csv")
    exp = read_experiment(tmp_path / "run.csv")
    ok = [k for k in range(13) if k not in OCCLUDED and k not in WRONG_SIZE]
    assert len(exp) == OK
    assert np.allclose(exp.t, 0.1 * np.array(ok)) and np.allclose(exp.x, 0.05 * np.array(ok))
    assert np.allclose(exp.theta, 0.01 * np.array(ok))
    res.lost_to_csv(tmp_path / "lost.csv")
    with open(tmp_path / "lost.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["frame"]) for r in rows] == sorted([*OCCLUDED, *WRONG_SIZE])
    assert [r["status"] for r in rows] == ["occluded"] * 3 + ["wrong_size"] * 2
    assert rows[0]["reason"] == "marker partly hidden (test)"
    # nothing half-written where the folder is missing
    with pytest.raises(RollerbladerError, match="does not exist"):
        res.lost_to_csv(tmp_path / "no" / "lost.csv")
    assert not (tmp_path / "no").exists()


def test_a_calibration_reader_refuses_the_other_format(tmp_path):
    cal = Calibration.from_scale(250.0, (320.0, 240.0), (640, 480))
    cal.to_toml(tmp_path / "cal.toml")
    with pytest.raises(RollerbladerError, match="not valid JSON") as err:
        Calibration.from_json(tmp_path / "cal.toml")
    assert "\n" not in str(err.value)
    cal.to_json(tmp_path / "cal.json")
    with pytest.raises(RollerbladerError, match="cal.json") as err:
        Calibration.from_toml(tmp_path / "cal.json")
    assert "\n" not in str(err.value)
    assert Calibration.from_toml(tmp_path / "cal.toml").image_size == (640, 480)
