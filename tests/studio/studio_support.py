"""Helpers of the studio tests: the real server (the ``rollerblader studio`` command in a
subprocess) and the Chromium Playwright drives."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "gaits"
URL_LINE = re.compile(r"at (http://\S+/) ")


def rollerblader_cmd() -> list[str]:
    return [sys.executable, "-m", "rollerblader.cli.main"]


def start_server(folder: Path, *extra: str) -> tuple[subprocess.Popen, str]:
    """``rollerblader studio --port 0 --dir folder`` in a subprocess; returns it and the
    URL it prints once it accepts connections."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(rollerblader_cmd() + ["studio", "--port", "0", "--dir",
                                                   str(folder), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 300  # a stale kernel cache is recompiled first
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        m = URL_LINE.search(line)
        if m:
            return proc, m.group(1)
    proc.kill()
    raise RuntimeError("studio did not start: " + proc.stderr.read())


def stop_server(proc: subprocess.Popen) -> tuple[int, str]:
    """Ctrl-C (SIGINT) the server; returns its exit status and stderr."""
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return proc.returncode, err
