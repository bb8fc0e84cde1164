"""Steering servos on the prototype: the calibration declares them, playback commands
them, through the real emulator socket (docs/steering.md, Hardware)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import ParameterError
from rollerblader.cli.main import main
from rollerblader.gaits import get_gait
from rollerblader.hardware import PlaybackOptions, Rig, plan_playback
from rollerblader.hardware.calibration import Calibration, default_calibration_file
from rollerblader.hardware.emulator import Emulator, received_counts

DEG_PER_COUNT = 0.70866
STEER_TABLES = """
[servo.left4]
channel = 6
neutral = 127
direction = 1
deg_per_count = 0.70866

[servo.right4]
channel = 7
neutral = 127
direction = -1
deg_per_count = 0.70866
"""


@pytest.fixture
def steer_calibration(tmp_path):
    p = tmp_path / "steer-calibration.toml"
    p.write_text(default_calibration_file().read_text() + STEER_TABLES)
    return p


def test_a_calibration_declares_steering_servos_and_writes_them_back(steer_calibration,
                                                                    tmp_path):
    cal = Calibration.from_toml(steer_calibration)
    assert [s.name for s in cal.steering] == ["left4", "right4"]
    assert cal.channels == (0, 1, 2, 3, 4, 5)  # the leg servos' as before
    back = Calibration.from_toml(cal.to_toml(tmp_path / "back.toml"))
    assert back.steering == cal.steering
    bad = tmp_path / "bad.toml"
    bad.write_text(steer_calibration.read_text().replace("channel = 7", "channel = 2"))
    with pytest.raises(ParameterError, match=r"calibration\.servo\.right4\.channel"):
        Calibration.from_toml(bad)


def test_playing_a_steering_gait_without_its_servo_is_refused_naming_it(capsys,
                                                                       tmp_path):
    only_right = tmp_path / "right-only.toml"
    text = default_calibration_file().read_text() + STEER_TABLES
    only_right.write_text(text[:text.index("[servo.left4]")] +
                          text[text.index("[servo.right4]"):])
    code = main(["servo", "play", "steer-sideways", "--calibration", str(only_right),
                 "--dry-run"])
    err = capsys.readouterr().err
    assert code == 2
    assert "left4" in err and "steers the left blade" in err and err.count("\n") == 1


def _received_steering(counts, column, direction):
    return np.radians((counts[:, column] - 127) * direction * DEG_PER_COUNT)


def test_steering_servos_follow_the_gaits_delta_through_the_emulator_socket(
        capsys, steer_calibration):
    gait = get_gait("steer-sideways")
    with Emulator() as em:
        em.listen_tcp("127.0.0.1", 0)
        host, p = em.address
        code = main(["servo", "play", "steer-sideways", "--calibration",
                     str(steer_calibration), "--port", f"socket://{host}:{p}", "--rate", "30",
                     "--settle", "0.1", "--safe-speed", "200"])
        out, err = capsys.readouterr()
        assert code == 0, err
        rig = Rig.load(calibration_file=steer_calibration)
        plan = plan_playback(gait, rig, PlaybackOptions(rate=30.0, settle=0.1,
                                                        safe_speed=math.radians(200.0)))
        em.wait_for(8 * len(plan), 10.0)
        got = received_counts(em.snapshot(), tuple(range(8)))
    assert plan.channels == tuple(range(8)) and plan.counts.shape[1] == 8
    assert len(got) >= 0.8 * len(plan)
    sent = {tuple(row) for row in plan.counts}
    assert all(tuple(row) in sent for row in got)  # every frame received is a planned one
    # the gait frames command delta (one count is 0.71 deg), derived from the steering
    # sinusoids here, not from the playback code
    g = plan.phase == "gait"
    t = plan.gait_time[g]
    want1 = 0.5 * math.pi * np.sin(math.pi * t)
    want2 = -0.5 * math.pi * np.cos(math.pi * t)
    half = math.radians(0.5 * DEG_PER_COUNT) + 1e-9
    assert np.max(np.abs(_received_steering(plan.counts[g], 6, 1) - want1)) <= half
    assert np.max(np.abs(_received_steering(plan.counts[g], 7, -1) - want2)) <= half
    # the stream starts and ends with the blades straight (delta = 0)
    assert tuple(got[0][6:]) == (127, 127) and tuple(got[-1][6:]) == (127, 127)
    # and they turn no faster than the safe speed in the ramps
    ramp = (plan.phase == "ramp-in") | (plan.phase == "ramp-out")
    rate = np.abs(np.diff(plan.servo[:, 6:], axis=0))[ramp[1:]] * plan.rate
    assert rate.max() <= math.radians(200.0) * 1.01


def test_the_default_frame_rate_leaves_room_for_the_steering_servos(capsys,
                                                                    steer_calibration):
    """Eight packets a frame take 25 ms at 9600 baud, so the six-servo default (40 Hz)
    would fill the whole line: the default is the rate that fills 75 % of it, worked out
    here from the line's arithmetic (24 bytes of 10 bits at 9600 baud)."""
    code = main(["servo", "play", "steer-sideways", "--calibration", str(steer_calibration),
                 "--dry-run", "--settle", "0.1"])
    out, err = capsys.readouterr()
    assert code == 0, err
    frame_s = 8 * 3 * 10 / 9600
    want = math.floor(0.75 / frame_s * 10) / 10
    assert want == 30.0
    assert f"link: {want:g} Hz x 24 bytes at 9600 baud" in out, out
    assert "75% of the line" in out


