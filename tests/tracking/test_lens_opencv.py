"""The calibration's lens model against OpenCV's own ``cv2.projectPoints`` and
``cv2.undistortPoints`` (issue 8, item 12): a camera is built here from a rotation, a
position and OpenCV's five distortion coefficients, and both must put every floor point on
the same pixel. Swapping the tangential coefficients p1 and p2 in the model moves the
pixels by several px, far beyond the tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from rollerblader.tracking import Calibration  # noqa: E402

K = np.array([[610.0, 0.0, 322.5], [0.0, 604.0, 241.0], [0.0, 0.0, 1.0]])
# strong tangential terms, unequal, so that p1 <-> p2 shows
DIST = np.array([-0.21, 0.06, 0.012, -0.007, -0.01])


def camera(tilt: float = 0.35, yaw: float = 0.4) -> tuple[np.ndarray, np.ndarray]:
    """rvec, tvec of a camera 2 m above the floor, looking down with a tilt."""
    R, _ = cv2.Rodrigues(np.array([math.pi - tilt, 0.0, 0.0]))   # look down, tilted
    Rz, _ = cv2.Rodrigues(np.array([0.0, 0.0, yaw]))
    R = R @ Rz.T
    C = np.array([0.3, -0.6, 2.0])                                # camera centre [m]
    t = -R @ C
    return cv2.Rodrigues(R)[0].ravel(), t


def calibration(rvec: np.ndarray, tvec: np.ndarray) -> Calibration:
    R, _ = cv2.Rodrigues(rvec)
    H = K @ np.column_stack([R[:, 0], R[:, 1], tvec])            # floor z = 0
    return Calibration(H, camera_matrix=K, distortion=DIST, image_size=(640, 480))


def floor_points(cal: Calibration, rvec, tvec) -> np.ndarray:
    """Floor points that OpenCV projects inside the image, on a grid."""
    g = np.array([(x, y) for x in np.linspace(-1.2, 1.6, 15)
                  for y in np.linspace(-1.0, 1.6, 15)])
    uv = project(g, rvec, tvec)
    inside = (uv[:, 0] > 0) & (uv[:, 0] < 639) & (uv[:, 1] > 0) & (uv[:, 1] < 479)
    return g[inside]


def project(xy: np.ndarray, rvec, tvec) -> np.ndarray:
    pts = np.column_stack([xy, np.zeros(len(xy))]).astype(np.float64)
    uv, _ = cv2.projectPoints(pts, rvec, tvec, K, DIST)
    return uv.reshape(-1, 2)


@pytest.mark.parametrize("tilt, yaw", [(0.35, 0.4), (0.0, 0.0), (0.6, -1.2)])
def test_floor_to_image_matches_cv2_project_points(tilt, yaw):
    rvec, tvec = camera(tilt, yaw)
    cal = calibration(rvec, tvec)
    xy = floor_points(cal, rvec, tvec)
    assert len(xy) > 60
    ours, cvs = cal.floor_to_image(xy), project(xy, rvec, tvec)
    # the model's tangential terms matter here: without them pixels move by > 1 px
    assert np.abs(cal.floor_to_image(xy) - Calibration(
        cal.homography, camera_matrix=K, distortion=[*DIST[:2], 0.0, 0.0, DIST[4]]
    ).floor_to_image(xy)).max() > 1.0
    assert np.abs(ours - cvs).max() < 1e-6


def test_image_to_floor_matches_cv2_undistort_points():
    rvec, tvec = camera()
    cal = calibration(rvec, tvec)
    xy = floor_points(cal, rvec, tvec)
    uv = project(xy, rvec, tvec)
    ideal = cv2.undistortPoints(uv.reshape(-1, 1, 2), K, DIST, P=K,
                                criteria=(cv2.TERM_CRITERIA_COUNT, 30, 0.0)).reshape(-1, 2)
    assert np.abs(cal.undistort_pixels(uv) - ideal).max() < 1e-6
    assert np.abs(cal.image_to_floor(uv) - xy).max() < 1e-6     # back to the floor
