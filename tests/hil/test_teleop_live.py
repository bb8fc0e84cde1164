"""``rollerblader teleop --port URL`` at the keyboard, in a real pseudo-terminal (curses),
streaming each cycle's gait to the emulator's real socket as it is chosen."""

from __future__ import annotations

import json
import math
import os
import pty
import select
import subprocess
import sys
import time

import numpy as np
import pytest

from rollerblader.control.defaults import default_family
from rollerblader.hardware.emulator import Emulator, received_counts
from rollerblader.hardware.playback import Rig, pose_servo, ramp
from rollerblader.hardware.poses import Pose

# hardware in the loop: a world, its camera and servo streams in real time
pytestmark = pytest.mark.realtime

# no packet for this long [s]: the stream has stopped (not merely slowed by the load)
STALLED = 30.0
STARTUP = 300.0  # most wait for the view [s] (the import and kernels, slower under load)


def _read(fd, until: float, marker: bytes | None = None) -> bytes:
    out = b""
    while time.monotonic() < until and not (marker and marker in out):
        r, _, _ = select.select([fd], [], [], 0.1)
        if r:
            try:
                chunk = os.read(fd, 4096)
            except OSError:
                break
            if not chunk:
                break
            out += chunk
    return out


def test_keyboard_streams_each_cycle_live_to_the_servos(tmp_path):
    rig = Rig()
    emu = Emulator(rig.calibration.channels)
    host, port = emu.listen_tcp("127.0.0.1", 0, once=True)
    rep = tmp_path / "t.json"
    master, slave = pty.openpty()
    env = {**os.environ, "TERM": "xterm", "COLUMNS": "80", "LINES": "30"}
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", "teleop",
                             "--port", f"socket://{host}:{port}", "--json", str(rep)],
                            stdin=slave, stdout=slave, stderr=slave, env=env, cwd=tmp_path,
                            close_fds=True)
    os.close(slave)
    try:
        screen = _read(master, time.monotonic() + STARTUP, b"q quit")
        assert b"rollerblader teleop" in screen
        for _ in range(3):  # up arrow, held
            os.write(master, b"\x1bOA")
            time.sleep(0.3)
        # the ramp in, then cycles streamed while the view updates; waited for as long
        # as packets keep arriving (a loaded machine is slower, not stuck)
        enough = 6 * (40 + 40 + 2 * 40)  # packets: settle, the ramp in, two cycles
        got, last_progress = 0, time.monotonic()
        while got < enough and time.monotonic() - last_progress < STALLED:
            screen += _read(master, time.monotonic() + 0.5)
            if len(emu.snapshot()) > got:
                got, last_progress = len(emu.snapshot()), time.monotonic()
        sent_during = len(emu.snapshot())
        os.write(master, b"q")
        screen += _read(master, time.monotonic() + 20.0)
        assert proc.wait(timeout=30) == 0, screen[-2000:]
        assert emu.wait_disconnect(10.0)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
        emu.close()
    assert b"drive" in screen
    d = json.loads(rep.read_text())
    n = d["cycles"]
    assert n >= 2 and any(c["key"] == "drive" for c in d["per_cycle"])
    # live: the cycles were on the line while the run went on, not after it
    assert sent_during >= enough
    frames = received_counts(emu.snapshot(), rig.calibration.channels)
    s = default_family().join.shape
    join = np.array([[s[0], s[1], 0.0], [s[2], s[3], 0.0]])
    safe = rig.pose("safe").task
    n_in = len(ramp(rig.leg, safe, join, math.radians(60.0), rig.lift.clearance,
                    "in").frames(rig.leg, 40.0)[1])
    n_out = len(ramp(rig.leg, join, safe, math.radians(60.0), rig.lift.clearance,
                     "out").frames(rig.leg, 40.0)[1])
    # what arrived is what the streamer says it sent, and the plan less what it skipped
    # (frames whose time had passed on a loaded machine are skipped, never sent late)
    streamed = d["servos"]
    assert len(frames) == streamed["frames_sent"]
    assert streamed["frames_sent"] + streamed["frames_skipped"] == \
        40 + n_in + 40 * n + n_out + 20
    safe_counts = pose_servo(rig, rig.pose("safe"))[2]
    join_counts = pose_servo(rig, Pose("join", tuple(join[0]), tuple(join[1])))[2]
    assert (frames[0] == safe_counts).all() and (frames[-1] == safe_counts).all()
    if not streamed["frames_skipped"]:  # the frames are where the plan puts them
        ends = frames[40 + n_in - 1:40 + n_in + 40 * n:40]  # every cycle ends at the join
        assert len(ends) == n + 1 and (ends == join_counts).all()
