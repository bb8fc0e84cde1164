"""Reading frames from a video file or a camera, and writing video files.

Reading goes through OpenCV's ``VideoCapture`` (any file it reads: MP4, AVI/MJPG, ...; or
a camera index). Writing picks a codec from the file name: ``.mp4``/``.mkv``/``.mov``
use H.264 through the ffmpeg binary that imageio-ffmpeg bundles (OpenCV's own ``mp4v``
when imageio-ffmpeg is missing), ``.avi`` uses Motion-JPEG through OpenCV. A writer
produces its file only when it is closed without error (it writes a temporary file first).
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import reserve_temp
from .._validation import ParameterError, RollerbladerError, finite
from ._optional import cv2 as _cv2
from ._optional import imageio_ffmpeg as _imageio_ffmpeg

WRITE_FORMATS = (".mp4", ".mkv", ".mov", ".avi")


@dataclass(frozen=True)
class Frame:
    """One frame: its index in the stream, its time [s] and the BGR image (uint8).

    Attributes
    ----------
    index : int
        Its index in the stream.
    t : float
        Its time [s].
    image : numpy.ndarray, shape (h, w, 3)
        The BGR image (uint8).
    """

    index: int
    t: float
    image: np.ndarray


def parse_source(source: str | int | os.PathLike) -> str | int:
    """A camera index (an int, or a string of digits) or a file path.

    Parameters
    ----------
    source : str, int or os.PathLike
        A camera index or a file path.
    """
    if isinstance(source, int) and not isinstance(source, bool):
        return source
    text = os.fspath(source)
    if text.isdigit() and not Path(text).exists():
        return int(text)
    return text


class VideoSource:
    """Frames of a video file or a camera, with their times.

    Parameters
    ----------
    source : str, path or int
        A video file, or a camera index (0 is the first camera).
    fps : float, optional
        Frame rate [1/s] to assume for a file (overrides what the file says). Frame ``k``
        is at ``t = k / fps``.
    timestamps : {"frames", "container"}
        For files: ``"frames"`` puts frame k at k / fps; ``"container"`` uses the
        presentation times stored in the file (variable frame rate recordings). Cameras
        always use the clock.
    max_frames : int, optional
        Stop after this many frames.
    duration : float, optional
        For cameras: stop after this many seconds.
    """

    def __init__(self, source: str | int | os.PathLike, *, fps: float | None = None,
                 timestamps: str = "frames", max_frames: int | None = None,
                 duration: float | None = None):
        cv2 = _cv2()
        self.source = parse_source(source)
        if timestamps not in ("frames", "container"):
            raise ParameterError("timestamps", timestamps, "'frames' or 'container'")
        self.timestamps = timestamps
        self.max_frames = max_frames
        self.duration = None if duration is None else finite("duration", duration, low=0.0,
                                                              low_open=True)
        self.is_camera = isinstance(self.source, int)
        if not self.is_camera and not Path(self.source).is_file():
            raise RollerbladerError(f"video {str(self.source)!r}: no such file")
        self._cap = cv2.VideoCapture(self.source)
        if not self._cap.isOpened():
            what = f"camera {self.source}" if self.is_camera else f"video {str(self.source)!r}"
            raise RollerbladerError(f"{what}: OpenCV cannot open it"
                                    + ("" if self.is_camera else
                                       " (not a video, or a codec this OpenCV lacks)"))
        file_fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        if fps is not None:
            self.fps = finite("fps", fps, low=0.0, low_open=True)
        elif file_fps > 0 and np.isfinite(file_fps) and file_fps < 10000:
            self.fps = file_fps
        elif self.is_camera:
            self.fps = float("nan")
        else:
            self.close()
            raise RollerbladerError(f"video {str(self.source)!r}: the file gives no frame "
                                    "rate; give one with --fps")
        count = int(self._cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self.frame_count: int | None = count if (count > 0 and not self.is_camera) else None
        if self.frame_count is not None and max_frames is not None:
            self.frame_count = min(self.frame_count, max_frames)
        self.size = (int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
                     int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))

    def __iter__(self) -> Iterator[Frame]:
        cv2 = _cv2()
        k = 0
        t0 = time.monotonic()
        last_t = -np.inf
        while self.max_frames is None or k < self.max_frames:
            ok, img = self._cap.read()
            if not ok or img is None:
                break
            if self.is_camera:
                t = time.monotonic() - t0
                if self.duration is not None and t > self.duration:
                    break
            elif self.timestamps == "container":
                t = float(self._cap.get(cv2.CAP_PROP_POS_MSEC)) / 1000.0
                if not np.isfinite(t) or t <= last_t:
                    raise RollerbladerError(
                        f"video {str(self.source)!r}: frame {k} has no usable timestamp "
                        f"({t!r} after {last_t!r}); use timestamps='frames' (--fps)")
            else:
                t = k / self.fps
            last_t = t
            if img.ndim == 2:
                img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
            yield Frame(k, t, img)
            k += 1

    def close(self) -> None:
        """Release the file or camera."""
        self._cap.release()

    def __enter__(self) -> VideoSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class VideoWriter:
    """Writes BGR frames to a video file; the file appears only on a clean :meth:`close`.

    Parameters
    ----------
    path : str or path
        Output file; the extension picks the codec (see the module docstring).
    fps : float
        Frame rate [1/s].
    size : (int, int)
        (width, height) [px]; H.264 needs both even.
    quality : int
        For H.264, the constant rate factor (0 lossless, 18 visually lossless, 23 default).
    """

    def __init__(self, path: str | os.PathLike, fps: float, size: tuple[int, int], *,
                 quality: int = 17):
        self.path = Path(path)
        self.fps = finite("fps", fps, low=0.0, low_open=True)
        w, h = (int(v) for v in size)
        self.size = (w, h)
        ext = self.path.suffix.lower()
        if ext not in WRITE_FORMATS:
            raise ParameterError("video file", str(self.path),
                                 f"a name ending in one of {list(WRITE_FORMATS)}")
        self._tmp = reserve_temp(self.path, "video file")
        self._ffmpeg = None
        self._cv = None
        self.codec = ""
        iio = _imageio_ffmpeg() if ext != ".avi" else None
        try:
            if iio is not None:
                if w % 2 or h % 2:
                    raise ParameterError("video size", f"{w}x{h}",
                                         "even width and height for H.264")
                self._ffmpeg = iio.write_frames(
                    str(self._tmp), (w, h), fps=self.fps, codec="libx264",
                    pix_fmt_in="bgr24", pix_fmt_out="yuv420p", quality=None,
                    macro_block_size=1, ffmpeg_log_level="error",
                    output_params=["-crf", str(int(quality)), "-preset", "veryfast"])
                self._ffmpeg.send(None)
                self.codec = "h264"
            else:
                cv2 = _cv2()
                fourcc = "MJPG" if ext == ".avi" else "mp4v"
                self._cv = cv2.VideoWriter(str(self._tmp), cv2.VideoWriter_fourcc(*fourcc),
                                           self.fps, (w, h))
                if not self._cv.isOpened():
                    raise RollerbladerError(f"cannot write {str(self.path)!r}: OpenCV has no "
                                            f"{fourcc} encoder here")
                if ext == ".avi":
                    self._cv.set(cv2.VIDEOWRITER_PROP_QUALITY, 95)
                self.codec = fourcc.lower()
        except BaseException:
            self._tmp.unlink(missing_ok=True)
            raise
        self.frames = 0
        self._closed = False

    def write(self, frame: np.ndarray) -> None:
        """Append one BGR uint8 frame of the writer's size.

        Parameters
        ----------
        frame : numpy.ndarray, shape (h, w, 3)
            A BGR uint8 frame of the writer's size.
        """
        if frame.shape[:2] != (self.size[1], self.size[0]) or frame.dtype != np.uint8:
            raise ParameterError("frame", f"{frame.dtype} array of shape {frame.shape}",
                                 f"uint8 of shape ({self.size[1]}, {self.size[0]}, 3)")
        if self._ffmpeg is not None:
            self._ffmpeg.send(np.ascontiguousarray(frame))
        else:
            self._cv.write(frame)
        self.frames += 1

    def _finish_encoder(self) -> None:
        if self._ffmpeg is not None:
            self._ffmpeg.close()
        elif self._cv is not None:
            self._cv.release()

    def close(self) -> None:
        """Finish the file and move it into place."""
        if self._closed:
            return
        self._closed = True
        try:
            self._finish_encoder()
            if self.frames == 0:
                raise RollerbladerError(f"{str(self.path)!r}: no frames to write")
            os.replace(self._tmp, self.path)
        finally:
            self._tmp.unlink(missing_ok=True)

    def abort(self) -> None:
        """Stop and leave no file."""
        if self._closed:
            return
        self._closed = True
        try:
            self._finish_encoder()
        except Exception:  # pragma: no cover - best effort
            pass
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
