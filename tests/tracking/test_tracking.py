"""Render -> track round trips, the heading's 90-degree symmetry and +-pi wrap, lost and
occluded frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("cv2")

from tracking_support import (  # noqa: E402
    EFFECTS,
    HEADING_RMS,
    POS_MAX,
    POS_RMS,
    camera,
    errors,
    render,
)

from rollerblader.tracking import (  # noqa: E402
    CameraEffects,
    FrameRecord,
    MarkerFit,
    Tracker,
    TrackerOptions,
    VideoSource,
    track_video,
)
from rollerblader.tracking.tracker import resolve  # noqa: E402
from rollerblader.tracking.video import parse_source  # noqa: E402


@pytest.mark.parametrize("kind", ["undulate", "circle", "spin", "wander"])
def test_round_trip_through_h264_video_is_within_the_accuracy_bounds(rendered, kind):
    r = rendered[kind]
    res = track_video(r.video, r.calibration)
    truth = r.result.truth
    assert len(res.records) == len(truth.t)
    assert len(res.tracked) >= 0.95 * len(truth.t), res.report()
    pos, head = errors(res, truth)
    assert math.sqrt(np.mean(pos**2)) <= POS_RMS
    assert pos.max() <= POS_MAX
    assert math.sqrt(np.mean(head**2)) <= HEADING_RMS
    assert np.allclose(res.t, truth.t[res.frames])           # times of the frames


def test_round_trip_through_mjpeg_avi_at_30_hz(tmp_path):
    r = render(tmp_path, "wander", duration=1.5, fps=30.0, ext="avi")
    res = track_video(r.video, r.calibration)
    assert res.fps == pytest.approx(30.0)
    pos, head = errors(res, r.result.truth)
    assert len(res.tracked) == len(r.result.truth.t)
    assert math.sqrt(np.mean(pos**2)) <= POS_RMS and pos.max() <= POS_MAX
    assert math.sqrt(np.mean(head**2)) <= HEADING_RMS


def test_heading_is_continuous_across_the_pi_wrap_and_the_square_symmetry(rendered):
    r = rendered["spin"]
    truth = r.result.truth
    assert truth.theta.max() - truth.theta.min() > 2 * math.pi   # several half turns
    res = track_video(r.video, r.calibration)
    steps = np.abs(np.diff(res.theta))
    assert steps.max() < math.radians(30)                          # no +-pi or 90 deg jumps
    _, head = errors(res, truth)
    # the branch at the start is the one nearest the initial heading (0), which is the
    # truth here (the robot starts at 0.4 rad); after that it follows continuity
    assert np.abs(head).max() < math.radians(3)


def test_initial_heading_picks_the_90_degree_branch(tmp_path):
    r = render(tmp_path, "undulate", duration=1.0, place=(0.3, 0.0, math.radians(80)))
    near_zero = track_video(r.video, r.calibration)
    near_ninety = track_video(r.video, r.calibration,
                              TrackerOptions(initial_heading=math.radians(90)))
    truth = r.result.truth.theta[near_ninety.frames]
    assert np.abs(near_ninety.theta - truth).max() < math.radians(2)
    assert np.allclose(near_zero.theta, near_ninety.theta - math.pi / 2, atol=1e-9)


def test_occluded_frames_are_reported_and_left_out(tmp_path):
    eff = CameraEffects(noise=EFFECTS.noise, blur=EFFECTS.blur, lighting=EFFECTS.lighting,
                        occlusion_rate=1.5, occlusion_duration=0.25, seed=5)
    r = render(tmp_path, "circle", duration=4.0, effects=eff)
    truth = r.result.truth
    hidden = truth.visible < 0.85
    assert hidden.sum() >= 4                        # the scene really hides the marker
    res = track_video(r.video, r.calibration,
                      TrackerOptions(heading_gaps="nearest"))
    tracked = np.zeros(len(truth.t), dtype=bool)
    tracked[res.frames] = True
    assert not np.any(tracked & hidden)             # no badly hidden frame is used
    lost = {rec.frame: rec for rec in res.lost}
    assert set(np.flatnonzero(hidden)) <= set(lost)
    assert all(lost[k].status in ("occluded", "poor_fit", "not_found", "wrong_size")
               for k in np.flatnonzero(hidden))
    assert all(rec.reason for rec in res.lost)      # every left-out frame says why
    pos, head = errors(res, truth)                  # and the frames kept are still good
    assert math.sqrt(np.mean(pos**2)) <= POS_RMS and pos.max() <= POS_MAX
    assert math.sqrt(np.mean(head**2)) <= HEADING_RMS
    counts = res.status_counts()
    assert counts["ok"] == len(res.tracked) and sum(counts.values()) == len(truth.t)


def test_marker_leaving_the_view_is_reported_lost(tmp_path):
    cal = camera(view_width=1.2, centre=(0.0, 0.0), tilt=0.0, distortion=None)
    r = render(tmp_path, "undulate", duration=5.0, cal=cal, place=(-0.3, 0.0, 0.0))
    truth = r.result.truth
    uv = cal.floor_to_image(np.column_stack([truth.x, truth.y]))
    outside = uv[:, 0] > 640 + 5
    assert outside.any()
    res = track_video(r.video, cal)
    lost = {rec.frame for rec in res.lost}
    assert set(np.flatnonzero(outside)) <= lost
    assert res.status_counts().get("not_found", 0) + res.status_counts().get("at_border", 0) \
        >= outside.sum()


def _fit(x: float, y: float, angle: float) -> MarkerFit:
    return MarkerFit(x, y, angle, 0.08, 1.0, 0.05, 1.0, np.zeros((4, 2)))


def _records(t, xy, theta, lost=()):
    from rollerblader.tracking.marker import wrap_quarter
    recs = []
    for k, (tk, (x, y), th) in enumerate(zip(t, xy, theta, strict=True)):
        if k in lost:
            recs.append(FrameRecord(k, float(tk), "occluded", "test"))
        else:
            recs.append(FrameRecord(k, float(tk), "ok", "", _fit(x, y, float(wrap_quarter(th)))))
    return recs


def test_gap_while_turning_fast_leaves_the_heading_undetermined():
    t = np.arange(0, 4, 0.1)
    theta = 1.5 * t                                  # 1.5 rad/s, steady
    xy = np.column_stack([0.1 * t, 0 * t])
    lost = set(range(10, 25))                        # 1.5 s gap: 2.25 rad of turning
    strict = resolve(_records(t, xy, theta, lost), TrackerOptions(max_angular_acceleration=5))
    after = [r for r in strict if r.frame >= 25]
    assert all(r.status == "heading_ambiguous" for r in after)
    # a short gap at the same rate is bridged exactly
    short = resolve(_records(t, xy, theta, {10, 11}), TrackerOptions())
    ok = [r for r in short if r.ok]
    assert np.allclose([r.theta for r in ok], [theta[r.frame] for r in ok], atol=1e-9)
    # 'nearest' keeps the frames and says the branch is a guess
    guess = resolve(_records(t, xy, theta, lost),
                    TrackerOptions(max_angular_acceleration=5, heading_gaps="nearest"))
    assert all(r.ok and "guessed" in r.detail for r in guess if r.frame >= 25)


def test_detection_far_off_the_track_is_rejected_as_a_jump():
    t = np.arange(0, 2, 0.1)
    xy = np.column_stack([0.2 * t, 0 * t])
    xy[7] = [1.5, 1.0]                              # something else orange, once
    recs = resolve(_records(t, xy, 0 * t), TrackerOptions())
    assert recs[7].status == "jump" and all(r.ok for i, r in enumerate(recs) if i != 7)


def test_streaming_tracker_gives_the_same_path_as_the_file_tracker(rendered):
    r = rendered["wander"]
    tracker = Tracker(r.calibration)
    with VideoSource(r.video) as src:
        for fr in src:
            tracker.update(fr.image, fr.t, fr.index)
    a = tracker.result()
    b = track_video(r.video, r.calibration)
    assert np.array_equal(a.frames, b.frames) and np.allclose(a.theta, b.theta)


def test_preview_draws_every_frame(tmp_path, rendered):
    r = rendered["undulate"]
    out = tmp_path / "preview.mp4"
    res = track_video(r.video, r.calibration, max_frames=12, preview=out)
    with VideoSource(out) as src:
        assert src.frame_count == 12 == len(res.records)


def test_experiment_written_from_a_track_has_metadata_and_reads_back(tmp_path, rendered):
    from rollerblader.tracking import read_experiment
    r = rendered["circle"]
    res = track_video(r.video, r.calibration)
    res.to_csv(tmp_path / "run.csv")
    exp = read_experiment(tmp_path / "run.csv")
    assert np.allclose(exp.theta, res.theta) and np.allclose(exp.x, res.x)
    assert exp.meta["frame_rate"] == "10" and exp.meta["marker_side"] == "0.08"
    assert int(exp.meta["frames_total"]) == len(res.records)


def test_camera_index_and_missing_files():
    from rollerblader import RollerbladerError
    assert parse_source("0") == 0 and parse_source(2) == 2
    with pytest.raises(RollerbladerError, match="no such file"):
        VideoSource("no-such-video.mp4")


def test_camera_source_is_stamped_by_the_clock_and_stops_cleanly_on_ctrl_c(
        rendered, tmp_path, monkeypatch):
    import cv2
    r = rendered["circle"]
    real = cv2.VideoCapture

    class Camera:
        """Plays the rendered video as if it were camera 0; Ctrl-C after 8 frames."""

        def __init__(self, source):
            assert source == 0
            self.cap, self.n = real(str(r.video)), 0

        def isOpened(self):
            return True

        def get(self, prop):
            return 0.0 if prop == cv2.CAP_PROP_FPS else self.cap.get(prop)

        def read(self):
            self.n += 1
            if self.n > 8:
                raise KeyboardInterrupt
            return self.cap.read()

        def release(self):
            self.cap.release()

    monkeypatch.setattr(cv2, "VideoCapture", Camera)
    res = track_video(0, r.calibration, preview=tmp_path / "live.mp4")
    assert len(res.records) == 8 and len(res.tracked) == 8
    assert res.source == "camera 0" and math.isnan(res.fps)
    assert np.all(np.diff(res.t) >= 0) and res.t[-1] < 5.0      # clock times
    assert (tmp_path / "live.mp4").is_file()
