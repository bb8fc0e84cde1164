"""Sequences through the commands: ``rollerblader simulate SEQ.toml`` reports each
segment, a bad join exits 2 in one line, ``servo check`` and ``servo play`` (to the
emulator over a real socket) take a sequence like any gait."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rollerblader import Robot
from rollerblader.gaits import get_gait, load_gait
from rollerblader.hardware import PlaybackOptions, Rig, plan_playback
from rollerblader.hardware.emulator import Emulator, received_counts
from rollerblader.simulation import simulate

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "gaits" / "roll-and-stop.toml"
ROLL_AND_STOP = EXAMPLE.read_text()  # gait2 x 5, coast x 3, brake x 1


@pytest.fixture
def run(cli):
    """The shared ``cli`` fixture (tests/conftest.py) under this file's name."""
    return cli


def test_simulate_a_sequence_file_reports_each_segment(run, tmp_path):
    (tmp_path / "seq.toml").write_text(ROLL_AND_STOP)
    code, out, err = run("simulate", "seq.toml", "--json", "out.json")
    assert code == 0, err
    assert "gait roll-and-stop (reduced formulation), 1 cycle(s) of 9 s" in out
    lines = [ln for ln in out.splitlines() if ln.startswith("segment[")]
    assert [ln.split()[1] for ln in lines] == ["gait2", "coast", "brake"]
    s = json.loads((tmp_path / "out.json").read_text())
    segs = s["segments"]
    assert [(g["index"], g["gait"], g["cycles"], g["t_start"], g["t_end"]) for g in segs] == [
        (0, "gait2", 5, 0.0, 5.0), (1, "coast", 3, 5.0, 8.0), (2, "brake", 1, 8.0, 9.0)]
    alone = simulate(Robot(), get_gait("gait2"), cycles=5).q[-1, :3]
    d0 = segs[0]["displacement"]
    assert np.abs(np.array([d0["x"], d0["y"], d0["theta"]]) - alone).max() < 1e-9
    total = np.sum([[g["displacement"][k] for k in ("x", "y", "theta")] for g in segs], 0)
    fp = s["final_pose"]
    assert np.abs(total - [fp["x"], fp["y"], fp["theta"]]).max() < 1e-12
    assert s["energy"]["final"] < 1e-20  # braked
    # a plain gait's summary has no segments key
    code, _, _ = run("simulate", "gait2", "--json", "plain.json", "--quiet")
    assert code == 0 and "segments" not in json.loads((tmp_path / "plain.json").read_text())


def test_simulate_refuses_a_sequence_with_a_jump_in_one_line(run, tmp_path):
    (tmp_path / "jump.toml").write_text(ROLL_AND_STOP.replace('gait = "coast"',
                                                              'gait = "symmetric"'))
    code, out, err = run("simulate", "jump.toml")
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert err.startswith("rollerblader simulate: error: gait file 'jump.toml': segment[1]: got "
                          "'symmetric starting at gamma1 = 0 rad")
    assert "an infinite shape velocity" in err
    assert [p.name for p in tmp_path.iterdir()] == ["jump.toml"]
    # a brake where both legs are near gamma = 0 cannot be placed: named too
    (tmp_path / "nobrake.toml").write_text('[[segment]]\ngait = "symmetric"\ncycles = 1\n\n'
                                           '[[segment]]\ngait = "brake"\ncycles = 1\n')
    code, _, err = run("simulate", "nobrake.toml")
    assert code == 2 and "gait file 'nobrake.toml': segment[1].brake.shape: got" in err


def test_servo_check_accepts_a_sequence(run, tmp_path):
    (tmp_path / "seq.toml").write_text(ROLL_AND_STOP)
    code, out, err = run("servo", "check", "seq.toml")
    assert code == 0, err
    assert "gait 'roll-and-stop': period 9 s" in out and "OK: playable" in out


def test_servo_play_streams_a_sequence_to_the_emulator(run, tmp_path):
    (tmp_path / "short.toml").write_text(
        '[[segment]]\ngait = "coast"\ncycles = 1\n\n[[segment]]\ngait = "brake"\n'
        'cycles = 1\n')
    seq = load_gait(tmp_path / "short.toml")
    planned = plan_playback(seq, Rig.load(), PlaybackOptions(
        settle=0.1, safe_speed=np.radians(200.0))).counts
    with Emulator() as em:
        em.listen_tcp("127.0.0.1", 0)
        host, port = em.address
        code, out, err = run("servo", "play", "short.toml", "--port",
                             f"socket://{host}:{port}", "--settle", "0.1",
                             "--safe-speed", "200")
        assert code == 0, err
        em.wait_for(6 * len(planned), 5.0)
        got = received_counts(em.snapshot(), (0, 1, 2, 3, 4, 5))
    assert "done:" in out
    # a loaded machine may skip late frames (never the last); those that arrive are the
    # planned ones, in order
    assert len(got) >= 0.8 * len(planned)
    k = 0
    for frame in got:
        while k < len(planned) and not (planned[k] == frame).all():
            k += 1
        assert k < len(planned)
        k += 1
    assert (got[-1] == planned[-1]).all()
