"""Experiments: track the robot's marker in overhead video, render synthetic video, and
compare a real run with the simulation.

The pipeline (see ``docs/tracking.md``)::

    cal = Calibration.from_points(floor_xy, pixels)        # or Calibration.from_scale(...)
    result = track_video("run.mp4", cal)                   # -> TrackResult
    result.to_csv("run.csv")                               # t, x, y, theta + metadata
    cmp = compare(read_experiment("sim.csv"), read_experiment("run.csv"))
    save_figure(comparison_figure(cmp), "gap.png")

OpenCV (and imageio-ffmpeg for H.264) are needed only for reading and writing images and
video: ``pip install 'rollerblader[tracking]'``.
"""

from .calibration import Calibration, draw_calibration
from .compare import (
    CompareOptions,
    Comparison,
    CycleStats,
    OffsetEstimate,
    compare,
    compare_files,
    find_time_offset,
)
from .experiment import Experiment, read_experiment, write_experiment
from .marker import (
    ColourRange,
    DetectorOptions,
    FrameDetection,
    MarkerDetector,
    MarkerFit,
    MarkerSpec,
)
from .plots import comparison_figure, save_figure, track_figure
from .render import (
    CameraEffects,
    Renderer,
    RenderOptions,
    RenderResult,
    RenderTruth,
    auto_camera,
    render_frames,
    render_video,
)
from .synthetic import demo_trajectory
from .tracker import (
    FrameRecord,
    SideMeasurement,
    Tracker,
    TrackerOptions,
    TrackResult,
    measure_marker_side,
    track_video,
)
from .video import VideoSource, VideoWriter

__all__ = [
    "Calibration", "CameraEffects", "ColourRange", "CompareOptions", "Comparison",
    "CycleStats", "DetectorOptions", "Experiment", "FrameDetection", "FrameRecord",
    "MarkerDetector", "MarkerFit", "MarkerSpec", "OffsetEstimate", "RenderOptions",
    "RenderResult", "RenderTruth", "Renderer", "SideMeasurement", "TrackResult", "Tracker",
    "TrackerOptions", "VideoSource", "VideoWriter", "auto_camera", "compare",
    "compare_files", "comparison_figure", "demo_trajectory", "draw_calibration",
    "find_time_offset", "measure_marker_side", "read_experiment", "render_frames",
    "render_video", "save_figure", "track_figure", "track_video", "write_experiment",
]
