"""Calibration (angle <-> count), named poses, safe ramps and the frame plan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader._validation import ParameterError, RollerbladerError
from rollerblader.gaits import get_gait
from rollerblader.hardware import Calibration, LimitError, PlaybackOptions, ramp
from rollerblader.hardware.calibration import default_calibration_file
from rollerblader.hardware.legs import SERVO_NAMES
from rollerblader.hardware.playback import RampPath, plan_playback, pose_servo, solve_series

DEG = math.pi / 180
CAL = Calibration.from_toml(None)


def test_default_calibration_file_has_six_servos_on_channels_0_to_5():
    assert [s.name for s in CAL.servos] == list(SERVO_NAMES)
    assert CAL.channels == (0, 1, 2, 3, 4, 5)
    assert all(s.neutral == 127 and s.deg_per_count == pytest.approx(180 / 254, abs=1e-5)
               for s in CAL.servos)
    assert [s.direction for s in CAL.servos] == [1, 1, 1, 1, -1, -1]


def test_angles_map_to_counts_with_neutral_direction_and_scale():
    a = np.zeros((1, 6))
    a[0, 0] = 10 * DEG   # +10 deg / 0.70866 = +14.1 counts
    a[0, 4] = 10 * DEG   # direction -1
    c = CAL.to_counts(a)[0]
    assert c[0] == 141 and c[4] == 113 and c[1] == 127


def test_counts_decode_to_within_half_a_count_of_the_angle():
    a = np.random.default_rng(0).uniform(-80, 80, (500, 6)) * DEG
    back = CAL.to_angles(CAL.to_counts(a))
    assert np.abs(back - a).max() <= 0.5 * CAL.angle_resolution().max() + 1e-12


def test_a_count_outside_the_limits_is_refused_naming_servo_channel_time_and_range(tmp_path):
    text = default_calibration_file().read_text().replace(
        "[servo.left3]\nchannel = 2\nneutral = 127\ndirection = 1\ndeg_per_count = 0.70866\n"
        "min = 0\nmax = 254", "[servo.left3]\nchannel = 2\nneutral = 127\ndirection = 1\n"
        "deg_per_count = 0.70866\nmin = 100\nmax = 150")
    p = tmp_path / "cal.toml"
    p.write_text(text)
    cal = Calibration.from_toml(p)
    a = np.zeros((3, 6))
    a[2, 2] = 20 * DEG
    with pytest.raises(LimitError) as err:
        cal.to_counts(a, np.array([0.0, 0.5, 1.25]), "gait frame")
    msg = str(err.value)
    assert "servo left3 (channel 2) gait frame at t=1.2500 s" in msg
    assert "angle +20.00 deg needs position 155.2, outside its limits 100..150" in msg
    assert "-19.1..+16.3 deg" in msg


@pytest.mark.parametrize("edit, field", [
    (("channel = 1\n", "channel = 0\n"), "calibration.servo.left2.channel"),
    (("direction = 1\ndeg", "direction = 2\ndeg"), "calibration.servo.left1.direction"),
    (("neutral = 127\ndirection = 1\ndeg_per_count = 0.70866\nmin = 0",
      "neutral = 300\ndirection = 1\ndeg_per_count = 0.70866\nmin = 0"), "neutral"),
    (("[servo.right3]", "[servo.right4]"), "calibration.servo.right4"),
    (("max = 254", "max = 255"), "max"),
    (("min = 0", "minimum = 0"), "minimum"),
])
def test_calibration_file_errors_name_the_field(tmp_path, edit, field):
    p = tmp_path / "cal.toml"
    p.write_text(default_calibration_file().read_text().replace(*edit, 1))
    with pytest.raises(ParameterError, match=field):
        Calibration.from_toml(p)


def test_missing_or_broken_calibration_file_is_a_one_line_error(tmp_path):
    with pytest.raises(RollerbladerError, match="no such file"):
        Calibration.from_toml(tmp_path / "nope.toml")
    (tmp_path / "bad.toml").write_text("[servo\n")
    with pytest.raises(RollerbladerError, match="not valid TOML"):
        Calibration.from_toml(tmp_path / "bad.toml")


def test_poses_are_reachable_and_the_neutral_pose_puts_every_servo_at_zero(rig):
    for name, pose in rig.poses.items():
        joints, servo, counts = pose_servo(rig, pose)
        if name == "neutral":
            np.testing.assert_allclose(servo, 0.0, atol=1e-12)
            assert list(counts) == [127] * 6
    assert rig.pose("safe").task[:, 2].tolist() == [0.0, 0.0]
    with pytest.raises(ParameterError, match=r"pose: got 'sitting', expected one of"):
        rig.pose("sitting")


def test_ramp_keeps_every_servo_at_or_below_the_safe_speed_and_ends_at_rest(rig):
    safe = rig.pose("safe").task
    target = np.array([[0.4, 0.42, 0.0], [-0.3, 0.27, 0.02]])
    speed = 60 * DEG
    r = ramp(rig.leg, safe, target, speed, rig.lift.clearance)
    peak = np.abs(r.series.servo_rates).max()
    assert peak == pytest.approx(speed, rel=1e-6)
    assert np.abs(r.series.servo_rates[[0, -1]]).max() < 1e-9
    # the frames, differenced, never go faster either (within one frame's rounding)
    task, servo = r.frames(rig.leg, 40.0)
    steps = np.abs(np.diff(np.vstack([pose_servo_angles(rig, safe), servo]), axis=0)) * 40
    assert steps.max() <= speed * 1.01
    np.testing.assert_allclose(task[-1], target, atol=1e-12)


def pose_servo_angles(rig, task):
    joints = np.stack([rig.leg.inverse(*task[i]) for i in range(2)])
    return rig.leg.servo_from_joints(joints).reshape(1, 6)


def test_ramp_lifts_a_blade_before_moving_it_so_it_never_drags(rig):
    a = np.array([[0.0, 0.30, 0.0], [0.0, 0.345, 0.0]])
    b = np.array([[0.3, 0.40, 0.0], [0.0, 0.345, 0.0]])  # right leg stays put
    path = RampPath(a, b, 0.025)
    s = np.linspace(0, 1, 2001)
    task, _ = path(s)
    moving = np.any(np.abs(np.diff(task[:, 0, :2], axis=0)) > 0, axis=1)
    assert task[1:][moving, 0, 2].min() >= 0.025 - 1e-12  # left blade up while it moves
    np.testing.assert_allclose(task[:, 1], np.tile(a[1], (2001, 1)))  # right untouched


def test_plan_starts_and_ends_at_the_safe_pose_and_plays_the_gait_in_between(rig, gait1):
    opt = PlaybackOptions(cycles=2, rate=40.0)
    plan = plan_playback(gait1, rig, opt)
    _, _, safe_counts = pose_servo(rig, rig.pose("safe"))
    assert (plan.counts[0] == safe_counts).all() and (plan.counts[-1] == safe_counts).all()
    phases = [p for i, p in enumerate(plan.phase) if i == 0 or plan.phase[i - 1] != p]
    assert phases == ["settle", "ramp-in", "gait", "ramp-out", "hold"]
    gait = plan.phase == "gait"
    assert gait.sum() == 80 and np.nanmax(plan.gait_time) == pytest.approx(2.0)
    # gait frames are the gait's own servo angles
    from rollerblader.hardware import gait_series
    s = gait_series(gait1, rig.leg, rig.lift, plan.gait_time[gait])
    np.testing.assert_allclose(plan.servo[gait], s.servo, atol=1e-12)
    # ramp frames never exceed the safe speed
    for name in ("ramp-in", "ramp-out"):
        idx = np.flatnonzero(plan.phase == name)
        seg = plan.servo[idx[0] - 1: idx[-1] + 1]
        assert np.abs(np.diff(seg, axis=0)).max() * 40 <= opt.safe_speed * 1.01


def test_plan_refuses_an_unknown_safe_pose_and_bad_options(rig):
    g = get_gait("symmetric")
    with pytest.raises(ParameterError, match="pose: got 'nowhere'"):
        plan_playback(g, rig, PlaybackOptions(safe_pose="nowhere"))
    with pytest.raises(ParameterError, match="cycles"):
        PlaybackOptions(cycles=0)
    with pytest.raises(ParameterError, match="safe_speed"):
        PlaybackOptions(safe_speed=10.0)  # rad/s: far too fast for a "safe" ramp
    with pytest.raises(ParameterError, match="voltage: got 4.0"):
        plan_playback(g, rig, PlaybackOptions(voltage=4.0))


def test_abort_ramp_goes_from_any_frame_to_the_safe_pose_at_the_safe_speed(rig, gait1):
    plan = plan_playback(gait1, rig, PlaybackOptions(rate=40.0))
    _, safe_servo, safe_counts = pose_servo(rig, rig.pose("safe"))
    for k in np.flatnonzero(plan.phase == "gait")[::7]:
        counts = plan.ramp_to_safe(int(k))
        assert (counts[-1] == safe_counts).all()
        ang = CAL.to_angles(np.vstack([plan.counts[k], counts]))
        # one count of rounding at each end of a step
        assert (np.abs(np.diff(ang, axis=0)) * 40).max() <= plan.options.safe_speed + 2 * 40 * CAL.angle_resolution().max()


def test_series_from_tasks_checks_reach(rig):
    t = np.array([0.0, 1.0])
    task = np.array([[[0, 0.345, 0], [0, 0.345, 0]], [[0, 0.345, 0], [0, 0.60, 0]]])
    with pytest.raises(RollerbladerError, match="right leg at t=1.0000 s"):
        solve_series(rig.leg, t, task, np.zeros_like(task))


def test_plan_csv_is_written_whole(rig, tmp_path):
    plan = plan_playback(get_gait("symmetric"), rig, PlaybackOptions(settle=0.1, hold=0.1))
    p = plan.to_csv(tmp_path / "plan.csv")
    lines = p.read_text().splitlines()
    assert lines[0].startswith("t_s,phase,gait_time_s,left1_count")
    assert len(lines) == len(plan) + 1
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".")]
    with pytest.raises(RollerbladerError, match="does not exist"):
        plan.to_csv(tmp_path / "no" / "plan.csv")
