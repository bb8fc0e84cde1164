"""``rollerblader teleop`` at the keyboard needs a terminal: without one (a pipe, a cron job,
a terminal curses does not know) it says so in one line and exits 2, before any work,
nothing on standard output (no escape codes) and no file written."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys
import time

from cli_helpers import files

SAYS = "rollerblader teleop: error: teleop at the keyboard needs a terminal"


def test_without_a_terminal_one_line_and_exit_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "rollerblader.cli.main", "teleop", "--out",
                           "t.csv", "--json", "t.json"], stdin=subprocess.DEVNULL,
                          capture_output=True, text=True, cwd=tmp_path, timeout=120,
                          env={**os.environ, "TERM": "xterm"})
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(SAYS), proc.stderr
    assert "standard input and output are not one" in lines[0] and "--script" in lines[0]
    assert files(tmp_path) == []


def test_in_process_with_output_captured_the_same_line(cli, tmp_path):
    code, out, err = cli("teleop", "--json", "t.json")
    assert code == 2 and out == ""
    assert err.strip().startswith(SAYS) and "not one" in err and err.count("\n") == 1
    assert files(tmp_path) == []


def test_a_terminal_curses_does_not_know_one_line_and_exit_2(tmp_path):
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", "teleop"],
                            stdin=slave, stdout=slave, stderr=slave, cwd=tmp_path,
                            env={**os.environ, "TERM": "no-such-terminal-xyz"},
                            close_fds=True)
    os.close(slave)
    out = b""
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            r, _, _ = select.select([master], [], [], 0.2)
            if r:
                try:
                    chunk = os.read(master, 4096)
                except OSError:  # the other end closed
                    break
                if not chunk:
                    break
                out += chunk
            elif proc.poll() is not None:
                break
        code = proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    text = out.decode(errors="replace")
    assert code == 2, text
    lines = text.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(SAYS) and "TERM" in lines[0], text
    assert "\x1b" not in text
