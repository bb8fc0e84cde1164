"""Calibration points that do not fit: the library names the mistyped point (issue 8,
item 9: the diagnosis lives in ``tracking.calibration``; the CLI only prints it)."""

from __future__ import annotations

import numpy as np
import pytest

from rollerblader.cli.main import main
from rollerblader.tracking import Calibration
from rollerblader.tracking.calibration import diagnose_points

TRUTH = Calibration.pinhole((640, 480), view_width=2.0, tilt=0.3, yaw=0.2)
FLOOR = np.array([(x, y) for x in (-0.6, 0.0, 0.6) for y in (-0.4, 0.0, 0.4)])


def pixels(bad: int | None = None, by=(15.0, -9.0)) -> np.ndarray:
    uv = TRUTH.floor_to_image(FLOOR)
    uv = uv + np.random.default_rng(1).normal(0.0, 0.05, uv.shape)   # clicking noise
    if bad is not None:
        uv[bad] += by
    return uv


def test_points_that_fit_have_nothing_to_say():
    uv = pixels()
    cal = Calibration.from_points(FLOOR, uv)
    assert diagnose_points(cal, FLOOR, uv, 2.0) is None


@pytest.mark.parametrize("bad", [0, 4, 8])
def test_one_mistyped_point_among_nine_is_named(bad):
    uv = pixels(bad)
    cal = Calibration.from_points(FLOOR, uv)
    msg = diagnose_points(cal, FLOOR, uv, 2.0)
    assert msg.startswith(f"point {bad + 1} is off (")
    # without it the others are the truth plus the 0.05 px noise
    loo = float(msg.split("the others fit to ")[1].split()[0])
    assert loo < 0.15
    assert "limit max_error 2 px" in msg


def test_with_five_points_the_wrong_one_cannot_be_named():
    uv = pixels(2)[:5]
    cal = Calibration.from_points(FLOOR[:5], uv)
    msg = diagnose_points(cal, FLOOR[:5], uv, 0.5, limit_name="--max-error")
    assert msg.startswith("the points disagree by up to")
    assert "limit --max-error 0.5 px" in msg


def test_the_calibrate_command_prints_the_librarys_diagnosis(tmp_path, capsys):
    uv = pixels(5)
    pts = tmp_path / "points.csv"
    pts.write_text("x,y,u,v\n" + "".join(f"{x},{y},{u:.3f},{v:.3f}\n"
                                         for (x, y), (u, v) in zip(FLOOR, uv, strict=True)))
    out = tmp_path / "cal.json"
    code = main(["calibrate", "--points", str(pts), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "calibrate: point 6 is off (" in err and "limit --max-error" in err
    assert not out.exists()
