"""Lazy imports of the optional ``[tracking]`` dependencies (OpenCV, imageio-ffmpeg).

The core package imports without them; only the functions that read or write images and
video import them, through these helpers, and a missing one is a one-line error that says
how to install it.
"""

from __future__ import annotations

from types import ModuleType

from .._validation import RollerbladerError

_HINT = "install the tracking extra: pip install 'rollerblader[tracking]'"


def cv2() -> ModuleType:
    """The ``cv2`` module (opencv-python-headless), or a :class:`RollerbladerError`."""
    try:
        import cv2 as module
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RollerbladerError(f"OpenCV is needed for this ({exc}); {_HINT}") from None
    return module


def imageio_ffmpeg() -> ModuleType | None:
    """The ``imageio_ffmpeg`` module, or None when it is not installed."""
    try:
        import imageio_ffmpeg as module
    except ImportError:  # pragma: no cover - depends on the environment
        return None
    return module
