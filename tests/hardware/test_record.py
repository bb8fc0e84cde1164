"""``servo play --record``: the frames actually sent, as they are sent, through a real
socket to the emulator (issue 8, item 6): a whole run, a Ctrl-C mid-stream with its abort
ramp, a killed process (the file so far is valid), an unreachable port (no file)."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys

import numpy as np
import pytest

from rollerblader.cli.main import main
from rollerblader.gaits import get_gait
from rollerblader.hardware import PlaybackOptions, plan_playback
from rollerblader.hardware.emulator import Emulator, received_counts
from rollerblader.hardware.playback import pose_servo

TIMEOUT = 20.0
QUICK = ["--settle", "0.1", "--safe-speed", "200"]
CHANNELS = (0, 1, 2, 3, 4, 5)
COUNT_COLUMNS = [f"{n}_count" for n in ("left1", "left2", "left3", "right1", "right2",
                                         "right3")]


@pytest.fixture
def emulator():
    with Emulator() as em:
        em.listen_tcp("127.0.0.1", 0)
        yield em


def port(em) -> str:
    host, p = em.address
    return f"socket://{host}:{p}"


def read_rows(path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def counts_of(rows) -> np.ndarray:
    return np.array([[int(r[c]) for c in COUNT_COLUMNS] for r in rows])


def play_in_a_process(em, record, cycles: int = 3) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "rollerblader.cli.main", "servo", "play", "symmetric",
         "--cycles", str(cycles), "--port", port(em), "--record", str(record)] + QUICK,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.realtime
def test_a_whole_run_records_exactly_the_frames_the_controller_received(
        capsys, emulator, tmp_path, rig):
    rec = tmp_path / "sent.csv"
    assert main(["servo", "play", "asymmetric", "--port", port(emulator), "--record",
                 str(rec)] + QUICK) == 0
    assert f"wrote {rec} (the frames as sent)" in capsys.readouterr().out
    assert emulator.wait_disconnect(TIMEOUT)
    rows = read_rows(rec)
    got = received_counts(emulator.snapshot(), CHANNELS)
    # frames skipped under load are in neither; every frame received is in the record
    assert np.array_equal(counts_of(rows), got)
    plan = plan_playback(get_gait("asymmetric"), rig,
                         PlaybackOptions(settle=0.1, safe_speed=np.radians(200.0)))
    k = np.array([int(r["plan_frame"]) for r in rows]) - 1
    assert np.all(np.diff(k) >= 1) and k[-1] == len(plan) - 1   # in order, last sent
    assert np.array_equal(counts_of(rows), plan.counts[k])
    assert [r["phase"] for r in rows] == list(plan.phase[k])
    t, sent = (np.array([float(r[c]) for r in rows]) for c in ("t_s", "sent_s"))
    assert t == pytest.approx(k / plan.rate, abs=1e-6)           # due times of the plan
    assert np.all(sent >= t - 1e-6) and np.all(np.diff(sent) > 0)
    # the angle columns are the calibration's angles of the counts sent
    ang = np.array([[float(r[c.replace("_count", "_deg")]) for c in COUNT_COLUMNS]
                    for r in rows])
    assert ang == pytest.approx(np.degrees(rig.calibration.to_angles(counts_of(rows))),
                                abs=1e-4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sent.csv"]


@pytest.mark.realtime
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_mid_stream_records_the_frames_sent_and_the_abort_ramp(emulator, tmp_path,
                                                                       rig, sig):
    rec = tmp_path / "sent.csv"
    proc = play_in_a_process(emulator, rec)
    assert emulator.wait_for(6 * 60, TIMEOUT)    # well into the gait (settle 4, ramp 20)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 130, err
    assert emulator.wait_disconnect(TIMEOUT)
    rows = read_rows(rec)
    got = received_counts(emulator.snapshot(), CHANNELS)
    assert np.array_equal(counts_of(rows), got)
    phases = [r["phase"] for r in rows]
    n_abort = phases.count("abort")
    assert n_abort > 0 and phases[-n_abort:] == ["abort"] * n_abort   # the ramp, last
    assert f"{sig.name} at t=" in err
    assert f"ramped to pose 'safe' in {n_abort} frames" in err
    assert all(r["plan_frame"] == "" for r in rows[-n_abort:])
    _, _, safe = pose_servo(rig, rig.pose("safe"))
    assert np.array_equal(counts_of(rows)[-1], safe)
    # no frame that was never sent: three cycles would be 4 + 20 + 120 + 20 + 20 frames
    assert len(rows) - n_abort < 4 + 20 + 120
    assert "gait" in phases[:-n_abort] and "ramp-out" not in phases
    assert f"wrote {rec}" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sent.csv"]


@pytest.mark.realtime
def test_a_killed_run_leaves_a_valid_record_of_what_was_sent_so_far(emulator, tmp_path):
    rec = tmp_path / "sent.csv"
    proc = play_in_a_process(emulator, rec)
    assert emulator.wait_for(6 * 40, TIMEOUT)
    proc.kill()                              # no chance to finish or rename anything
    proc.communicate(timeout=TIMEOUT)
    assert emulator.wait_disconnect(TIMEOUT)
    assert not rec.exists()
    (partial,) = list(tmp_path.iterdir())    # the temporary file beside it
    assert partial.name.startswith(".sent.") and partial.suffix == ".csv"
    rows = read_rows(partial)
    got = received_counts(emulator.snapshot(), CHANNELS)
    assert len(rows) >= 39                 # 40 frames arrived; the 40th may be unrecorded
    # flushed per frame: every line whole; what arrived is what was recorded, maybe but
    # the one frame being written when the process died
    assert all(None not in r.values() and len(r) == 18 for r in rows)
    assert len(got) - 1 <= len(rows) <= len(got) + 1
    n = min(len(rows), len(got))
    assert np.array_equal(counts_of(rows)[:n], got[:n])


def test_an_unreachable_port_leaves_no_record(capsys, tmp_path):
    rec = tmp_path / "sent.csv"
    code = main(["servo", "play", "symmetric", "--port", "socket://127.0.0.1:1",
                 "--record", str(rec)] + QUICK)
    _, err = capsys.readouterr()
    assert code == 2 and "cannot open port" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.realtime
def test_a_dropped_link_records_the_frames_sent_before_it_dropped(capsys, tmp_path):
    rec = tmp_path / "sent.csv"
    with Emulator(close_after_bytes=18 * 25) as em:
        em.listen_tcp("127.0.0.1", 0)
        code = main(["servo", "play", "symmetric", "--port", port(em), "--record",
                     str(rec)] + QUICK)
        got = received_counts(em.snapshot(), CHANNELS)
    _, err = capsys.readouterr()
    assert code == 1
    sent = int(err.split("connection lost after ")[1].split()[0])
    rows = read_rows(rec)
    assert len(rows) == sent >= 25
    assert np.array_equal(counts_of(rows)[:25], got[:25])


@pytest.mark.parametrize("argv, message", [
    (["--dry-run", "--record", "x.csv"], "--record: got 'x.csv', expected no --dry-run"),
    (["--record", "x.txt"], "--record: got 'x.txt', expected a file name ending in .csv"),
    (["--record", "/nonexistent/x.csv"], "a path in an existing folder"),
])
def test_bad_record_options_are_refused_before_anything_is_sent(capsys, emulator, tmp_path,
                                                                 monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code = main(["servo", "play", "symmetric", "--port", port(emulator)] + argv)
    _, err = capsys.readouterr()
    assert code == 2 and message in err and err.count("\n") == 1
    assert emulator.connections == 0 and list(tmp_path.iterdir()) == []
