"""Helpers for the hardware-in-the-loop tests: a world in its own process, found by the
ports it prints."""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from rollerblader.hardware.emulator import read_records, received_counts
from rollerblader.hardware.playback import Rig, pose_servo

# Most wait for a world to print its ports [s]: the import and the kernels' load, which a
# loaded machine slows (the wait ends as soon as they are printed, or the process ends).
STARTUP = 300.0


class World:
    """``rollerblader servo emulate --world ...`` as a subprocess."""

    def __init__(self, tmp: Path, *args: str, name: str = "world"):
        self.tmp = tmp
        self.cam = tmp / f"{name}-camera.json"
        self.truth = tmp / f"{name}-truth.csv"
        self.received = tmp / f"{name}-received.csv"
        cmd = [sys.executable, "-m", "rollerblader.cli.main", "servo", "emulate", "--world",
               "--listen", "127.0.0.1:0", "--once", "--duration", "240",
               "--camera-calibration-out", str(self.cam), "--truth", str(self.truth),
               "--csv", str(self.received), *args]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     cwd=tmp, env={**os.environ, "MPLBACKEND": "Agg"})
        self.lines: list[str] = []
        deadline = time.monotonic() + STARTUP
        self.port = self.camera = None
        buf = b""
        while time.monotonic() < deadline and (self.port is None or self.camera is None):
            r, _, _ = select.select([self.proc.stdout], [], [], 0.5)
            if not r:
                if self.proc.poll() is not None:
                    break
                continue
            chunk = os.read(self.proc.stdout.fileno(), 4096)
            if not chunk:
                break
            buf += chunk
            *done, buf = buf.split(b"\n")
            for raw in done:
                self._line(raw.decode() + "\n")
        if self.port is None or self.camera is None:
            self.proc.kill()
            raise RuntimeError("the world did not start: " + "".join(self.lines)
                               + self.proc.stderr.read().decode())
        self._rest = buf

    def _line(self, line: str) -> None:
        self.lines.append(line)
        m = re.search(r"--port (socket://127\.0\.0\.1:\d+)", line)
        if m:
            self.port = m.group(1)
        m = re.search(r"camera: (http://127\.0\.0\.1:\d+/)", line)
        if m:
            self.camera = m.group(1)

    def finish(self, timeout: float = 300.0) -> tuple[int, str, str]:
        """Wait for the world to stop by itself (--once: after the client went)."""
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGINT)
            out, err = self.proc.communicate(timeout=20)
        text = "".join(self.lines) + self._rest.decode() + out.decode()
        return self.proc.returncode, text, err.decode()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate()

    def truth_rows(self) -> np.ndarray:
        """The simulated robot's motion: columns t,x,y,theta,gamma1,d1,gamma2,d2."""
        return np.loadtxt(self.truth, delimiter=",", skiprows=1).reshape(-1, 8)

    def frames(self) -> np.ndarray:
        """The frames the emulator received (m, 6), in servo order."""
        return received_counts(read_records(self.received), Rig().calibration.channels)


def safe_counts() -> np.ndarray:
    """The safe pose's position counts (6,), from the rig."""
    rig = Rig()
    return pose_servo(rig, rig.pose("safe"))[2]
