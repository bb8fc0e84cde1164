"""Find the orange square marker in one frame and measure its centre and edge angle.

Method (one frame)
------------------
1. *Candidates*: threshold the frame in HSV (hue, saturation, value ranges of
   :class:`ColourRange`) and take the connected blobs whose area is between
   ``min_blob_fraction`` and ``max_blob_fraction`` of the marker's expected area in pixels
   there (from the calibration's local scale).
2. *Rectify*: resample a small window around each candidate onto a metric grid of the
   marker's plane (``oversample`` samples per image pixel), through the calibration and its
   lens model. Perspective and distortion are undone here, so the marker is an exact
   square in the patch.
3. *Membership*: project each patch colour onto the line from the surrounding colour to the
   marker's colour (both measured in the patch), giving 0 outside and 1 inside, linear in
   the fraction of a pixel the marker covers. This uses whatever contrast there is, in
   brightness and in colour, and cancels slow changes of lighting.
4. *Square fit*: a first angle from the fourth harmonic of the membership gradient
   directions (a square is symmetric under 90 degrees), then 16 profiles across each edge;
   the edge position along each profile is the integral of the normalised membership (exact
   for any symmetric blur), and a least-squares fit of the four edges gives centre, angle
   and side. Profiles off by more than three robust standard deviations are dropped.
5. *Checks*: the fitted side against the marker's size, the fraction of the square's
   interior that is seen (occlusion), the edge residual and the fraction of usable
   profiles. Two or more candidates that pass make the frame *ambiguous*.
6. *Another size*: when no candidate passes, the largest marker-coloured blob is fitted
   once more as a square of the side its area suggests (:meth:`MarkerDetector.measure_side`).
   If that gives a clean square whose side is not the marker's, the frame is
   ``wrong_size`` with the side the square appears to have (``apparent_side``), so a
   wrong ``--marker-side`` is named as such rather than as a poor fit.

The angle is the edges' direction modulo 90 degrees; :mod:`.tracker` turns it into a
continuous heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import ParameterError, finite
from ._optional import cv2 as _cv2
from .calibration import Calibration

QUARTER = 0.5 * math.pi

#: Reasons a frame is left out, as the ``status`` of :class:`FrameDetection`.
STATUSES = {
    "ok": "marker found",
    "not_found": "no orange blob of the marker's size",
    "ambiguous": "more than one marker-like object",
    "occluded": "marker partly hidden",
    "wrong_size": "blob is not the marker's size",
    "at_border": "marker at the edge of the image",
    "poor_fit": "blob is not a clean square",
}


def wrap_quarter(a: Any) -> Any:
    """Angle modulo 90 degrees, into [-pi/4, pi/4) [rad].

    Parameters
    ----------
    a : float or numpy.ndarray
        Angle [rad].
    """
    return (np.asarray(a) + 0.25 * math.pi) % QUARTER - 0.25 * math.pi


@dataclass(frozen=True)
class ColourRange:
    """The marker's colour, as ranges in HSV.

    Parameters
    ----------
    hue : (float, float)
        Hue range [deg, 0-360]. If the first is larger than the second the range wraps
        through red (0 deg). Orange RGB (255, 120, 0) has hue 28 deg.
    saturation_min : float
        Lowest saturation [0-1]. Grey and dark floors have low saturation.
    value_min : float
        Lowest value (brightness) [0-1]; keeps dark, noisy pixels out.
    """

    hue: tuple[float, float] = (10.0, 45.0)
    saturation_min: float = 0.45
    value_min: float = 0.2

    def __post_init__(self) -> None:
        try:
            lo, hi = self.hue
        except (TypeError, ValueError):
            raise ParameterError("colour.hue", self.hue, "a (low, high) pair in degrees") \
                from None
        lo = finite("colour.hue[0]", lo, low=0.0, high=360.0)
        hi = finite("colour.hue[1]", hi, low=0.0, high=360.0)
        if lo == hi:
            raise ParameterError("colour.hue", self.hue, "two different hues")
        object.__setattr__(self, "hue", (lo, hi))
        object.__setattr__(self, "saturation_min",
                           finite("colour.saturation_min", self.saturation_min,
                                  low=0.0, high=1.0))
        object.__setattr__(self, "value_min",
                           finite("colour.value_min", self.value_min, low=0.0, high=1.0))

    def cv_bounds(self) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
        """OpenCV ``inRange`` bounds (hue 0-179, saturation and value 0-255)."""
        s = int(math.ceil(self.saturation_min * 255))
        v = int(math.ceil(self.value_min * 255))
        lo, hi = self.hue[0] / 2.0, self.hue[1] / 2.0
        if lo < hi:
            return [((int(math.floor(lo)), s, v), (min(int(math.ceil(hi)), 179), 255, 255))]
        return [((int(math.floor(lo)), s, v), (179, 255, 255)),
                ((0, s, v), (int(math.ceil(hi)), 255, 255))]


@dataclass(frozen=True)
class MarkerSpec:
    """The marker: a square of the given side, centred on the platform centre O, its edges
    along the body axes.

    Parameters
    ----------
    side : float
        Edge length [m].
    colour : ColourRange
        What counts as marker-coloured.
    """

    side: float = 0.08
    colour: ColourRange = field(default_factory=ColourRange)

    def __post_init__(self) -> None:
        object.__setattr__(self, "side", finite("marker.side", self.side, low=0.005,
                                                high=2.0))
        if not isinstance(self.colour, ColourRange):
            raise ParameterError("marker.colour", self.colour, "a ColourRange")


@dataclass(frozen=True)
class DetectorOptions:
    """Tolerances of the detector.

    Parameters
    ----------
    min_visible : float
        Fraction of the square's interior that must be seen [0-1]; less is *occluded*.
    side_tolerance : float
        Allowed relative difference of the fitted side from the marker's side.
    max_residual : float
        Largest RMS distance of the edge points from the fitted square [image px].
    min_profiles : float
        Fraction of edge profiles that must show the edge [0-1].
    profiles_per_edge : int
        Profiles sampled across each edge.
    oversample : float
        Samples per image pixel in the rectified patch.
    min_blob_fraction, max_blob_fraction : float
        Colour blobs whose area is outside these multiples of the marker's expected area
        [px] are not candidates.
    max_candidates : int
        Blobs fitted per frame (largest first); more marker-sized blobs make the frame
        ambiguous.
    """

    min_visible: float = 0.97
    side_tolerance: float = 0.12
    max_residual: float = 0.45
    min_profiles: float = 0.85
    profiles_per_edge: int = 16
    oversample: float = 1.0
    min_blob_fraction: float = 0.2
    max_blob_fraction: float = 3.0
    max_candidates: int = 6

    def __post_init__(self) -> None:
        for name, low, high in (("min_visible", 0.0, 1.0), ("side_tolerance", 0.0, 1.0),
                                ("max_residual", 0.0, 100.0), ("min_profiles", 0.0, 1.0),
                                ("oversample", 1.0, 8.0), ("min_blob_fraction", 0.0, 1.0),
                                ("max_blob_fraction", 1.0, 100.0)):
            object.__setattr__(self, name, finite(f"detector.{name}", getattr(self, name),
                                                  low=low, high=high))
        for name, low in (("profiles_per_edge", 4), ("max_candidates", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ParameterError(f"detector.{name}", v, f"a whole number >= {low}")


@dataclass(frozen=True)
class MarkerFit:
    """A measured marker.

    Attributes
    ----------
    x, y : float
        Centre on the floor [m].
    angle : float
        Direction of its edges modulo 90 degrees, in [-pi/4, pi/4) [rad].
    side : float
        Fitted edge length [m].
    visible : float
        Fraction of the interior seen [0-1].
    residual : float
        RMS distance of edge points from the square [image px].
    profiles : float
        Fraction of edge profiles used [0-1].
    corners : ndarray, shape (4, 2)
        The square's corners in the image [px], for drawing.
    """

    x: float
    y: float
    angle: float
    side: float
    visible: float
    residual: float
    profiles: float
    corners: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class FrameDetection:
    """What the detector made of one frame: a fit, or why there is none.

    ``status`` is one of :data:`STATUSES`; ``detail`` says more (numbers) for a person.
    ``apparent_side`` [m] is set when the frame holds a clean marker-coloured square of
    another size than the marker's: the side it appears to have.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    detail : str
        More, for a person (numbers).
    fit : MarkerFit or None
        The fit, when the marker was found.
    candidates : int
        Number of marker-coloured blobs considered.
    apparent_side : float or None
        Side of a clean square of the marker's colour but another size [m].
    """

    status: str
    detail: str = ""
    fit: MarkerFit | None = None
    candidates: int = 0
    apparent_side: float | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def reason(self) -> str:
        return STATUSES.get(self.status, self.status) + (f" ({self.detail})"
                                                         if self.detail else "")


class MarkerDetector:
    """Finds the marker in BGR frames (as OpenCV reads them).

    Parameters
    ----------
    calibration : Calibration
        Pixel-to-floor mapping of the camera.
    marker : MarkerSpec
        Size and colour of the marker.
    options : DetectorOptions
        Tolerances.
    """

    def __init__(self, calibration: Calibration, marker: MarkerSpec = MarkerSpec(),
                 options: DetectorOptions = DetectorOptions()):
        if not isinstance(calibration, Calibration):
            raise ParameterError("calibration", calibration, "a Calibration")
        self.calibration = calibration
        self.marker = marker
        self.options = options
        self._bounds = marker.colour.cv_bounds()
        self._area_range: tuple[float, float] | None = None
        self._frame_shape: tuple[int, int] | None = None
        self._step = 1
        self._grids: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._interp: dict[tuple[int, int], np.ndarray] = {}

    # -- public --------------------------------------------------------------------------
    def detect(self, frame: np.ndarray) -> FrameDetection:
        """Detect the marker in one BGR frame (uint8, shape (h, w, 3)).

        Parameters
        ----------
        frame : numpy.ndarray, shape (h, w, 3)
            The BGR image (uint8).
        """
        cv2 = _cv2()
        if frame.ndim != 3 or frame.shape[2] != 3:
            raise ParameterError("frame", f"array of shape {frame.shape}",
                                 "a colour image of shape (height, width, 3)")
        if frame.dtype != np.uint8:
            frame = np.clip(frame, 0, 255).astype(np.uint8)
        self._prepare(frame.shape[:2])
        # Candidates from the colour mask; at half resolution when the marker is big enough
        # (only the rough position is needed here; the fit uses the full frame).
        k = self._step
        small = frame if k == 1 else cv2.resize(
            frame, (frame.shape[1] // k, frame.shape[0] // k), interpolation=cv2.INTER_AREA)
        mask = self.colour_mask(small)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        if not contours:
            return FrameDetection("not_found", "no marker-coloured pixels")
        moments = [cv2.moments(c) for c in contours]
        areas = np.array([m["m00"] for m in moments]) * (k * k)
        lo, hi = self._area_range  # type: ignore[misc]
        idx = np.nonzero((areas >= lo) & (areas <= hi))[0]
        cents = np.array([[m["m10"] / m["m00"], m["m01"] / m["m00"]] if m["m00"] > 0
                          else [np.nan, np.nan] for m in moments])
        cents = (cents + 0.5) * k - 0.5     # pixel centres of the small image -> full
        if idx.size == 0:
            biggest = float(areas.max())
            other = self._other_size(frame, areas, cents)
            if other is not None:
                return other
            return FrameDetection("not_found", f"largest orange blob {biggest:.0f} px, "
                                  f"expected about {self._expected_area():.0f} px")
        idx = idx[np.argsort(-areas[idx])]
        fits: list[MarkerFit] = []
        failures: list[FrameDetection] = []
        opt_visible = self.options.min_visible
        for i in idx[: self.options.max_candidates]:
            uv = cents[i]
            floor = self.calibration.image_to_floor(uv)
            ppm = self.calibration.pixels_per_metre(floor)
            expected = (self.marker.side * ppm) ** 2
            f = self.options
            if not (f.min_blob_fraction * expected <= areas[i] <= f.max_blob_fraction * expected):
                failures.append(FrameDetection(
                    "wrong_size", f"blob of {areas[i]:.0f} px, expected about "
                                  f"{expected:.0f} px"))
                continue
            res = self._fit(frame, floor, ppm)
            if isinstance(res, MarkerFit):
                fits.append(res)
            elif res.status == "poor_fit" and areas[i] < opt_visible * expected:
                # a blob too small to be the whole marker, and no clean square: hidden
                failures.append(FrameDetection(
                    "occluded", f"the orange blob is {100 * areas[i] / expected:.0f}% of "
                                f"the marker's area ({res.detail})"))
            else:
                failures.append(res)
        ncand = len(fits) + len(failures)
        if len(fits) == 1:
            return FrameDetection("ok", "", fits[0], candidates=ncand)
        if len(fits) > 1 or idx.size > self.options.max_candidates:
            where = ", ".join(f"({ft.x:.3f}, {ft.y:.3f}) m" for ft in fits[:4])
            return FrameDetection("ambiguous", f"{max(len(fits), idx.size)} candidates"
                                  + (f" at {where}" if where else ""), candidates=ncand)
        # Report the most informative failure: occlusion, then size, border, fit.
        order = ["occluded", "wrong_size", "at_border", "poor_fit", "not_found"]
        failures.sort(key=lambda d: order.index(d.status) if d.status in order else 99)
        best = failures[0]
        if best.status in ("wrong_size", "poor_fit", "occluded"):
            other = self._other_size(frame, areas, cents)
            if other is not None:
                return FrameDetection(other.status, other.detail, None, candidates=ncand,
                                      apparent_side=other.apparent_side)
        return FrameDetection(best.status, best.detail, None, candidates=ncand)

    def measure_side(self, frame: np.ndarray) -> MarkerFit | None:
        """Fit the largest marker-coloured blob of a BGR frame as a square of any size.

        The blob's area and the calibration's local scale give a first side; the square
        fit (:meth:`detect`'s, with that side) then measures it, and is repeated once
        with the measured side. Used to find the side of a marker of unknown size.

        Parameters
        ----------
        frame : ndarray (h, w, 3) of uint8
            The image.

        Returns
        -------
        MarkerFit or None
            The fit (``side`` [m]), or None if the blob is not a clean, whole square.
        """
        cv2 = _cv2()
        self._prepare(frame.shape[:2])
        mask = self.colour_mask(frame)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        if not contours:
            return None
        moments = [cv2.moments(c) for c in contours]
        areas = np.array([m["m00"] for m in moments])
        i = int(np.argmax(areas))
        if areas[i] < 36.0:
            return None
        m = moments[i]
        return self._probe(frame, np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]]),
                           float(areas[i]))

    def _probe(self, frame: np.ndarray, uv: np.ndarray, area: float) -> MarkerFit | None:
        floor = self.calibration.image_to_floor(uv)
        ppm = self.calibration.pixels_per_metre(floor)
        side = math.sqrt(area) / ppm
        for _ in range(2):
            if not 0.005 <= side <= 2.0:
                return None
            res = self._fit(frame, floor, ppm, side)
            if not isinstance(res, MarkerFit):
                return None
            side, floor = res.side, np.array([res.x, res.y])
        return res

    def _other_size(self, frame: np.ndarray, areas: np.ndarray, cents: np.ndarray
                    ) -> FrameDetection | None:
        """A ``wrong_size`` detection if the largest blob is a clean square of a side other
        than the marker's (else None)."""
        i = int(np.argmax(areas))
        if areas[i] < 36.0 or not np.all(np.isfinite(cents[i])):
            return None
        fit = self._probe(frame, cents[i], float(areas[i]))
        side = self.marker.side
        if fit is None or abs(fit.side / side - 1.0) <= self.options.side_tolerance:
            return None
        return FrameDetection(
            "wrong_size", f"a clean marker-coloured square of side {100 * fit.side:.1f} cm "
                          f"at ({fit.x:.3f}, {fit.y:.3f}) m, but the marker's side is "
                          f"{100 * side:.1f} cm", apparent_side=fit.side)

    def colour_mask(self, frame: np.ndarray) -> np.ndarray:
        """Binary mask (uint8 0/255) of marker-coloured pixels in a BGR frame.

        Parameters
        ----------
        frame : numpy.ndarray, shape (h, w, 3)
            The BGR image (uint8).
        """
        cv2 = _cv2()
        hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
        mask = None
        for lo, hi in self._bounds:
            m = cv2.inRange(hsv, lo, hi)
            mask = m if mask is None else cv2.bitwise_or(mask, m)
        return mask

    # -- internals -----------------------------------------------------------------------
    def _expected_area(self) -> float:
        ppm = self.calibration.pixels_per_metre(self._centre_floor)
        return (self.marker.side * ppm) ** 2

    def _prepare(self, shape: tuple[int, int]) -> None:
        if self._frame_shape == shape:
            return
        h, w = shape
        size = self.calibration.image_size
        if size is not None and size != (w, h):
            raise ParameterError("frame size", f"{w}x{h}",
                                 f"{size[0]}x{size[1]} (the calibration's image size)")
        pts = np.array([[0, 0], [w - 1, 0], [w - 1, h - 1], [0, h - 1],
                        [0.5 * (w - 1), 0.5 * (h - 1)]], dtype=float)
        floor = self.calibration.image_to_floor(pts)
        scales = [self.calibration.pixels_per_metre(p) for p in floor]
        self._centre_floor = floor[-1]
        side = self.marker.side
        lo = self.options.min_blob_fraction * (side * min(scales)) ** 2
        hi = self.options.max_blob_fraction * (side * max(scales)) ** 2
        if side * max(scales) < 6.0:
            raise ParameterError(
                "marker.side", side,
                f"a marker at least 6 px across in the image (it is "
                f"{side * max(scales):.1f} px at {max(scales):.0f} px/m); use a bigger "
                "marker or a closer camera")
        self._area_range = (max(lo, 4.0), hi)
        self._step = 2 if side * min(scales) >= 16.0 else 1
        self._frame_shape = shape

    def _grid(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cached (column offset, row offset, radius) from the centre of an n x n patch."""
        g = self._grids.get(n)
        if g is None:
            o = np.arange(n, dtype=np.float32) - 0.5 * (n - 1)
            jj, ii = np.meshgrid(o, o)
            g = (jj, ii, np.hypot(jj, ii))
            self._grids[n] = g
        return g

    def _interp_matrix(self, n: int, m: int) -> np.ndarray:
        """(n, m) matrix of linear interpolation from m evenly spaced samples to n."""
        key = (n, m)
        A = self._interp.get(key)
        if A is None:
            x = np.linspace(0.0, m - 1.0, n)
            k = np.clip(np.floor(x).astype(int), 0, m - 2)
            f = x - k
            A = np.zeros((n, m))
            A[np.arange(n), k] = 1.0 - f
            A[np.arange(n), k + 1] += f
            self._interp[key] = A
        return A

    def _rectify(self, frame: np.ndarray, c0: np.ndarray, delta: float, n: int
                 ) -> np.ndarray | None:
        """Resample the marker's plane around floor point c0 onto an n x n grid of spacing
        delta [m] (column j -> x, row i -> y). None if it leaves the image."""
        cv2 = _cv2()
        cal = self.calibration
        mid = 0.5 * (n - 1)
        h_img, w_img = frame.shape[:2]
        if not cal.has_distortion:
            # patch (j, i) -> floor -> image is one homography: warp directly
            T = np.array([[delta, 0.0, c0[0] - mid * delta],
                          [0.0, delta, c0[1] - mid * delta], [0.0, 0.0, 1.0]])
            M = cal.homography @ T
            corners = np.array([[0, 0], [n - 1, 0], [n - 1, n - 1], [0, n - 1]], float)
            w = corners @ M[2, :2] + M[2, 2]
            uv = (corners @ M[:2, :2].T + M[:2, 2]) / w[:, None]
            umin, vmin = np.floor(uv.min(axis=0)).astype(int)
            umax, vmax = np.ceil(uv.max(axis=0)).astype(int)
            if umin < 0 or vmin < 0 or umax > w_img - 1 or vmax > h_img - 1:
                return None
            crop = frame[vmin:vmax + 1, umin:umax + 1].astype(np.float32)
            S = np.array([[1.0, 0.0, -umin], [0.0, 1.0, -vmin], [0.0, 0.0, 1.0]])
            return cv2.warpPerspective(crop, S @ M, (n, n),
                                       flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                       borderMode=cv2.BORDER_REPLICATE)
        # the lens map is smooth over a patch: evaluate it on a coarse grid and interpolate
        # linearly (error far below 0.01 px), which is much cheaper than every sample
        m = min(n, 12)
        A = self._interp_matrix(n, m)
        oc = (np.linspace(0.0, n - 1.0, m) - mid) * delta
        coarse = np.empty((m, m, 2))
        coarse[..., 0] = c0[0] + oc[None, :]
        coarse[..., 1] = c0[1] + oc[:, None]
        cuv = cal.floor_to_image(coarse)
        uv = np.stack([A @ cuv[..., 0] @ A.T, A @ cuv[..., 1] @ A.T], axis=-1)
        flat = uv.reshape(-1, 2)
        umin, vmin = np.floor(flat.min(axis=0)).astype(int)
        umax, vmax = np.ceil(flat.max(axis=0)).astype(int)
        if umin < 0 or vmin < 0 or umax > w_img - 1 or vmax > h_img - 1:
            return None
        crop = frame[vmin:vmax + 1, umin:umax + 1].astype(np.float32)
        mapx = (uv[..., 0] - umin).astype(np.float32)
        mapy = (uv[..., 1] - vmin).astype(np.float32)
        return cv2.remap(crop, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def _fit(self, frame: np.ndarray, c0: np.ndarray, ppm: float,
             side: float | None = None) -> MarkerFit | FrameDetection:
        """Fit a square of about ``side`` [m] (default the marker's) near floor point c0."""
        opt = self.options
        side = self.marker.side if side is None else side
        os_ = opt.oversample
        delta = 1.0 / (ppm * os_)                   # patch pixel [m]
        half_w = 0.85 * side + 4.0 / ppm            # patch half-width [m]
        n = 2 * int(math.ceil(half_w / delta)) + 1
        mid = 0.5 * (n - 1)
        patch = self._rectify(frame, c0, delta, n)
        if patch is None:
            uv = self.calibration.floor_to_image(c0)
            return FrameDetection("at_border", f"near pixel ({uv[0]:.0f}, {uv[1]:.0f})")
        jj, ii, rr = self._grid(n)
        side_p = side / delta                       # marker side [patch px]

        # Membership: 0 at the surrounding colour, 1 at the marker's colour.
        c_in = patch[rr < 0.3 * side_p].mean(axis=0)
        c_out = np.median(patch[rr > 0.8 * side_p][::2], axis=0)
        d = c_in - c_out
        dd = float(d @ d)
        if dd < 20.0**2:
            return FrameDetection("poor_fit", f"marker barely differs from its surroundings "
                                              f"(colour distance {math.sqrt(dd):.0f})")
        s = (patch - c_out.astype(np.float32)) @ (d / dd).astype(np.float32)

        # Initial estimate: centroid, angle from the 4th harmonic of gradient directions.
        w = np.clip(s, 0.0, 1.0)
        w[rr > 0.75 * side_p + 3.0 * os_] = 0.0
        wsum = float(w.sum())
        if wsum <= 0:
            return FrameDetection("poor_fit", "empty membership")
        cx = mid + float((w * jj).sum()) / wsum
        cy = mid + float((w * ii).sum()) / wsum
        gx = s[1:-1, 2:] - s[1:-1, :-2]
        gy = s[2:, 1:-1] - s[:-2, 1:-1]
        g2 = gx * gx + gy * gy
        z2 = (gx * gx - gy * gy) + 2j * (gx * gy)    # |g|^2 e^{2i phi}
        z = np.sum(z2 * z2 / (g2 + 1e-12))          # sum of |g|^2 e^{4i phi}
        alpha = float(np.angle(z)) / 4.0
        h = 0.5 * side_p                            # half side [patch px]

        m = opt.profiles_per_edge
        for _ in range(4):
            res = _edge_fit(s, cx, cy, alpha, h, m, os_)
            if res is None:
                return FrameDetection("poor_fit", "no edges found")
            dcx, dcy, dalpha, h_new, rms, used = res
            cx, cy, alpha, h = cx + dcx, cy + dcy, alpha + dalpha, h_new
            if abs(dcx) + abs(dcy) < 0.03 * os_ and abs(dalpha) < 5e-4:
                break
        if not (0.25 * side_p < h < 1.0 * side_p) or not math.isfinite(h):
            return FrameDetection("poor_fit", "square fit did not converge")
        side_fit = 2.0 * h * delta
        # Visible fraction: interior (1.5 px in from the edges) with membership > 0.5.
        ca, sa = math.cos(alpha), math.sin(alpha)
        dj = jj - (cx - mid)
        di = ii - (cy - mid)
        inset = h - 1.5 * os_
        interior = (np.abs(ca * dj + sa * di) < inset) & (np.abs(ca * di - sa * dj) < inset)
        n_int = int(np.count_nonzero(interior))
        visible = float(np.count_nonzero(s[interior] > 0.5)) / n_int if n_int else 0.0
        if visible < opt.min_visible or used < opt.min_profiles:
            return FrameDetection("occluded", f"{100 * visible:.0f}% of the square seen, "
                                              f"{100 * used:.0f}% of its edges")
        if abs(side_fit / side - 1.0) > opt.side_tolerance:
            return FrameDetection("wrong_size", f"square of side {100 * side_fit:.1f} cm, "
                                                f"the marker has {100 * side:.1f} cm")
        rms_px = rms / os_
        if rms_px > opt.max_residual:
            return FrameDetection("poor_fit", f"edges {rms_px:.2f} px RMS from a square")
        x = c0[0] + (cx - mid) * delta
        y = c0[1] + (cy - mid) * delta
        angle = float(wrap_quarter(alpha))
        hs = 0.5 * side_fit
        R = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        corners = np.array([x, y]) + (R @ np.array([[hs, hs, -hs, -hs],
                                                    [hs, -hs, -hs, hs]])).T
        return MarkerFit(x=float(x), y=float(y), angle=angle, side=side_fit, visible=visible,
                         residual=rms_px, profiles=used,
                         corners=self.calibration.floor_to_image(corners))


def _bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear samples of a 2-D array at (column x, row y), clamped at the border."""
    hh, ww = img.shape
    x = np.clip(x, 0.0, ww - 1.000001)
    y = np.clip(y, 0.0, hh - 1.000001)
    x0 = x.astype(np.intp)
    y0 = y.astype(np.intp)
    fx = x - x0
    fy = y - y0
    a = img[y0, x0]
    b = img[y0, x0 + 1]
    c = img[y0 + 1, x0]
    d = img[y0 + 1, x0 + 1]
    return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy


def _edge_fit(s: np.ndarray, cx: float, cy: float, alpha: float, h: float, m: int,
              os_: float) -> tuple | None:
    """One Gauss-Newton step of the four-edge square fit in the membership patch.

    Returns (dcx, dcy, dalpha, h, rms, fraction of profiles used), lengths in patch pixels,
    or None when too few edges show.
    """
    win = 3.0 * os_                                   # integration half-window
    reach = min(max(win + 2.0 * os_, 0.55 * h), 0.9 * h)   # profile half-length
    step = 0.5 * os_
    r = np.arange(-reach, reach + 0.5 * step, step)   # radial offsets from the edge guess
    t = np.linspace(-0.6 * h, 0.6 * h, m)             # tangential positions
    ang = alpha + QUARTER * np.arange(4)
    nx, ny = np.cos(ang), np.sin(ang)                 # outward normals
    rad = (h + r)[None, None, :]
    tan = t[None, :, None]
    px = cx + rad * nx[:, None, None] - tan * ny[:, None, None]
    py = cy + rad * ny[:, None, None] + tan * nx[:, None, None]
    prof = _bilinear(s, px, py)                       # (edge, profile, radial)
    in_zone = r < -win
    out_zone = r > win
    if not in_zone.any() or not out_zone.any():
        return None
    p_in = prof[:, :, in_zone].mean(axis=2)           # plateaus of each profile
    p_out = prof[:, :, out_zone].mean(axis=2)
    good = (p_in - p_out) > 0.5
    s_in = np.median(p_in, axis=1)                    # per edge (lighting may differ)
    s_out = np.median(p_out, axis=1)
    span = s_in - s_out
    span = np.where(np.abs(span) < 1e-6, 1e-6, span)
    zone = np.abs(r) <= win
    fz = (prof[:, :, zone] - s_out[:, None, None]) / span[:, None, None]
    # edge offset from h = -win + integral over the window (trapezoid) of the membership
    integral = step * (fz.sum(axis=2) - 0.5 * (fz[:, :, 0] + fz[:, :, -1]))
    b = (h + r[zone][0] + integral).reshape(-1)       # edge distance from (cx, cy)
    A = np.empty((4, m, 4))
    A[..., 0] = nx[:, None]
    A[..., 1] = ny[:, None]
    A[..., 2] = -t[None, :]
    A[..., 3] = 1.0
    A = A.reshape(-1, 4)
    use = good.reshape(-1) & np.isfinite(b)
    edge_ok = good.sum(axis=1) >= 3
    if use.sum() < 8 or not (edge_ok[0] or edge_ok[2]) or not (edge_ok[1] or edge_ok[3]) \
            or edge_ok.sum() < 3:
        return None
    sol = np.zeros(4)
    for _ in range(3):
        sol, *_ = np.linalg.lstsq(A[use], b[use], rcond=None)
        res = b - A @ sol
        ru = res[use]
        mad = 1.4826 * np.median(np.abs(ru - np.median(ru)))
        new = use & (np.abs(res) <= max(3.0 * mad, 0.25 * os_))
        if new.sum() < 8 or np.array_equal(new, use):
            break
        use = new
    res = b - A @ sol
    rms = float(np.sqrt(np.mean(res[use] ** 2)))
    return float(sol[0]), float(sol[1]), float(sol[2]), float(sol[3]), rms, float(use.mean())
