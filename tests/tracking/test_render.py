"""Synthetic overhead video: ground truth, frame timing, files, and optional dependencies."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from tracking_support import camera  # noqa: E402

from rollerblader import ParameterError  # noqa: E402
from rollerblader.tracking import (  # noqa: E402
    CameraEffects,
    RenderOptions,
    VideoSource,
    VideoWriter,
    auto_camera,
    demo_trajectory,
    render_video,
)
from rollerblader.tracking import render as render_module  # noqa: E402


def test_truth_is_the_trajectory_placed_on_the_floor_at_the_frame_times():
    traj = demo_trajectory("wander", duration=2.0)
    place = (0.5, -0.2, math.radians(30))
    opts = RenderOptions(fps=25.0, place=place, pre_roll=0.4, post_roll=0.2)
    res = render_video(traj, None, camera(), opts)
    tr = res.truth
    assert len(tr.t) == int(2.6 * 25) + 1
    assert np.allclose(np.diff(tr.t), 1 / 25)
    assert np.allclose(tr.t_source, tr.t - 0.4)
    k = np.searchsorted(tr.t_source, 1.0)
    q = [np.interp(tr.t_source[k], traj.t, traj.q[:, i]) for i in range(3)]
    c, s = math.cos(place[2]), math.sin(place[2])
    assert tr.x[k] == pytest.approx(place[0] + c * q[0] - s * q[1])
    assert tr.y[k] == pytest.approx(place[1] + s * q[0] + c * q[1])
    assert tr.theta[k] == pytest.approx(q[2] + place[2])
    assert tr.x[0] == pytest.approx(place[0]) and np.all(tr.visible == 1.0)  # at rest first


@pytest.mark.parametrize("ext, fps", [("mp4", 10.0), ("avi", 30.0)])
def test_video_files_have_the_chosen_frame_rate_and_all_frames(tmp_path, ext, fps):
    traj = demo_trajectory("circle", duration=0.5)
    path = tmp_path / f"v.{ext}"
    res = render_video(traj, path, camera(), RenderOptions(fps=fps))
    with VideoSource(path) as src:
        assert src.fps == pytest.approx(fps)
        assert src.size == (640, 480)
        frames = list(src)
    assert len(frames) == len(res.truth.t)
    assert frames[-1].t == pytest.approx(res.truth.t[-1])
    assert [p.name for p in tmp_path.iterdir()] == [path.name]     # no temporary left


def test_a_failed_render_leaves_no_file(tmp_path, monkeypatch):
    calls = {"n": 0}
    real = render_module.Renderer.draw

    def flaky(self, *a, **kw):
        calls["n"] += 1
        if calls["n"] > 3:
            raise RuntimeError("disk full")
        return real(self, *a, **kw)

    monkeypatch.setattr(render_module.Renderer, "draw", flaky)
    with pytest.raises(RuntimeError, match="disk full"):
        render_video(demo_trajectory("circle", duration=1.0), tmp_path / "v.mp4", camera())
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError):
        with VideoWriter(tmp_path / "w.avi", 10, (64, 48)) as w:
            w.write(np.zeros((48, 64, 3), np.uint8))
            raise ValueError("stop")
    assert list(tmp_path.iterdir()) == []


def test_auto_camera_frames_the_whole_run():
    traj = demo_trajectory("wander", duration=6.0, seed=3)
    opts = RenderOptions(place=(1.0, 2.0, 1.0))
    cal = auto_camera(traj, opts, tilt=math.radians(20))
    res = render_video(traj, None, cal, opts)
    uv = cal.floor_to_image(np.column_stack([res.truth.x, res.truth.y]))
    assert np.all((uv > 20) & (uv < [620, 460]))


def test_occlusion_hides_part_of_the_marker_now_and_then():
    traj = demo_trajectory("circle", duration=6.0)
    eff = CameraEffects(occlusion_rate=1.0, occlusion_duration=0.2, seed=2)
    res = render_video(traj, None, camera(), RenderOptions(effects=eff))
    hidden = res.truth.visible < 1.0
    assert 0 < hidden.sum() < 0.6 * len(hidden)


def test_camera_effects_are_validated():
    with pytest.raises(ParameterError, match="effects.noise"):
        CameraEffects(noise=-1.0)
    with pytest.raises(ParameterError, match="render.fps"):
        RenderOptions(fps=0.0)
    with pytest.raises(ParameterError, match="render.place"):
        RenderOptions(place=(0.0, 1.0))


def test_core_package_imports_without_opencv():
    code = (
        "import sys\n"
        "sys.modules['cv2'] = None\n"
        "sys.modules['imageio_ffmpeg'] = None\n"
        "import numpy as np\n"
        "import rollerblader, rollerblader.tracking as tr\n"
        "cal = tr.Calibration.from_scale(100.0, (50.0, 50.0))\n"
        "assert np.allclose(cal.image_to_floor([150.0, 50.0]), [1.0, 0.0])\n"
        "try:\n"
        "    tr.MarkerDetector(cal).detect(np.zeros((100, 100, 3), np.uint8))\n"
        "except rollerblader.RollerbladerError as exc:\n"
        "    print(exc)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert "pip install 'rollerblader[tracking]'" in out.stdout
