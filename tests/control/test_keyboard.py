"""``rollerblader teleop`` at the keyboard, in a real pseudo-terminal."""

from __future__ import annotations

import json
import os
import pty
import select
import subprocess
import sys
import time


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


def test_keyboard_drives_shows_the_view_and_quits(tmp_path):
    rep = tmp_path / "t.json"
    master, slave = pty.openpty()
    env = {**os.environ, "TERM": "xterm", "COLUMNS": "80", "LINES": "30"}
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", "teleop",
                             "--json", str(rep)], stdin=slave, stdout=slave, stderr=slave,
                            env=env, cwd=tmp_path, close_fds=True)
    os.close(slave)
    try:
        # start-up: the view appears
        screen = _read(master, time.monotonic() + 60.0, b"q quit")
        assert b"rollerblader teleop" in screen
        for _ in range(3):  # up arrow (keypad mode: ESC O A), held: the terminal repeats it
            os.write(master, b"\x1bOA")
            time.sleep(0.3)
        screen += _read(master, time.monotonic() + 3.0)
        os.write(master, b"q")
        screen += _read(master, time.monotonic() + 10.0)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert b"drive" in screen  # the view shows the command (curses redraws what changed)
    d = json.loads(rep.read_text())
    drive = [c for c in d["per_cycle"] if c["key"] == "drive"]
    assert drive and abs(drive[0]["v_cmd"] - 0.15) < 1e-9
    assert abs(drive[0]["v"] - drive[0]["v_cmd"]) < 1e-6  # achieved = commanded
