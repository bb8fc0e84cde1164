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

    def written() -> int:
        return sum(f.stat().st_size for f in tmp_path.iterdir() if f.is_file())

    # wait until the run is well into its cycles (its hidden temporary CSV holds rows), so
    # that the signal lands in the simulation, not in the loading of the compiled kernels
    while time.monotonic() < deadline and written() < 50_000:
        time.sleep(0.05)
    assert written() >= 50_000, "the run never started writing"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
