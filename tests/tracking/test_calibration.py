"""Calibration: pixels to floor, by homography or scale and origin."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from rollerblader import ParameterError, RollerbladerError
from rollerblader.tracking import Calibration


def _tilted() -> Calibration:
    return Calibration.pinhole((640, 480), view_width=2.0, centre=(0.4, -0.2),
                               tilt=math.radians(25), yaw=math.radians(30))


def test_homography_from_floor_points_recovers_known_floor_points():
    truth = _tilted()
    rng = np.random.default_rng(0)
    fit_pts = np.array([[x, y] for x in (-0.4, 0.4, 1.2) for y in (-0.8, -0.2, 0.4)])
    seen = truth.floor_to_image(fit_pts) + rng.normal(0.0, 0.3, (9, 2))   # 0.3 px clicks
    cal = Calibration.from_points(fit_pts, seen, image_size=(640, 480))
    assert cal.kind == "points" and cal.residual_px < 0.6
    # points that were not used in the fit land within 2 mm of where they are
    check = rng.uniform([-0.3, -0.7], [1.1, 0.3], (50, 2))
    err = np.linalg.norm(cal.image_to_floor(truth.floor_to_image(check)) - check, axis=1)
    assert err.max() < 0.002


def test_four_points_fit_the_homography_exactly():
    truth = _tilted()
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.6]])
    cal = Calibration.from_points(pts, truth.floor_to_image(pts))
    assert np.allclose(cal.homography, truth.homography, rtol=1e-8, atol=1e-8)
    assert cal.residual_px < 1e-6


def test_scale_and_origin_put_floor_y_up_the_image():
    cal = Calibration.from_scale(200.0, (320.0, 240.0))
    # x to the right, y up the image (rows grow downwards)
    assert np.allclose(cal.floor_to_image([1.0, 0.0]), [520.0, 240.0])
    assert np.allclose(cal.floor_to_image([0.0, 1.0]), [320.0, 40.0])
    assert np.allclose(cal.image_to_floor([[320.0, 240.0], [420.0, 340.0]]),
                       [[0.0, 0.0], [0.5, -0.5]])
    assert cal.pixels_per_metre((0.3, 0.2)) == pytest.approx(200.0)


def test_straight_down_pinhole_camera_matches_scale_and_origin():
    cam = Calibration.pinhole((640, 480), view_width=3.2)
    flat = Calibration.from_scale(200.0, (319.5, 239.5))
    pts = np.random.default_rng(1).uniform(-1, 1, (20, 2))
    assert np.allclose(cam.floor_to_image(pts), flat.floor_to_image(pts))


def test_lens_distortion_and_its_inverse_round_trip():
    cal = Calibration.pinhole((640, 480), view_width=2.4,
                              distortion=(-0.2, 0.05, 0.001, -0.002, 0.0))
    uv = np.random.default_rng(2).uniform([0, 0], [640, 480], (200, 2))
    assert np.abs(cal.distort_pixels(cal.undistort_pixels(uv)) - uv).max() < 1e-6
    xy = cal.image_to_floor(uv)
    assert np.abs(cal.floor_to_image(xy) - uv).max() < 1e-6


def test_points_with_a_known_lens_are_undistorted_before_the_fit():
    truth = Calibration.pinhole((640, 480), view_width=2.4, tilt=0.2,
                                distortion=(-0.15, 0.02, 0.0, 0.0, 0.0))
    pts = np.array([[x, y] for x in (-0.9, 0.0, 0.9) for y in (-0.6, 0.0, 0.6)])
    cal = Calibration.from_points(pts, truth.floor_to_image(pts),
                                  camera_matrix=truth.camera_matrix,
                                  distortion=truth.distortion)
    check = np.random.default_rng(3).uniform(-0.9, 0.9, (30, 2))
    assert np.abs(cal.image_to_floor(truth.floor_to_image(check)) - check).max() < 1e-6


@pytest.mark.parametrize("floor, message", [
    ([[0, 0], [1, 0], [2, 0], [3, 0]], "one line"),
    ([[0, 0], [1, 0], [2, 0], [0, 1]], "no three on one line"),
    ([[0, 0], [1, 0], [1, 1]], "at least 4 points"),
    ([[0, 0], [1, 0], [1, 1], [1, 1], [0, 1]], "coincide"),
])
def test_degenerate_point_sets_are_refused_with_a_reason(floor, message):
    image = [[10 * i, 7 * i * i + 3] for i in range(len(floor))]
    with pytest.raises(RollerbladerError, match=message):
        Calibration.from_points(floor, image)


def test_point_counts_must_match():
    with pytest.raises(RollerbladerError, match="one pixel per point"):
        Calibration.from_points([[0, 0], [1, 0], [1, 1], [0, 1]], [[0, 0], [1, 0], [1, 1]])


def test_scale_must_be_positive():
    with pytest.raises(ParameterError, match="px_per_m"):
        Calibration.from_scale(-3.0, (0, 0))


@pytest.mark.parametrize("fmt", ["json", "toml"])
def test_saved_calibration_reads_back_the_same(tmp_path, fmt):
    truth = _tilted()
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.6], [0.5, 0.3]])
    cal = Calibration.from_points(pts, truth.floor_to_image(pts), image_size=(640, 480))
    path = tmp_path / f"cal.{fmt}"
    write, read = getattr(Calibration, f"to_{fmt}"), getattr(Calibration, f"from_{fmt}")
    assert write(cal, path) == path
    back = read(path)
    assert np.allclose(back.homography, cal.homography)
    assert back.image_size == (640, 480) and back.kind == "points"
    assert np.allclose(back.floor_points, pts)
    lens = Calibration.pinhole((640, 480), distortion=(-0.1, 0, 0, 0, 0))
    write(lens, path)
    assert np.allclose(read(path).distortion, lens.distortion)
    # the file is in the format its writer names
    text = path.read_text()
    data = json.loads(text) if fmt == "json" else tomllib.loads(text)
    assert data["format"] == "rollerblader.calibration" and data["kind"] == "camera"


def test_unreadable_calibration_files_give_one_line_errors(tmp_path):
    with pytest.raises(RollerbladerError, match="no such file"):
        Calibration.from_json(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(RollerbladerError, match="not valid JSON"):
        Calibration.from_json(bad)
    bad.write_text(json.dumps({"homography": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                               "colour": "red"}))
    with pytest.raises(ParameterError, match="colour"):
        Calibration.from_json(bad)
    bad.write_text(json.dumps({"homography": [[1, 0], [0, 1]]}))
    with pytest.raises(ParameterError, match="shape"):
        Calibration.from_json(bad)
