"""Helpers shared by the tracking tests (imported by ``conftest.py`` and the test files)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rollerblader.tracking import (
    Calibration,
    CameraEffects,
    RenderOptions,
    RenderResult,
    demo_trajectory,
    render_video,
)

#: The accuracy bounds of issue 5 (the paper's camera managed 2.5 cm).
POS_RMS = 0.005      # m
POS_MAX = 0.015      # m
HEADING_RMS = math.radians(1.0)

#: A benchmark-like camera: 640 x 480, tilted 15 degrees, a mild barrel lens.
CAMERA = dict(view_width=2.4, centre=(0.35, 0.1), tilt=math.radians(15.0),
              distortion=(-0.06, 0.01, 0.0, 0.0, 0.0))
#: Noise, blur and uneven lighting as in the benchmark.
EFFECTS = CameraEffects(noise=5.0, blur=0.8, lighting=0.5, seed=11)


def camera(**kw: object) -> Calibration:
    args = dict(CAMERA)
    args.update(kw)
    return Calibration.pinhole((640, 480), **args)


@dataclass
class Rendered:
    video: Path
    result: RenderResult
    calibration: Calibration


def render(tmp: Path, kind: str, *, duration: float = 4.0, fps: float = 10.0,
           effects: CameraEffects = EFFECTS, place=(0.2, -0.1, 0.4), ext: str = "mp4",
           cal: Calibration | None = None, **opts: object) -> Rendered:
    traj = demo_trajectory(kind, duration=duration)
    cal = cal or camera()
    options = RenderOptions(fps=fps, effects=effects, place=place, **opts)
    path = tmp / f"{kind}.{ext}"
    res = render_video(traj, path, cal, options)
    return Rendered(path, res, cal)


def errors(track, truth) -> tuple[np.ndarray, np.ndarray]:
    """Position error [m] and heading error [rad] of each tracked frame against the truth."""
    fr = track.frames
    pos = np.hypot(track.x - truth.x[fr], track.y - truth.y[fr])
    head = track.theta - truth.theta[fr]
    return pos, head
