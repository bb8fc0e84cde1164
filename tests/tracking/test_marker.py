"""The per-frame marker detector: centre, edge angle, and the frames it must refuse."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("cv2")

from tracking_support import camera  # noqa: E402

from rollerblader import ParameterError  # noqa: E402
from rollerblader.tracking import (  # noqa: E402
    CameraEffects,
    ColourRange,
    MarkerDetector,
    Renderer,
    RenderOptions,
)
from rollerblader.tracking.marker import wrap_quarter  # noqa: E402

CLEAN = CameraEffects(noise=0.0, blur=0.0, lighting=0.0)


def _q(x, y, th):
    return np.array([x, y, th, 0.2, 0.33, -0.2, 0.33])


def test_marker_centre_and_angle_are_sub_pixel_in_clean_frames():
    cal = camera()
    ren, det = Renderer(cal, RenderOptions(effects=CLEAN)), MarkerDetector(cal)
    rng = np.random.default_rng(4)
    pos, ang = [], []
    for _ in range(25):
        q = _q(rng.uniform(-0.3, 1.0), rng.uniform(-0.4, 0.5), rng.uniform(-math.pi, math.pi))
        d = det.detect(ren.draw(q)[0])
        assert d.ok, d.reason
        pos.append(math.hypot(d.fit.x - q[0], d.fit.y - q[1]))
        ang.append(float(wrap_quarter(d.fit.angle - q[2])))
    ppm = cal.pixels_per_metre((0.35, 0.1))
    assert max(pos) * ppm < 0.1                      # a tenth of a pixel
    assert max(abs(a) for a in ang) < math.radians(0.3)


def test_edge_angle_is_the_same_for_headings_90_degrees_apart():
    cal = camera()
    ren, det = Renderer(cal, RenderOptions(effects=CLEAN)), MarkerDetector(cal)
    angles = [det.detect(ren.draw(_q(0.3, 0.0, 0.3 + k * math.pi / 2))[0]).fit.angle
              for k in range(4)]
    assert np.ptp(angles) < math.radians(0.2)
    assert -math.pi / 4 <= angles[0] < math.pi / 4


def test_default_colour_range_finds_the_marker_in_dim_uneven_light():
    cal = camera()
    dim = CameraEffects(noise=6.0, blur=1.0, lighting=0.7, seed=3)
    ren, det = Renderer(cal, RenderOptions(effects=dim)), MarkerDetector(cal)
    found = [det.detect(ren.draw(_q(x, y, 0.5))[0]).ok
             for x in np.linspace(-0.5, 1.1, 5) for y in np.linspace(-0.5, 0.6, 4)]
    assert all(found)


def test_frame_without_marker_is_reported_not_found():
    cal = camera()
    ren, det = Renderer(cal, RenderOptions(effects=CLEAN)), MarkerDetector(cal)
    empty = ren._background.copy()
    d = det.detect(empty)
    assert not d.ok and d.status == "not_found"


def test_two_marker_squares_make_the_frame_ambiguous():
    cal = camera()
    ren, det = Renderer(cal, RenderOptions(effects=CLEAN)), MarkerDetector(cal)
    canvas, _ = ren._clean(_q(0.0, 0.0, 0.2), (True, True), None)
    ren._marker(canvas, _q(0.9, 0.3, -0.4), None)          # a second marker
    d = det.detect(np.clip(canvas, 0, 255).astype(np.uint8))
    assert d.status == "ambiguous", d.reason


def test_an_orange_disc_is_not_taken_for_the_marker():
    cal = camera()
    opts = RenderOptions(effects=CameraEffects(seed=1), distractors=((0.9, 0.4, 0.045),))
    ren, det = Renderer(cal, opts), MarkerDetector(cal)
    d = det.detect(ren.draw(_q(0.0, -0.2, 0.7))[0])
    assert d.ok and math.hypot(d.fit.x, d.fit.y + 0.2) < 0.002
    # with the robot outside the view only the disc is left, and it is refused
    d = det.detect(ren.draw(_q(9.0, 9.0, 0.0))[0])
    assert not d.ok


def test_a_half_hidden_marker_is_reported_occluded():
    cal = camera()
    ren, det = Renderer(cal, RenderOptions(effects=CLEAN)), MarkerDetector(cal)
    q = _q(0.3, 0.1, 0.25)
    cover = np.array([[0.3, 0.0], [0.5, 0.0], [0.5, 0.3], [0.3, 0.3]])   # right half
    img, visible = ren.draw(q, occluder=cover)
    assert 0.3 < visible < 0.7
    d = det.detect(img)
    assert not d.ok and d.status == "occluded", d.reason


def test_marker_at_the_image_edge_is_reported():
    cal = camera()
    ren, det = Renderer(cal, RenderOptions(effects=CLEAN)), MarkerDetector(cal)
    edge = cal.image_to_floor([3.0, 240.0])
    d = det.detect(ren.draw(_q(edge[0], edge[1], 0.0))[0])
    assert not d.ok and d.status in ("at_border", "occluded", "not_found"), d.reason


def test_colour_range_is_validated():
    with pytest.raises(ParameterError, match="hue"):
        ColourRange(hue=(20.0, 20.0))
    with pytest.raises(ParameterError, match="saturation_min"):
        ColourRange(saturation_min=1.5)
    # a range through red wraps around 0 deg
    assert len(ColourRange(hue=(340.0, 20.0)).cv_bounds()) == 2


def test_marker_too_small_for_the_camera_is_refused():
    far = camera(view_width=40.0)
    det = MarkerDetector(far)
    with pytest.raises(ParameterError, match="marker.side"):
        det.detect(np.zeros((480, 640, 3), np.uint8))


def test_default_colour_range_finds_the_marker_on_a_dark_floor():
    cal = camera()
    dark = RenderOptions(effects=CameraEffects(noise=6.0, blur=0.8, lighting=0.6, seed=4),
                         floor=35.0)
    ren, det = Renderer(cal, dark), MarkerDetector(cal)
    for x, y, th in ((0.0, 0.0, 0.3), (0.9, 0.5, -2.0), (-0.4, -0.5, 1.2)):
        d = det.detect(ren.draw(_q(x, y, th))[0])
        assert d.ok, d.reason
        assert math.hypot(d.fit.x - x, d.fit.y - y) < 0.002
