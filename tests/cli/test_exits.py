"""Nothing is ever emptied or half-written: every command with outputs, after each kind of
exit (normal, error, Ctrl-C, SIGTERM), leaves each output either whole and readable (read
back here), or, when it failed, exactly what was there before (no output, no empty file,
no temporary file).

In-process, the error, Ctrl-C and SIGTERM are raised at the last moment of the work, when
every output has been written to its temporary file (the most there is to clean up):
:class:`~rollerblader._validation.RollerbladerError` (exit 2), ``KeyboardInterrupt`` (130)
and the SIGTERM handler's :class:`~rollerblader.cli.main.Terminated` (143). The commands
that catch the signals themselves (``servo emulate``, with and without ``--world``, and
``servo play --record``) get real signals in a subprocess; the real SIGTERM of the other
commands is tests/cli/test_sigterm.py's.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest
from cli_helpers import files

from rollerblader._io import Outputs
from rollerblader._validation import RollerbladerError
from rollerblader.cli.main import Terminated

PREVIOUS = b"what was there before\n"


# -- readers: each output read back as its user's program would -----------------------------
def read_csv(path: Path, least: int = 1) -> None:
    """A header, at least ``least`` rows, and every row as long as the header."""
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    assert len(rows) >= 1 + least, f"{path.name}: {len(rows) - 1} rows"
    assert all(len(r) == len(rows[0]) for r in rows), f"{path.name}: a row cut short"


def read_json(path: Path) -> None:
    assert json.loads(path.read_text())


def read_toml(path: Path) -> None:
    assert tomllib.loads(path.read_text())


def read_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data.endswith(b"IEND\xaeB`\x82"), path.name


def read_camera_calibration(path: Path) -> None:
    from rollerblader.tracking.calibration import Calibration

    Calibration.from_json(path).floor_to_image([0.0, 0.0])


def read_video(path: Path) -> None:
    cv2 = pytest.importorskip("cv2")
    cap = cv2.VideoCapture(str(path))
    try:
        ok, frame = cap.read()
    finally:
        cap.release()
    assert ok and frame.size, path.name


READERS = {"lost.csv": lambda p: read_csv(p, least=0),  # no frame lost: the header only
           ".csv": read_csv, ".json": read_json, ".toml": read_toml, ".png": read_png,
           ".mp4": read_video}


# -- the commands, with their inputs and every output they can write ---------------------------
def _path_csv(tmp: Path) -> None:
    (tmp / "path.csv").write_text("x,y\n0,0\n0.3,0\n")


def _script(tmp: Path) -> None:
    (tmp / "script.csv").write_text("t,v,omega\n0,0.1,0\n1,,,\n")


def _experiment(tmp: Path) -> None:
    from rollerblader.cli.main import main

    assert main(["simulate", "symmetric", "--cycles", "2", "--rate", "20", "--out",
                 str(tmp / "exp.csv"), "--quiet"]) == 0


def _demo_video(tmp: Path) -> None:
    pytest.importorskip("cv2")
    from rollerblader.cli.main import main

    assert main(["render", "demo:circle", "--demo-duration", "0.5", "--out",
                 str(tmp / "in.mp4"), "--calibration-out", str(tmp / "in.json"),
                 "--truth", str(tmp / "in-truth.csv"), "--no-progress"]) == 0


def _two_runs(tmp: Path) -> None:
    from rollerblader.tracking import demo_trajectory

    demo_trajectory("circle", duration=2.0).to_csv(tmp / "sim.csv")
    demo_trajectory("circle", duration=2.0).to_csv(tmp / "exp.csv")


COMMANDS = {
    "simulate": (None, ["simulate", "symmetric", "--cycles", "0.5", "--rate", "20", "--out",
                        "o.csv", "--json", "o.json", "--plot", "o.png", "--gait-plot",
                        "g.png"]),
    "simulate-steering": (None, ["simulate", "steer-sideways", "--cycles", "0.25", "--rate",
                                 "20", "--out", "o.csv", "--json", "o.json"]),
    "connection": (None, ["connection", "--vary", "gamma1,gamma2", "--at",
                          "d1=0.345,d2=0.345", "--range=-0.4:0.4,-0.4:0.4", "--grid", "5",
                          "--out", "o.png", "--json", "o.json"]),
    "servo-check": (None, ["servo", "check", "gait1", "--plot", "o.png"]),
    "plan": (None, ["plan", "--to", "0.3,0,0", "--out", "o.toml", "--plot", "o.png"]),
    "follow": (_path_csv, ["follow", "path.csv", "--cycles", "3", "--out", "o.csv", "--plot",
                           "o.png", "--json", "o.json"]),
    "teleop": (_script, ["teleop", "--script", "script.csv", "--duration", "2", "--out",
                         "o.csv", "--json", "o.json"]),
    "fit": (_experiment, ["fit", "exp.csv", "--gait", "symmetric", "--params", "leg_gain",
                          "--max-iterations", "3", "--out", "o.toml", "--plot", "o.png",
                          "--json", "o.json", "--no-progress"]),
    "calibrate": (None, ["calibrate", "--scale", "250", "--origin", "320,240", "--out",
                         "o.json"]),
    "render": (None, ["render", "demo:circle", "--demo-duration", "0.5", "--out", "o.mp4",
                      "--calibration-out", "o.json", "--truth", "o.csv", "--no-progress"]),
    "track": (_demo_video, ["track", "in.mp4", "--calibration", "in.json", "--out", "o.csv",
                            "--plot", "o.png", "--lost", "lost.csv", "--no-progress"]),
    "compare": (_two_runs, ["compare", "sim.csv", "exp.csv", "--json", "o.json", "--plot",
                            "o.png", "--aligned", "o.csv"]),
}
NEEDS_CV2 = {"render", "track"}


def _outputs(argv: list[str]) -> list[str]:
    """The output files of ``argv``: the values of its output flags."""
    flags = {"--out", "--json", "--plot", "--gait-plot", "--calibration-out", "--truth",
             "--lost", "--aligned"}
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a in flags]


def _prepare(name: str, tmp: Path) -> tuple[list[str], list[str]]:
    if name in NEEDS_CV2:
        pytest.importorskip("cv2")
    setup, argv = COMMANDS[name]
    if setup is not None:
        setup(tmp)
    return argv, _outputs(argv)


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_normal_exit_leaves_every_output_whole(cli, tmp_path, name):
    argv, outputs = _prepare(name, tmp_path)
    before = set(files(tmp_path))
    code, _, err = cli(*argv)
    assert code == 0, err
    assert set(files(tmp_path)) - before == set(outputs)  # and no temporary file
    for out in outputs:
        READERS.get(out, READERS[Path(out).suffix])(tmp_path / out)


EXITS = {"error": (lambda: RollerbladerError("a failure at the last moment"), 2),
         "ctrl-c": (KeyboardInterrupt, 130),
         "sigterm": (Terminated, 143)}


@pytest.mark.parametrize("kind", sorted(EXITS))
@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_failed_exit_leaves_every_output_as_it_was(cli, tmp_path, monkeypatch, name, kind):
    argv, outputs = _prepare(name, tmp_path)
    for out in outputs:  # a user's earlier files of these names: kept, byte for byte
        (tmp_path / out).write_bytes(PREVIOUS)
    before = files(tmp_path)
    make, status = EXITS[kind]
    written = []

    def fail(self):
        written.extend(o.temp for o in self._items if o.temp is not None)
        assert all(p.stat().st_size > 0 for p in written)  # the work wrote each of them
        raise make()

    monkeypatch.setattr(Outputs, "finish", fail)
    code, _, err = cli(*argv)
    assert code == status, err
    assert len(written) == len(outputs)
    assert files(tmp_path) == before  # no temporary file left
    for out in outputs:
        assert (tmp_path / out).read_bytes() == PREVIOUS


# -- the commands that catch the signals themselves: real signals, in a subprocess ----------
def _start(argv: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", *argv], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "MPLBACKEND": "Agg"})


def _wait_for(proc: subprocess.Popen, text: str, timeout: float = 180.0) -> list[str]:
    """The lines the process printed up to the one holding ``text``."""
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if text in line:
            return lines
    proc.kill()
    raise AssertionError(f"never printed {text!r}: " + "".join(lines) + proc.stderr.read())


WORLD = ["servo", "emulate", "--world", "--listen", "127.0.0.1:0", "--camera-calibration-out",
         "c1.json", "--truth", "truth.csv", "--csv", "rx.csv", "--plot", "rx.png"]
EMULATOR = ["servo", "emulate", "--listen", "127.0.0.1:0", "--csv", "rx.csv", "--plot",
            "rx.png"]


@pytest.mark.realtime
@pytest.mark.parametrize("how", ["duration", "SIGINT", "SIGTERM"])
@pytest.mark.parametrize("base, ready", [(WORLD, "stops after"), (EMULATOR, "listening on")],
                         ids=["world", "emulator"])
def test_the_emulators_outputs_are_whole_after_each_stop(tmp_path, base, ready, how):
    """The world's camera calibration, written at the start for ``servo follow`` to read
    meanwhile, is still the whole file at the end (it was once an empty placeholder
    renamed over it), and what was received is written, whatever stopped the emulator."""
    (tmp_path / "c1.json").write_bytes(PREVIOUS)  # an older calibration: replaced, whole
    proc = _start(base + ["--duration", "3" if how == "duration" else "600"], tmp_path)
    try:
        _wait_for(proc, ready)
        if base is WORLD:  # written once the camera is up, while the world runs
            read_camera_calibration(tmp_path / "c1.json")
        if how != "duration":
            proc.send_signal(getattr(signal, how))
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == (0 if how == "duration" else 130), err
    outputs = [o for o in ("c1.json", "truth.csv", "rx.csv", "rx.png") if o in base]
    assert files(tmp_path) == sorted(outputs + ([] if base is WORLD else ["c1.json"]))
    if base is WORLD:
        read_camera_calibration(tmp_path / "c1.json")
        read_csv(tmp_path / "truth.csv")
    else:
        assert (tmp_path / "c1.json").read_bytes() == PREVIOUS
    # nothing was sent: the received CSV is its header, the plot says so
    assert (tmp_path / "rx.csv").read_text().startswith("t_s,servo,position")
    read_png(tmp_path / "rx.png")


@pytest.mark.parametrize("base", [WORLD, EMULATOR], ids=["world", "emulator"])
def test_an_emulator_refused_at_the_start_leaves_the_files_as_they_were(cli, tmp_path, base):
    for out in ("c1.json", "truth.csv", "rx.csv", "rx.png"):
        (tmp_path / out).write_bytes(PREVIOUS)
    code, _, err = cli(*base, "--duration", "-1")
    assert code == 2 and "--duration: got -1" in err, err
    assert files(tmp_path) == ["c1.json", "rx.csv", "rx.png", "truth.csv"]
    assert all((tmp_path / f).read_bytes() == PREVIOUS for f in files(tmp_path))


@pytest.mark.realtime
def test_a_play_record_is_whole_after_a_normal_end_and_after_sigterm(tmp_path):
    from rollerblader.hardware.emulator import Emulator

    for how in ("normal", "SIGTERM"):
        record = tmp_path / f"{how}.csv"
        record.write_bytes(PREVIOUS)
        with Emulator() as em:
            host, port = em.listen_tcp("127.0.0.1", 0)
            proc = _start(["servo", "play", "gait1", "--cycles", "1", "--port",
                           f"socket://{host}:{port}", "--record", record.name], tmp_path)
            try:
                _wait_for(proc, "streaming to")
                if how == "SIGTERM":
                    deadline = time.monotonic() + 60
                    while not em.records and time.monotonic() < deadline:
                        time.sleep(0.05)
                    proc.send_signal(signal.SIGTERM)
                _, err = proc.communicate(timeout=120)
            finally:
                if proc.poll() is None:
                    proc.kill()
        assert proc.returncode == (0 if how == "normal" else 130), err
        read_csv(record)
    assert files(tmp_path) == ["SIGTERM.csv", "normal.csv"]
