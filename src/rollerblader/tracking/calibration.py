"""From image pixels to the floor: a plane homography, with optional lens distortion.

Conventions (see ``docs/tracking.md``)
--------------------------------------
- Image coordinates (u, v) are in pixels, u along the columns (to the right), v along the
  rows (downwards), with the *centre* of the top-left pixel at (0, 0) (OpenCV's convention).
- Floor coordinates (x, y) are in metres, right-handed, seen from above. For a camera looking
  straight down, x points to the right of the image and y *up* the image, so
  ``u = u0 + s x`` and ``v = v0 - s y`` (s pixels per metre, (u0, v0) the pixel of the floor
  origin).
- The calibration maps the plane that carries the marker. The marker sits on the robot's
  plate a few centimetres above the floor; under a perspective camera that plane is seen
  slightly larger than the floor. Put the calibration points at the height of the marker
  (or measure the scale there) and the parallax cancels.

A :class:`Calibration` is a homography ``H`` taking floor points (x, y, 1) to *undistorted*
pixels, and, optionally, a camera matrix and Brown-Conrady distortion coefficients
(k1, k2, p1, p2, k3), as OpenCV defines them, taking undistorted pixels to the pixels the
camera records. Everything here is NumPy (no OpenCV needed).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import dumps_toml, write_text_atomic
from .._validation import (
    ParameterError,
    RollerbladerError,
    check_keys,
    finite,
    in_file,
    read_text,
    read_toml,
)

FORMAT = "rollerblader.calibration"
VERSION = 1
KINDS = ("scale", "points", "camera", "homography")


def _frozen(a: Any, shape: tuple[int, ...], field_name: str) -> np.ndarray:
    arr = np.array(a, dtype=float)
    if arr.shape != shape:
        raise ParameterError(field_name, _short(a), f"an array of shape {shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(field_name, _short(a), "finite numbers only")
    arr.setflags(write=False)
    return arr


def _short(a: Any) -> Any:
    try:
        return np.round(np.asarray(a, dtype=float), 6).tolist()
    except (TypeError, ValueError):
        return a


def _points(a: Any, field_name: str) -> np.ndarray:
    try:
        arr = np.array(a, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(field_name, a, "an (n, 2) array of numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(field_name, _short(a), "an (n, 2) array of points")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(field_name, _short(a), "finite coordinates only")
    return arr


def _apply_h(H: np.ndarray, pts: np.ndarray) -> np.ndarray:
    w = pts[..., 0] * H[2, 0] + pts[..., 1] * H[2, 1] + H[2, 2]
    u = (pts[..., 0] * H[0, 0] + pts[..., 1] * H[0, 1] + H[0, 2]) / w
    v = (pts[..., 0] * H[1, 0] + pts[..., 1] * H[1, 1] + H[1, 2]) / w
    return np.stack([u, v], axis=-1)


def _normalise_h(H: np.ndarray) -> np.ndarray:
    H = np.asarray(H, dtype=float)
    scale = H[2, 2] if abs(H[2, 2]) > 1e-12 * np.abs(H).max() else np.linalg.norm(H)
    return H / scale


@dataclass(frozen=True, eq=False)
class Calibration:
    """Pixel <-> floor mapping of one camera set-up.

    Parameters
    ----------
    homography : array_like, shape (3, 3)
        Floor (x, y, 1) [m] to undistorted pixel (u, v, 1) [px], up to scale.
    camera_matrix : array_like, shape (3, 3), optional
        Intrinsic matrix K [px] of the lens model; needed only with ``distortion``.
    distortion : array_like, shape (5,), optional
        OpenCV's (k1, k2, p1, p2, k3) [dimensionless] of the recorded image.
    image_size : (int, int), optional
        (width, height) [px] of the images this calibration is for.
    kind : str
        How it was made: ``"scale"`` (straight-down camera, scale and origin),
        ``"points"`` (fitted to floor points), ``"camera"`` (a pinhole model, as the renderer
        uses) or ``"homography"`` (given directly).
    residual_px : float, optional
        RMS reprojection residual of the fitted points [px].
    floor_points, image_points : array_like, shape (n, 2), optional
        The correspondences it was fitted to [m] and [px], kept for the record.
    """

    homography: np.ndarray
    camera_matrix: np.ndarray | None = None
    distortion: np.ndarray | None = None
    image_size: tuple[int, int] | None = None
    kind: str = "homography"
    residual_px: float | None = None
    floor_points: np.ndarray | None = field(default=None, repr=False)
    image_points: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        H = _frozen(self.homography, (3, 3), "calibration.homography")
        if abs(np.linalg.det(H)) < 1e-12 * np.abs(H).max() ** 3:
            raise ParameterError("calibration.homography", _short(H),
                                 "an invertible 3x3 matrix")
        H = _normalise_h(H)
        H.setflags(write=False)
        object.__setattr__(self, "homography", H)
        Hinv = np.linalg.inv(H)
        Hinv.setflags(write=False)
        object.__setattr__(self, "_inverse", Hinv)
        if (self.camera_matrix is None) != (self.distortion is None):
            raise ParameterError("calibration.distortion", _short(self.distortion),
                                 "to be given together with calibration.camera_matrix")
        if self.camera_matrix is not None:
            K = _frozen(self.camera_matrix, (3, 3), "calibration.camera_matrix")
            if K[0, 0] <= 0 or K[1, 1] <= 0 or K[2, 2] != 1 or np.any(K[1:, 0] != 0) \
                    or np.any(K[2, :2] != 0):
                raise ParameterError("calibration.camera_matrix", _short(K),
                                     "[[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0")
            dist = np.array(self.distortion, dtype=float).ravel()
            if dist.size == 4:
                dist = np.append(dist, 0.0)
            dist = _frozen(dist, (5,), "calibration.distortion")
            object.__setattr__(self, "camera_matrix", K)
            object.__setattr__(self, "distortion", dist)
        if self.image_size is not None:
            try:
                w, h = (int(v) for v in self.image_size)
            except (TypeError, ValueError):
                raise ParameterError("calibration.image_size", self.image_size,
                                     "(width, height) in pixels") from None
            if w <= 0 or h <= 0 or (w, h) != tuple(float(v) for v in self.image_size):
                raise ParameterError("calibration.image_size", self.image_size,
                                     "two positive whole numbers (width, height)")
            object.__setattr__(self, "image_size", (w, h))
        if self.kind not in KINDS:
            raise ParameterError("calibration.kind", self.kind, f"one of {list(KINDS)}")
        if self.residual_px is not None:
            object.__setattr__(self, "residual_px",
                               finite("calibration.residual_px", self.residual_px, low=0.0))
        for name in ("floor_points", "image_points"):
            value = getattr(self, name)
            if value is not None:
                arr = _points(value, f"calibration.{name}")
                arr.setflags(write=False)
                object.__setattr__(self, name, arr)

    # -- constructors --------------------------------------------------------------------
    @classmethod
    def from_scale(cls, px_per_m: float, origin: Sequence[float],
                   image_size: tuple[int, int] | None = None) -> Calibration:
        """A camera looking straight down: ``u = u0 + s x``, ``v = v0 - s y``.

        Parameters
        ----------
        px_per_m : float
            Scale s [px/m] in the plane of the marker.
        origin : (float, float)
            The pixel (u0, v0) [px] where the floor origin appears.
        image_size : (int, int), optional
            (width, height) [px].
        """
        s = finite("calibration.px_per_m", px_per_m, low=0.0, low_open=True)
        try:
            u0, v0 = (float(v) for v in origin)
        except (TypeError, ValueError):
            raise ParameterError("calibration.origin", origin, "a pixel (u, v)") from None
        finite("calibration.origin.u", u0)
        finite("calibration.origin.v", v0)
        H = np.array([[s, 0.0, u0], [0.0, -s, v0], [0.0, 0.0, 1.0]])
        return cls(H, image_size=image_size, kind="scale")

    @classmethod
    def from_points(cls, floor_points: Any, image_points: Any, *,
                    camera_matrix: Any = None, distortion: Any = None,
                    image_size: tuple[int, int] | None = None) -> Calibration:
        """Fit the homography to four or more floor points seen in the image.

        The direct linear transform (with Hartley's normalisation) gives a first estimate,
        which is refined by least squares on the reprojection error in pixels.

        Parameters
        ----------
        floor_points : array_like, shape (n, 2)
            Known floor positions (x, y) [m], n >= 4, no three of four on one line.
        image_points : array_like, shape (n, 2)
            Where they appear in the image (u, v) [px], as recorded (distorted).
        camera_matrix, distortion : optional
            A lens model (from a separate intrinsic calibration) to undo first.
        image_size : (int, int), optional
            (width, height) [px].

        Raises
        ------
        RollerbladerError
            Fewer than four points, repeated points, points (nearly) on one line, or a set
            no single plane seen by a camera can explain.
        """
        floor = _points(floor_points, "calibration.floor_points")
        image = _points(image_points, "calibration.image_points")
        if floor.shape[0] != image.shape[0]:
            raise RollerbladerError(f"calibration: {floor.shape[0]} floor points but "
                                    f"{image.shape[0]} image points; give one pixel per point")
        n = floor.shape[0]
        if n < 4:
            raise ParameterError("calibration.floor_points", f"{n} points",
                                 "at least 4 points (a homography has 8 unknowns)")
        for name, pts, unit in (("floor_points", floor, "m"), ("image_points", image, "px")):
            _check_spread(f"calibration.{name}", pts, unit)
        lens = None
        if camera_matrix is not None:
            lens = cls(np.eye(3), camera_matrix=camera_matrix, distortion=distortion)
            image_ud = lens.undistort_pixels(image)
        else:
            if distortion is not None:
                raise ParameterError("calibration.distortion", _short(distortion),
                                     "to be given together with calibration.camera_matrix")
            image_ud = image
        H = _dlt(floor, image_ud)
        H = _refine(H, floor, image_ud)
        w = floor @ H[2, :2] + H[2, 2]
        if not (np.all(w > 0) or np.all(w < 0)):
            raise RollerbladerError(
                "calibration: the points are not consistent with one camera viewing the "
                "floor (the fitted plane folds over between them); check the order of the "
                "floor and image coordinates")
        tmp = cls(H, camera_matrix=None if lens is None else lens.camera_matrix,
                  distortion=None if lens is None else lens.distortion)
        res = np.linalg.norm(tmp.floor_to_image(floor) - image, axis=1)
        return cls(H, camera_matrix=tmp.camera_matrix, distortion=tmp.distortion,
                   image_size=image_size, kind="points",
                   residual_px=float(np.sqrt(np.mean(res**2))),
                   floor_points=floor, image_points=image)

    @classmethod
    def pinhole(cls, image_size: tuple[int, int] = (640, 480), *, view_width: float = 2.4,
                centre: Sequence[float] = (0.0, 0.0), tilt: float = 0.0, yaw: float = 0.0,
                fov: float = math.radians(60.0),
                distortion: Sequence[float] | None = None) -> Calibration:
        """A pinhole camera above the floor, as the renderer uses.

        Parameters
        ----------
        image_size : (int, int)
            (width, height) [px].
        view_width : float
            Width of the floor seen across the image at ``centre`` [m].
        centre : (float, float)
            Floor point [m] on the optical axis (it appears at the image centre).
        tilt : float
            Angle of the optical axis from the vertical [rad]; the camera leans back
            towards -y so the far (+y) side of the floor is seen smaller. 0 looks straight
            down.
        yaw : float
            Rotation of the whole camera about the vertical axis [rad]; with 0 the floor's x
            axis runs along the image rows.
        fov : float
            Horizontal field of view [rad]; sets the height of the camera.
        distortion : sequence of float, optional
            (k1, k2, p1, p2, k3) of the lens.
        """
        try:
            w_px, h_px = (int(v) for v in image_size)
        except (TypeError, ValueError):
            raise ParameterError("camera.image_size", image_size,
                                 "(width, height) in pixels") from None
        if w_px < 8 or h_px < 8:
            raise ParameterError("camera.image_size", image_size, "at least 8 x 8 pixels")
        view_width = finite("camera.view_width", view_width, low=0.0, low_open=True)
        tilt = finite("camera.tilt", tilt, low=0.0, high=math.radians(70.0))
        yaw = finite("camera.yaw", yaw)
        fov = finite("camera.fov", fov, low=math.radians(5.0), high=math.radians(150.0))
        cx0, cy0 = (finite(f"camera.centre[{i}]", float(v)) for i, v in enumerate(centre))
        f = 0.5 * w_px / math.tan(0.5 * fov)
        dist_axis = 0.5 * view_width / math.tan(0.5 * fov)
        cb, sb, cp, sp = math.cos(tilt), math.sin(tilt), math.cos(yaw), math.sin(yaw)
        Rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
        x_c = Rz @ np.array([1.0, 0.0, 0.0])
        y_c = Rz @ np.array([0.0, -cb, -sb])
        z_c = Rz @ np.array([0.0, sb, -cb])
        C = np.array([cx0, cy0, 0.0]) - dist_axis * z_c
        R = np.vstack([x_c, y_c, z_c])
        K = np.array([[f, 0.0, 0.5 * (w_px - 1)], [0.0, f, 0.5 * (h_px - 1)], [0.0, 0.0, 1.0]])
        H = K @ np.column_stack([R[:, 0], R[:, 1], -R @ C])
        if distortion is None:
            return cls(H, image_size=(w_px, h_px), kind="camera")
        return cls(H, camera_matrix=K, distortion=distortion, image_size=(w_px, h_px),
                   kind="camera")

    # -- mappings ------------------------------------------------------------------------
    @property
    def has_distortion(self) -> bool:
        return self.distortion is not None and bool(np.any(self.distortion != 0.0))

    def floor_to_image(self, xy: Any) -> np.ndarray:
        """Where floor points appear in the image.

        Parameters
        ----------
        xy : array_like, shape (..., 2)
            Floor points [m].

        Returns
        -------
        ndarray, shape (..., 2)
            Recorded (distorted) pixels (u, v) [px].
        """
        uv = _apply_h(self.homography, np.asarray(xy, dtype=float))
        return self.distort_pixels(uv) if self.has_distortion else uv

    def image_to_floor(self, uv: Any) -> np.ndarray:
        """The floor points seen at given pixels.

        Parameters
        ----------
        uv : array_like, shape (..., 2)
            Recorded pixels (u, v) [px].

        Returns
        -------
        ndarray, shape (..., 2)
            Floor points (x, y) [m].
        """
        uv = np.asarray(uv, dtype=float)
        if self.has_distortion:
            uv = self.undistort_pixels(uv)
        return _apply_h(self._inverse, uv)  # type: ignore[attr-defined]

    def distort_pixels(self, uv: Any) -> np.ndarray:
        """Ideal (pinhole) pixels ``uv`` (..., 2) [px] to the pixels a lens with this
        distortion records (unchanged without a lens model).

        Parameters
        ----------
        uv : array_like, shape (..., 2)
            Ideal pixels [px].
        """
        uv = np.asarray(uv, dtype=float)
        if not self.has_distortion:
            return uv
        K = self.camera_matrix
        k1, k2, p1, p2, k3 = self.distortion
        y = (uv[..., 1] - K[1, 2]) / K[1, 1]
        x = (uv[..., 0] - K[0, 2] - K[0, 1] * y) / K[0, 0]
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return np.stack([K[0, 0] * xd + K[0, 1] * yd + K[0, 2], K[1, 1] * yd + K[1, 2]],
                        axis=-1)

    def undistort_pixels(self, uv: Any, iterations: int = 30) -> np.ndarray:
        """Recorded pixels ``uv`` (..., 2) [px] to ideal (pinhole) pixels, by ``iterations``
        steps of fixed-point iteration (as OpenCV's ``undistortPoints``).

        Parameters
        ----------
        uv : array_like, shape (..., 2)
            Recorded pixels [px].
        iterations : int, optional
            Fixed-point steps (default 30).
        """
        uv = np.asarray(uv, dtype=float)
        if not self.has_distortion:
            return uv
        K = self.camera_matrix
        k1, k2, p1, p2, k3 = self.distortion
        yd = (uv[..., 1] - K[1, 2]) / K[1, 1]
        xd = (uv[..., 0] - K[0, 2] - K[0, 1] * yd) / K[0, 0]
        x, y = xd.copy(), yd.copy()
        for _ in range(iterations):
            r2 = x * x + y * y
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
            dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
            x = (xd - dx) / radial
            y = (yd - dy) / radial
        return np.stack([K[0, 0] * x + K[0, 1] * y + K[0, 2], K[1, 1] * y + K[1, 2]], axis=-1)

    def jacobian(self, xy: Sequence[float], step: float = 1e-4) -> np.ndarray:
        """d(u, v)/d(x, y) [px/m], a (2, 2) matrix, at floor point ``xy`` [m] (central
        differences of ``step`` [m]).

        Parameters
        ----------
        xy : sequence of float
            Floor point (x, y) [m].
        step : float, optional
            Difference step [m] (default 1e-4).
        """
        p = np.asarray(xy, dtype=float)
        cols = []
        for e in (np.array([step, 0.0]), np.array([0.0, step])):
            cols.append((self.floor_to_image(p + e) - self.floor_to_image(p - e)) / (2 * step))
        return np.column_stack(cols)

    def pixels_per_metre(self, xy: Sequence[float] = (0.0, 0.0)) -> float:
        """Local scale sqrt(|det J|) [px/m] at floor point ``xy`` [m].

        Parameters
        ----------
        xy : sequence of float, optional
            Floor point (x, y) [m] (default the origin).
        """
        return float(math.sqrt(abs(np.linalg.det(self.jacobian(xy)))))

    def reprojection_errors(self, floor_points: Any, image_points: Any) -> np.ndarray:
        """Distance [px] between where ``floor_points`` (n, 2) [m] should appear and where
        they were seen, ``image_points`` (n, 2) [px].

        Parameters
        ----------
        floor_points : array_like, shape (n, 2)
            Known floor positions [m].
        image_points : array_like, shape (n, 2)
            Where they were seen [px].
        """
        floor = _points(floor_points, "floor_points")
        image = _points(image_points, "image_points")
        return np.linalg.norm(self.floor_to_image(floor) - image, axis=1)

    def floor_errors(self, floor_points: Any, image_points: Any) -> np.ndarray:
        """Distance [m] on the floor between known ``floor_points`` (n, 2) [m] and the floor
        points of their pixels ``image_points`` (n, 2) [px].

        Parameters
        ----------
        floor_points : array_like, shape (n, 2)
            Known floor positions [m].
        image_points : array_like, shape (n, 2)
            Where they were seen [px].
        """
        floor = _points(floor_points, "floor_points")
        image = _points(image_points, "image_points")
        return np.linalg.norm(self.image_to_floor(image) - floor, axis=1)

    def floor_view(self) -> np.ndarray | None:
        """Floor corners (4, 2) [m] of the image (needs ``image_size``), or None."""
        if self.image_size is None:
            return None
        w, h = self.image_size
        return self.image_to_floor(np.array([[-0.5, -0.5], [w - 0.5, -0.5],
                                             [w - 0.5, h - 0.5], [-0.5, h - 0.5]]))

    def describe(self) -> str:
        """One line for logs and file headers."""
        label = {"scale": "straight-down camera (scale and origin)",
                 "points": "homography fitted to floor points",
                 "camera": "pinhole camera model", "homography": "homography"}[self.kind]
        parts = [label]
        parts.append(f"{self.pixels_per_metre(self._centre_floor()):.1f} px/m at the image "
                     f"centre" if self.image_size else
                     f"{self.pixels_per_metre():.1f} px/m at the floor origin")
        if self.residual_px is not None:
            parts.append(f"residual {self.residual_px:.2f} px RMS"
                         + (f" over {len(self.floor_points)} points"
                            if self.floor_points is not None else ""))
        if self.has_distortion:
            parts.append("lens distortion " + ",".join(f"{v:.4g}" for v in self.distortion))
        return "; ".join(parts)

    def _centre_floor(self) -> np.ndarray:
        w, h = self.image_size  # type: ignore[misc]
        return self.image_to_floor(np.array([0.5 * (w - 1), 0.5 * (h - 1)]))

    # -- files ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain data, the inverse of :meth:`from_dict`."""
        d: dict[str, Any] = {"format": FORMAT, "version": VERSION, "kind": self.kind,
                             "homography": self.homography.tolist()}
        if self.image_size is not None:
            d["image_size"] = list(self.image_size)
        if self.camera_matrix is not None:
            d["camera_matrix"] = self.camera_matrix.tolist()
            d["distortion"] = self.distortion.tolist()
        if self.residual_px is not None:
            d["residual_px"] = self.residual_px
        if self.floor_points is not None:
            d["floor_points"] = self.floor_points.tolist()
        if self.image_points is not None:
            d["image_points"] = self.image_points.tolist()
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "calibration") -> Calibration:
        """A calibration from the parsed contents of a calibration file (see :meth:`to_json`).

        Parameters
        ----------
        data : dict
            ``homography`` (required), and optionally ``image_size`` [px], ``camera_matrix``,
            ``distortion``, ``residual_px``, ``floor_points`` [m], ``image_points`` [px],
            ``kind``, ``format`` and ``version``.
        where : str, optional
            The file's name in messages (default ``"calibration"``).
        """
        allowed = {"format", "version", "kind", "homography", "image_size", "camera_matrix",
                   "distortion", "residual_px", "floor_points", "image_points"}
        check_keys(where, data, allowed, required={"homography"})
        if data.get("format", FORMAT) != FORMAT:
            raise ParameterError(f"{where}.format", data.get("format"), repr(FORMAT))
        if data.get("version", VERSION) != VERSION:
            raise ParameterError(f"{where}.version", data.get("version"), str(VERSION))
        kw = {k: data[k] for k in allowed - {"format", "version"} if k in data}
        if "image_size" in kw:
            kw["image_size"] = tuple(kw["image_size"])
        return cls(**kw)

    def to_json(self, path: str | Path) -> Path:
        """Write the calibration to ``path`` as JSON, atomically (:meth:`to_dict`'s
        fields; read it back with :meth:`from_json`).

        Parameters
        ----------
        path : str or pathlib.Path
            The JSON file.
        """
        return write_text_atomic(path, json.dumps(self.to_dict(), indent=2) + "\n",
                                 "calibration file")

    def to_toml(self, path: str | Path) -> Path:
        """Write the calibration to ``path`` as TOML, atomically (the same fields as
        :meth:`to_json`; read it back with :meth:`from_toml`).

        Parameters
        ----------
        path : str or pathlib.Path
            The TOML file.
        """
        return write_text_atomic(path, dumps_toml(self.to_dict()), "calibration file")

    @classmethod
    def from_json(cls, path: str | Path) -> Calibration:
        """Read a calibration written by :meth:`to_json`.

        Parameters
        ----------
        path : str or pathlib.Path
            The JSON file.
        """
        path = Path(path)
        text = read_text(path, "calibration", "JSON text")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise RollerbladerError(
                f"calibration file {str(path)!r}: not valid JSON ({exc})") from None
        if not isinstance(data, dict):
            raise RollerbladerError(f"calibration file {str(path)!r}: expected a JSON "
                                    "object with a 'homography' field")
        return cls._from_file_data(path, data)

    @classmethod
    def from_toml(cls, path: str | Path) -> Calibration:
        """Read a calibration written by :meth:`to_toml`.

        Parameters
        ----------
        path : str or pathlib.Path
            The TOML file.
        """
        path = Path(path)
        return cls._from_file_data(path, read_toml(path, "calibration"))

    @classmethod
    def _from_file_data(cls, path: Path, data: dict[str, Any]) -> Calibration:
        with in_file(path, "calibration"):
            try:
                return cls.from_dict(data, where="calibration")
            except RollerbladerError:
                raise
            except ValueError as exc:  # e.g. numbers of the wrong shape
                raise RollerbladerError(str(exc)) from None


def leave_one_out(floor_points: Any, image_points: Any, **lens: Any) -> np.ndarray:
    """For each point, the RMS residual [px] of the *other* points when it is left out of the
    fit. A mistyped point stands out as the one whose removal makes the others fit; this
    needs six or more points (with five, any four fit exactly).

    Parameters
    ----------
    floor_points : array_like, shape (n, 2)
        Known floor positions [m], n >= 6.
    image_points : array_like, shape (n, 2)
        Where they were seen [px].
    **lens
        ``camera_matrix``, ``distortion``, ``image_size``: passed to
        :meth:`Calibration.from_points`.
    """
    floor = _points(floor_points, "calibration.floor_points")
    image = _points(image_points, "calibration.image_points")
    out = np.full(len(floor), np.nan)
    if len(floor) < 6:
        return out
    for i in range(len(floor)):
        keep = np.arange(len(floor)) != i
        try:
            cal = Calibration.from_points(floor[keep], image[keep], **lens)
        except RollerbladerError:
            continue
        out[i] = cal.residual_px
    return out


def diagnose_points(calibration: Calibration, floor_points: Any, image_points: Any,
                    max_error: float, *, limit_name: str = "max_error", **lens: Any
                    ) -> str | None:
    """Say what is wrong with calibration points that do not fit, naming the bad point
    when it can be named.

    A point is named when, with six or more points, leaving it out makes the others fit
    to under half of ``max_error`` and leaving out any other point leaves them more than
    three times (plus 0.5 px) worse: then it alone disagrees (a mistyped coordinate).
    Otherwise the largest residual is reported.

    Parameters
    ----------
    calibration : Calibration
        The fit of all the points.
    floor_points : array (n, 2)
        Floor coordinates [m].
    image_points : array (n, 2)
        Pixels [px].
    max_error : float
        Largest residual accepted [px].
    limit_name : str
        How ``max_error`` is named in the message (the command line passes its flag).
    **lens
        ``camera_matrix`` and ``distortion``, as given to :meth:`Calibration.from_points`.

    Returns
    -------
    str or None
        None if every point is within ``max_error`` of the fit; else one line
        (without a command prefix).
    """
    max_error = finite("max_error", max_error, low=0.0, low_open=True)
    err = calibration.reprojection_errors(floor_points, image_points)
    if err.max() <= max_error:
        return None
    loo = leave_one_out(floor_points, image_points, **lens)
    order = np.argsort(np.where(np.isnan(loo), np.inf, loo))
    if len(err) >= 6 and np.isfinite(loo[order[1]]) and loo[order[0]] < 0.5 * max_error \
            and loo[order[1]] > 3.0 * loo[order[0]] + 0.5:
        bad = int(order[0])
        return (f"point {bad + 1} is off ({err[bad]:.1f} px from the fit; without it the "
                f"others fit to {loo[bad]:.2f} px RMS; limit {limit_name} {max_error:g} px); "
                "check its coordinates")
    return (f"the points disagree by up to {err.max():.1f} px (point "
            f"{int(np.argmax(err)) + 1}; limit {limit_name} {max_error:g} px); check them "
            "(with more points, spread out, the wrong one can be named)")


def _check_spread(field_name: str, pts: np.ndarray, unit: str) -> None:
    centred = pts - pts.mean(axis=0)
    scale = np.sqrt(np.mean(np.sum(centred**2, axis=1)))
    if scale == 0.0:
        raise ParameterError(field_name, _short(pts), "points at different places")
    d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    i, j = np.triu_indices(len(pts), 1)
    close = d[i, j] < 1e-6 * scale
    if np.any(close):
        k = int(np.argmax(close))
        raise ParameterError(field_name, _short(pts),
                             f"distinct points (points {i[k] + 1} and {j[k] + 1} coincide)")
    sv = np.linalg.svd(centred / scale, compute_uv=False)
    if sv[1] < 1e-3 * sv[0]:
        raise ParameterError(field_name, _short(pts),
                             f"points spread in two directions, not along one line [{unit}]")
    if len(pts) == 4:
        for a, b, c in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)):
            u, w = pts[b] - pts[a], pts[c] - pts[a]
            area = abs(u[0] * w[1] - u[1] * w[0])
            if area < 1e-3 * scale**2:
                raise ParameterError(field_name, _short(pts),
                                     f"four points with no three on one line (points "
                                     f"{a + 1}, {b + 1}, {c + 1} are)")


