"""``servo follow`` when things go wrong: the marker out of view (a boundary
dead-reckoned, then exit 1 after ramping the servos back to the safe pose, nothing
written), Ctrl-C (exit 130, ramped, nothing
written), bad flags (one line, exit 2, before anything moves)."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time

import pytest
from hil_support import World, safe_counts  # tests/hil

from rollerblader.tracking.calibration import Calibration

# hardware in the loop: a world, its camera and servo streams in real time
pytestmark = pytest.mark.realtime


# no output for this long [s]: the command is stuck (a loaded machine only slows it)
STALLED = 120.0


@pytest.fixture
def run(cli):
    """The shared ``cli`` fixture (tests/conftest.py) under this file's name."""
    return cli


def test_a_marker_leaving_the_view_is_dead_reckoned_then_stops_the_run(run, tmp_path):
    (tmp_path / "line.csv").write_text("x,y\n0,0\n3,0\n")
    # the camera sees x up to 1.1 m: the robot starts at its edge and drives out of it.
    # A boundary without the marker is known as soon as a later frame arrives without it;
    # the camera timeout only bounds the wait for frames, so a loaded machine (the world's
    # frames late) gets a generous one and the test takes no longer for it
    world = World(tmp_path, "--start", "0.85,0,0")
    try:
        code, out, err = run("servo", "follow", "line.csv", "--port", world.port,
                             "--camera", world.camera, "--calibration", world.cam,
                             "--max-turn", "0.1", "--turn-step", "0.1", "--settle", "0.2",
                             "--camera-timeout", "30", "--out", "f.csv", "--json", "f.json")
        wcode, _, werr = world.finish()
    finally:
        world.kill()
    assert code == 1
    warned = [ln for ln in err.splitlines() if ln.startswith("warning: cycle")]
    # each boundary without the marker is dead-reckoned; the second in a row (--max-lost
    # 2) ends the run
    assert len(warned) == 2 and all("dead-reckoned on the model" in w for w in warned), err
    lines = [ln for ln in err.splitlines() if ln.startswith("rollerblader")]
    assert len(lines) == 1 and "not seen at 2 cycle boundaries in a row" in lines[0], err
    assert "servos ramped to the safe pose" in lines[0]
    assert not (tmp_path / "f.csv").exists() and not (tmp_path / "f.json").exists()
    assert wcode == 0, werr
    frames = world.frames()
    assert len(frames) > 40 and (frames[-1] == safe_counts()).all()  # back at the safe pose


def test_ctrl_c_during_the_run_ramps_to_the_safe_pose(tmp_path):
    (tmp_path / "line.csv").write_text("x,y\n0,0\n3,0\n")
    world = World(tmp_path)
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "rollerblader.cli.main", "servo", "follow", "line.csv",
             "--port", world.port, "--camera", world.camera, "--calibration", world.cam,
             "--max-turn", "0.1", "--turn-step", "0.1", "--cycles", "20", "--out", "f.csv"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path,
            env={**os.environ, "MPLBACKEND": "Agg"})
        # waited for as long as the command shows progress (its gait making and ramp in,
        # slower on a loaded machine, print lines on stderr): stalled, not merely slow
        seen, said = b"", b""
        last = time.monotonic()
        while b"cycle 1:" not in seen and time.monotonic() - last < STALLED:
            r, _, _ = select.select([proc.stdout, proc.stderr], [], [], 0.5)
            for stream in r:
                chunk = os.read(stream.fileno(), 4096)
                if chunk:
                    last = time.monotonic()
                    if stream is proc.stdout:
                        seen += chunk
                    else:
                        said += chunk
            if proc.poll() is not None:
                break
        assert b"cycle 1:" in seen, seen + said
        time.sleep(0.4)  # into the next cycle
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
        wcode, _, werr = world.finish()
    finally:
        world.kill()
    assert proc.returncode == 130, err
    msg = err.decode().strip().splitlines()[-1]
    assert msg.startswith("rollerblader servo follow: SIGINT") and "nothing written" in msg
    assert not (tmp_path / "f.csv").exists()
    frames = world.frames()
    assert (frames[-1] == safe_counts()).all()


@pytest.mark.parametrize("argv, field", [
    (["line.csv", "--camera", "ftp://127.0.0.1:1/"], "--camera"),
    (["line.csv", "--camera", "0", "--max-turn", "0"], "--max-turn"),
    (["line.csv", "--camera", "0", "--rate", "80"], "rate"),
    (["--camera", "0"], "path"),
])
def test_bad_flags_one_line_exit_2(run, tmp_path, argv, field):
    (tmp_path / "line.csv").write_text("x,y\n0,0\n3,0\n")
    Calibration.pinhole((320, 240), view_width=1.6).to_json(tmp_path / "cam.json")
    code, out, err = run("servo", "follow", *argv, "--port", "socket://127.0.0.1:9",
                         "--calibration", "cam.json")
    assert code == 2
    assert err.count("\n") == 1 and field in err, err


def test_world_refuses_a_non_loopback_address_in_one_line(run):
    code, out, err = run("servo", "emulate", "--world", "--listen", "0.0.0.0:0")
    assert code == 2 and err.count("\n") == 1 and "loopback" in err
    code, out, err = run("servo", "emulate", "--world", "--listen", "127.0.0.1:0",
                         "--leg-gain", "3,1")
    assert code == 2 and err.count("\n") == 1 and "--leg-gain" in err
