"""The ``rollerblader servo`` commands: check, play (dry run, real socket, refusals,
dropped link, Ctrl-C in a real process), pose, emulate."""

from __future__ import annotations

import signal
import subprocess
import sys

import hardware_support as hs  # the tests' own derivations (tests/hardware)
import numpy as np
import pytest

from rollerblader._numba_cache import COMPILING
from rollerblader.cli.main import main
from rollerblader.gaits import get_gait
from rollerblader.hardware import PlaybackOptions, plan_playback
from rollerblader.hardware.emulator import Emulator, read_records, received_counts
from rollerblader.hardware.playback import pose_servo

TIMEOUT = 20.0
QUICK = ["--settle", "0.1", "--safe-speed", "200"]

# the safe pose (both legs: gamma 0, d 0.345 m, blade on the ground), derived here by the
# law of cosines and the calibration file's numbers, not copied from a printout
SAFE_JOINTS_DEG = np.degrees(hs.joint_angles(0.0, 0.345, 0.0))
SAFE_SERVOS_DEG = np.degrees(np.concatenate([hs.servo_angles(0.0, 0.345, 0.0)] * 2))
SAFE_COUNTS = hs.counts(SAFE_SERVOS_DEG)
SAFE_BYTES = hs.frame_bytes(SAFE_COUNTS)
RATED_4V8 = 60 / 0.19                       # HS-805BB datasheet: 0.19 s per 60 deg at 4.8 V


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def emulator():
    with Emulator() as em:
        em.listen_tcp("127.0.0.1", 0)
        yield em


def port(em) -> str:
    host, p = em.address
    return f"socket://{host}:{p}"


def test_check_reports_reach_and_speeds_and_writes_a_plot(capsys, tmp_path):
    png = tmp_path / "sym.png"
    code, out, _ = run(["servo", "check", "symmetric", "--plot", str(png)], capsys)
    assert code == 0
    assert "joint ranges of gait 'symmetric'" in out
    assert "left3" in out and f"rated {RATED_4V8:.0f} deg/s" in out
    assert "OK: playable" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 50_000
    assert [p.name for p in tmp_path.iterdir()] == ["sym.png"]  # no temporary left over


def test_check_of_a_gait_too_fast_for_the_servos_exits_1_saying_why(capsys):
    peak, k = hs.peak_servo_speed(get_gait("symmetric"))
    assert 0.3 * RATED_4V8 < np.degrees(peak) < RATED_4V8     # too fast at 30% only
    code, out, _ = run(["servo", "check", "symmetric", "--speed-fraction", "0.3"], capsys)
    assert code == 1
    assert "TOO FAST" in out
    assert (f"REFUSED: gait 'symmetric' needs servo {hs.ORDER[k]} to turn at "
            f"{np.degrees(peak):.0f} deg/s") in out


@pytest.mark.parametrize("argv, message", [
    (["--voltage", "7.2"], "voltage: got 7.2, expected a finite number >= 4.8 and <= 6"),
    (["--baud", "4800"], "baud: got 4800, expected 9600 or 2400"),
    (["--rate", "60"], "rate: got 60.0, expected at most 48 Hz at 9600 baud"),
    (["--baud", "2400", "--rate", "20"], "expected at most 12 Hz at 2400 baud"),
    (["--cycles", "0"], "--cycles: got 0"),
    (["--speed-fraction", "0.3"], "needs servo left3 to turn at 115 deg/s"),
    (["--clearance", "0.3"], "--clearance: got 0.3"),
    (["--calibration", "/nonexistent.toml"], "calibration file '/nonexistent.toml': no such"),
])
def test_play_refusals_are_one_line_exit_2_and_send_nothing(capsys, emulator, argv, message):
    code, out, err = run(["servo", "play", "symmetric", "--port", port(emulator)] + argv,
                         capsys)
    assert code == 2
    assert err.count("\n") == 1 and message in err
    assert emulator.connections == 0 and emulator.parser.bytes == 0


def test_play_of_an_unknown_gait_or_a_missing_leg_file_is_refused(capsys, emulator):
    code, _, err = run(["servo", "play", "symmetric", "--port", port(emulator),
                        "--leg", "/nonexistent.toml"], capsys)
    assert code == 2 and "leg file '/nonexistent.toml': no such file" in err
    code, _, err = run(["servo", "play", "moonwalk", "--port", port(emulator)], capsys)
    assert code == 2 and "gait: got 'moonwalk'" in err
    code, _, err = run(["servo", "play", "symmetric"], capsys)
    assert code == 2 and "needs --port URL (or --dry-run)" in err
    assert emulator.connections == 0


def test_dry_run_prints_every_frame_and_opens_no_port(capsys, rig):
    # port 1 on localhost has no listener: opening it would fail
    code, out, _ = run(["servo", "play", "symmetric", "--port", "socket://127.0.0.1:1",
                        "--dry-run"], capsys)
    assert code == 0
    plan = plan_playback(get_gait("symmetric"), rig, PlaybackOptions())
    frames = [ln for ln in out.splitlines() if ln[:6].strip().isdigit()]
    assert len(frames) == len(plan)
    first = frames[0].split()
    assert first[2] == "settle"
    assert [int(v) for v in first[3:9]] == list(plan.counts[0]) == SAFE_COUNTS
    assert " ".join(first[9:]) == SAFE_BYTES
    assert "nothing is sent" in out and "would go to socket://127.0.0.1:1" in out