def _normaliser(pts: np.ndarray) -> np.ndarray:
    c = pts.mean(axis=0)
    s = math.sqrt(2.0) / np.mean(np.linalg.norm(pts - c, axis=1))
    return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])


def _dlt(floor: np.ndarray, image: np.ndarray) -> np.ndarray:
    Tf, Ti = _normaliser(floor), _normaliser(image)
    f = _apply_h(Tf, floor)
    m = _apply_h(Ti, image)
    rows = []
    for (x, y), (u, v) in zip(f, m, strict=True):
        rows.append([-x, -y, -1, 0, 0, 0, u * x, u * y, u])
        rows.append([0, 0, 0, -x, -y, -1, v * x, v * y, v])
    A = np.array(rows)
    _, sv, vt = np.linalg.svd(A)
    if len(sv) >= 9 and sv[-2] < 1e-9 * sv[0]:
        raise RollerbladerError("calibration: the points do not determine a homography "
                                "(degenerate configuration)")
    Hn = vt[-1].reshape(3, 3)
    H = np.linalg.inv(Ti) @ Hn @ Tf
    return _normalise_h(H)


def _refine(H: np.ndarray, floor: np.ndarray, image: np.ndarray) -> np.ndarray:
    if len(floor) == 4:
        return H  # exact fit already
    from scipy.optimize import least_squares

    def resid(h: np.ndarray) -> np.ndarray:
        Hh = np.append(h, 1.0).reshape(3, 3)
        return (_apply_h(Hh, floor) - image).ravel()

    sol = least_squares(resid, H.ravel()[:8], method="lm", xtol=1e-12, ftol=1e-12)
    return np.append(sol.x, 1.0).reshape(3, 3) if sol.success else H