# A steered sequence: steer-sideways, then the same with the left blade turned half as far
# (its delta1 starts and ends at 0 like steer-sideways', so the join is smooth).
STEER_SEQUENCE = """name = "steer-twice"

[[segment]]
gait = "steer-sideways"
cycles = 1

[[segment]]
cycles = 1

[segment.gait]
name = "steer-sideways-half-left"
period = 2.0

[segment.gait.left]
gamma = 0.0
d = { offset = 0.345, amplitude = 0.075, period = 1.0 }

[segment.gait.right]
gamma = 0.0
d = { offset = 0.345, amplitude = 0.075, period = 1.0 }

[segment.gait.steering.left]
amplitude = 0.7853981633974483

[segment.gait.steering.right]
amplitude = 1.5707963267948966
phase = -1.5707963267948966
"""


@pytest.fixture
def steer_sequence(tmp_path):
    p = tmp_path / "steer-twice.toml"
    p.write_text(STEER_SEQUENCE)
    return p


def _sequence_delta(t):
    """delta1, delta2 [rad] of STEER_SEQUENCE at sequence times t, from its text."""
    t = np.asarray(t) % 4.0
    amp1 = np.where(t < 2.0, 0.5 * math.pi, 0.25 * math.pi)
    return amp1 * np.sin(math.pi * t), -0.5 * math.pi * np.cos(math.pi * t)


def test_servo_check_takes_a_steered_sequence_and_refuses_it_without_its_servo(
        cli, steer_calibration, steer_sequence, tmp_path):
    code, out, err = cli("servo", "check", steer_sequence, "--calibration",
                         steer_calibration)
    assert code == 0, err
    assert "steer-twice" in out and "OK: playable" in out
    # the members steer the left blade: a calibration without left4 cannot play it
    only_right = tmp_path / "right-only.toml"
    text = steer_calibration.read_text()
    only_right.write_text(text[:text.index("[servo.left4]")]
                          + text[text.index("[servo.right4]"):])
    for command in ("check", "play"):
        code, out, err = cli("servo", command, steer_sequence, "--calibration", only_right,
                             *(["--dry-run"] if command == "play" else []))
        assert code == 2, (command, out, err)
        assert "left4" in err and "steers the left blade" in err and err.count("\n") == 1
    # and a sequence that turns its blades faster than the servos can is refused
    fast = tmp_path / "fast.toml"
    second = STEER_SEQUENCE[STEER_SEQUENCE.index("[[segment]]\ncycles = 1"):]
    fast.write_text(second.replace("period = 2.0", "period = 0.2").replace(
        "period = 1.0", "period = 0.1"))
    code, out, err = cli("servo", "check", fast, "--calibration", steer_calibration)
    assert code == 2 and "left4" in err and "deg/s" in err and err.count("\n") == 1, err


def test_a_steered_sequence_plays_its_members_steering_through_the_emulator_socket(
        capsys, steer_calibration, steer_sequence):
    from rollerblader.gaits import load_gait

    seq = load_gait(steer_sequence)
    assert seq.steers and seq.steering is None  # a sequence steers through its members
    with Emulator() as em:
        em.listen_tcp("127.0.0.1", 0)
        host, p = em.address
        code = main(["servo", "play", str(steer_sequence), "--calibration",
                     str(steer_calibration), "--port", f"socket://{host}:{p}", "--rate", "30",
                     "--settle", "0.1", "--safe-speed", "200"])
        out, err = capsys.readouterr()
        assert code == 0, err
        rig = Rig.load(calibration_file=steer_calibration)
        plan = plan_playback(seq, rig, PlaybackOptions(rate=30.0, settle=0.1,
                                                       safe_speed=math.radians(200.0)))
        em.wait_for(8 * len(plan), 10.0)
        got = received_counts(em.snapshot(), tuple(range(8)))
    assert plan.channels == tuple(range(8))
    assert len(got) >= 0.8 * len(plan)
    sent = {tuple(row) for row in plan.counts}
    assert all(tuple(row) in sent for row in got)
    g = plan.phase == "gait"
    t = plan.gait_time[g]
    assert t.max() > 3.5  # both members are played
    want1, want2 = _sequence_delta(t)
    half = math.radians(0.5 * DEG_PER_COUNT) + 1e-9
    assert np.max(np.abs(_received_steering(plan.counts[g], 6, 1) - want1)) <= half
    assert np.max(np.abs(_received_steering(plan.counts[g], 7, -1) - want2)) <= half
    # the received frames turn the left blade a quarter turn (the first member) and the
    # right blade both ways; they start and end straight
    left = _received_steering(got, 6, 1)
    right = _received_steering(got, 7, -1)
    assert left.max() > math.radians(80) and left.min() < -math.radians(80)
    assert right.max() > math.radians(80) and right.min() < -math.radians(80)
    assert tuple(got[0][6:]) == (127, 127) and tuple(got[-1][6:]) == (127, 127)


def test_the_servo_model_refuses_a_steered_sequence_unless_the_servos_are_ideal(
        steer_sequence):
    from rollerblader.gaits import load_gait
    from rollerblader.hardware.servo_model import ServoDynamics, follow

    seq = load_gait(steer_sequence)
    assert follow(seq, ServoDynamics()).gait is seq   # ideal servos: the sequence itself
    for servos in (ServoDynamics(gain=(0.9, 1.0)), ServoDynamics(tau=0.03)):
        with pytest.raises(ParameterError, match=r"gait: got 'steer-twice', expected a "
                                                 "single gait when the servos are not ideal"):
            follow(seq, servos)