@pytest.mark.realtime
def test_play_streams_the_planned_frames_to_the_emulator(capsys, emulator, rig):
    code, out, err = run(["servo", "play", "asymmetric", "--port", port(emulator)] + QUICK,
                         capsys)
    assert code == 0, err
    assert "done:" in out
    planned = plan_playback(get_gait("asymmetric"), rig,
                            PlaybackOptions(settle=0.1, safe_speed=np.radians(200.0))).counts
    # on a loaded machine the streamer skips frames whose deadline has passed (never the
    # last); every frame that arrives is the planned one, in order
    emulator.wait_for(6 * len(planned), 5.0)
    got = received_counts(emulator.snapshot(), (0, 1, 2, 3, 4, 5))
    assert len(got) >= 0.8 * len(planned)
    k = 0
    for frame in got:
        while k < len(planned) and not (planned[k] == frame).all():
            k += 1
        assert k < len(planned), "a received frame is not the next planned one"
        k += 1
    assert (got[-1] == planned[-1]).all()


@pytest.mark.realtime
def test_play_reports_a_dropped_connection_in_one_line_and_exits_1(capsys):
    with Emulator(close_after_bytes=18 * 25) as em:
        em.listen_tcp("127.0.0.1", 0)
        code, out, err = run(["servo", "play", "symmetric", "--port", port(em)] + QUICK,
                             capsys)
    assert code == 1
    assert err.count("\n") == 1
    assert err.startswith("rollerblader servo play: connection lost after 2")
    assert "stream stopped" in err


@pytest.mark.realtime
def test_ctrl_c_in_a_real_process_ramps_to_the_safe_pose_and_exits_130(emulator, rig):
    proc = subprocess.Popen(
        [sys.executable, "-m", "rollerblader.cli.main", "servo", "play", "symmetric",
         "--cycles", "3", "--port", port(emulator)] + QUICK,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # wait until it is well into the gait (settle 4 + ramp 20 frames), then Ctrl-C
    assert emulator.wait_for(6 * 60, TIMEOUT)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 130, err
    # one line (after the first-run notice, when this process had to compile the kernels)
    err = err.replace(COMPILING + "\n", "")
    assert err.count("\n") == 1
    assert "SIGINT at t=" in err and "(gait, gait time" in err
    assert "ramped to pose 'safe'" in err and "port closed" in err
    assert emulator.wait_disconnect(TIMEOUT)
    _, _, safe = pose_servo(rig, rig.pose("safe"))
    got = received_counts(emulator.snapshot(), (0, 1, 2, 3, 4, 5))
    assert (got[-1] == safe).all()
    assert len(got) < 40 * 3  # it did not play the three cycles


def test_pose_prints_joint_and_servo_angles_and_bytes(capsys):
    code, out, _ = run(["servo", "pose", "safe"], capsys)
    assert code == 0
    assert f"alpha2 {SAFE_JOINTS_DEG[1]:+7.2f}" in out
    assert f"alpha3 {SAFE_JOINTS_DEG[2]:+7.2f}" in out
    for name, angle, count in zip(hs.ORDER, SAFE_SERVOS_DEG, SAFE_COUNTS, strict=True):
        assert f"servo {name:<7} channel {hs.SERVOS[name]['channel']}: angle " \
               f"{angle:+7.2f} deg -> position {count:3d}" in out
    assert f"bytes: {SAFE_BYTES}" in out
    code, out, _ = run(["servo", "pose", "--list"], capsys)
    assert code == 0 and "lifted" in out and "neutral" in out


def test_pose_refuses_to_send_without_knowing_where_the_robot_is(capsys, emulator):
    code, _, err = run(["servo", "pose", "lifted", "--port", port(emulator)], capsys)
    assert code == 2 and "--from POSE" in err and emulator.connections == 0
    code, _, err = run(["servo", "pose", "flying"], capsys)
    assert code == 2 and "pose: got 'flying', expected one of" in err


@pytest.mark.realtime
def test_pose_from_another_pose_ramps_there_on_the_emulator(capsys, emulator, rig):
    code, out, err = run(["servo", "pose", "lifted", "--from", "safe", "--hold", "0.2",
                          "--port", port(emulator), "--safe-speed", "200"], capsys)
    assert code == 0, err
    _, _, lifted = pose_servo(rig, rig.pose("lifted"))
    _, _, safe = pose_servo(rig, rig.pose("safe"))
    assert emulator.wait_disconnect(TIMEOUT)
    got = received_counts(emulator.snapshot(), (0, 1, 2, 3, 4, 5))
    assert (got[0] == safe).all() and (got[-1] == lifted).all()


@pytest.mark.realtime
def test_emulate_command_records_a_play_as_csv(tmp_path, rig):
    csv = tmp_path / "rx.csv"
    png = tmp_path / "rx.png"
    proc = subprocess.Popen(
        [sys.executable, "-m", "rollerblader.cli.main", "servo", "emulate", "--listen",
         "127.0.0.1:0", "--once", "--csv", str(csv), "--plot", str(png)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert "listening on 127.0.0.1:" in line
        url = line.split("--port ")[1].split(")")[0]
        assert main(["servo", "pose", "safe", "--jump", "--hold", "0.25", "--port", url]) == 0
        out, err = proc.communicate(timeout=TIMEOUT)
    finally:
        proc.kill() if proc.poll() is None else None
    assert proc.returncode == 0, err
    assert "60 packets" in out and "0 bad bytes" in out
    recs = read_records(csv)
    _, _, safe = pose_servo(rig, rig.pose("safe"))
    got = received_counts(recs, (0, 1, 2, 3, 4, 5))
    assert len(got) == 10 and (got == safe).all()
    assert csv.read_text().splitlines()[1].split(",")[3] == "left1"
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_emulate_refuses_a_bad_address(capsys):
    code, _, err = run(["servo", "emulate", "--listen", "localhost"], capsys)
    assert code == 2 and "--listen: got 'localhost', expected HOST:PORT" in err