def draw_calibration(image: np.ndarray, calibration: Calibration, *, spacing: float = 0.25,
                     extent: float | None = None) -> np.ndarray:
    """A copy of a BGR image with the calibration's floor grid drawn on it, to check it.

    Parameters
    ----------
    image : ndarray, shape (h, w, 3)
        A frame from the camera (BGR, uint8).
    calibration : Calibration
        The calibration to draw.
    spacing : float
        Grid spacing [m]. The floor's x axis is drawn red and its y axis green (from the
        origin, 1 m long); the calibration's own points, if it has them, as circles where
        they were seen and crosses where the calibration puts them.
    extent : float, optional
        Draw the grid only within +-extent [m] of the origin.

    Returns
    -------
    ndarray
        The drawing (BGR, uint8).
    """
    from ._optional import cv2 as _cv2
    cv2 = _cv2()
    spacing = finite("spacing", spacing, low=0.0, low_open=True)
    out = image.copy()
    h, w = out.shape[:2]
    corners = calibration.image_to_floor(np.array([[0, 0], [w - 1, 0], [w - 1, h - 1],
                                                   [0, h - 1]], float))
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    if extent is not None:
        lo, hi = np.maximum(lo, -extent), np.minimum(hi, extent)
    if not np.all(np.isfinite([*lo, *hi])) or np.any((hi - lo) / spacing > 400):
        raise RollerbladerError("draw_calibration: the grid would have too many lines; use "
                                "a larger spacing")

    def line(a: np.ndarray, b: np.ndarray, colour: tuple[int, int, int], width: int) -> None:
        pts = calibration.floor_to_image(a + np.linspace(0, 1, 40)[:, None] * (b - a))
        ok = np.all(np.isfinite(pts), axis=1) & (np.abs(pts).max(axis=1) < 1e5)
        if ok.sum() >= 2:
            cv2.polylines(out, [np.round(pts[ok] * 16).astype(np.int32).reshape(-1, 1, 2)],
                          False, colour, width, cv2.LINE_AA, 4)

    for x in np.arange(math.floor(lo[0] / spacing) * spacing, hi[0] + spacing, spacing):
        line(np.array([x, lo[1]]), np.array([x, hi[1]]), (200, 200, 200), 1)
    for y in np.arange(math.floor(lo[1] / spacing) * spacing, hi[1] + spacing, spacing):
        line(np.array([lo[0], y]), np.array([hi[0], y]), (200, 200, 200), 1)
    line(np.zeros(2), np.array([1.0, 0.0]), (0, 0, 255), 2)
    line(np.zeros(2), np.array([0.0, 1.0]), (0, 200, 0), 2)
    if calibration.floor_points is not None and calibration.image_points is not None:
        pred = calibration.floor_to_image(calibration.floor_points)
        for (u, v), (pu, pv) in zip(calibration.image_points, pred, strict=True):
            cv2.circle(out, (int(round(u * 16)), int(round(v * 16))), 6 * 16, (0, 255, 255),
                       1, cv2.LINE_AA, 4)
            cv2.drawMarker(out, (int(round(pu)), int(round(pv))), (255, 0, 255),
                           cv2.MARKER_CROSS, 10, 1, cv2.LINE_AA)
    return out
