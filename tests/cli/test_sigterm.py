"""SIGTERM unwinds like Ctrl-C: exit 143 and no output, not even a temporary file."""

import signal
import subprocess
import sys
import time


def test_sigterm_during_a_streamed_run_leaves_no_file(tmp_path):
    out = tmp_path / "run.csv"
    proc = subprocess.Popen(
        [sys.executable, "-m", "rollerblader.cli.main", "simulate", "gait2", "--cycles",
         "20000", "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    deadline = time.monotonic() + 120
    # wait until the run is writing its (hidden, temporary) CSV
    while time.monotonic() < deadline and not any(tmp_path.iterdir()):
        time.sleep(0.1)
    assert any(tmp_path.iterdir()), "the run never started writing"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
