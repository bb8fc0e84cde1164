"""Progress of the long commands: on a terminal tqdm's bar; in a log or a pipe plain lines
(no carriage return), one every LINE_EVERY seconds of a job that runs that long and one at
its end; nothing for a short job."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rollerblader import _progress
from rollerblader._progress import progress_bar

CLI = Path(__file__).resolve().parents[2] / "src" / "rollerblader" / "cli"


@pytest.fixture
def every_update(monkeypatch):
    """A line at every update (as a job of LINE_EVERY seconds per step would print)."""
    monkeypatch.setattr(_progress, "LINE_EVERY", 0.0)


def test_not_a_terminal_plain_lines_with_the_count_and_a_last_one(capsys, every_update):
    with progress_bar(3, "follow", "cycle", show=None) as bar:
        for _ in range(3):
            bar.update(1)
    err = capsys.readouterr().err
    assert "\r" not in err
    assert [re.sub(r", \d+ s$", "", line) for line in err.splitlines()] == [
        "follow: 1/3 cycle", "follow: 2/3 cycle", "follow: 3/3 cycle",
        "follow: done, 3/3 cycle"]


def test_a_short_job_prints_nothing_and_no_bar_is_nothing(capsys):
    with progress_bar(3, "follow", "cycle", show=None) as bar:  # well under LINE_EVERY
        bar.update(3)
    with progress_bar(3, "follow", "cycle", show=False) as bar:
        bar.update(3)
    assert capsys.readouterr().err == ""


def test_an_iterable_is_counted_and_an_unknown_total_shown_as_a_count(capsys, every_update):
    assert list(progress_bar(2, "render", "frame", show=None, iterable="ab")) == ["a", "b"]
    bar = progress_bar(None, "fit", "sim", show=None)
    bar.update(1)
    bar.set_postfix_str("cost 0.1")
    bar.update(1)
    bar.close()
    lines = [re.sub(r", \d+ s\b", ", N s", line) for line in capsys.readouterr().err.splitlines()]
    assert lines[:3] == ["render: 1/2 frame, N s", "render: 2/2 frame, N s",
                         "render: done, 2/2 frame, N s"]
    assert lines[3:] == ["fit: 1 sim, N s", "fit: 2 sim, N s (cost 0.1)",
                         "fit: done, 2 sim, N s (cost 0.1)"]


def test_teleop_script_and_follow_say_each_cycle_in_a_log(cli, tmp_path, every_update):
    (tmp_path / "script.csv").write_text("t,v,omega\n0,0.1,0\n2,,,\n")
    code, out, err = cli("teleop", "--script", "script.csv", "--duration", "3")
    assert code == 0, err
    assert "\r" not in err and "teleop: 1/3 cycle" in err and "teleop: done, 3/3 cycle" in err
    assert "teleop: 3 cycles" in out
    (tmp_path / "path.csv").write_text("x,y\n0,0\n0.3,0\n")
    code, out, err = cli("follow", "path.csv", "--cycles", "3")
    assert code == 0, err
    assert "\r" not in err and "follow: 1/3 cycle" in err


def test_no_command_writes_a_carriage_return_itself():
    """Only tqdm, on a terminal, redraws a line: a command printing '\\r' would fill a log
    with them (servo follow's gait making did)."""
    for src in CLI.glob("*.py"):
        for k, line in enumerate(src.read_text().splitlines(), 1):
            assert not re.search(r"""print\(f?["']\\r""", line), f"{src.name}:{k}: {line}"


def test_synthesize_family_asks_for_progress_in_a_log_too(cli, tmp_path, monkeypatch):
    """Its members' count: a bar on a terminal, the plain lines above in a log (it once
    asked for no progress at all when standard error was not a terminal)."""
    from rollerblader.synthesis import gait_family

    asked = []

    class Stop(Exception):
        pass

    def synthesize_family(*args, progress=False, **kwargs):
        asked.append(progress)
        raise Stop

    monkeypatch.setattr(gait_family, "synthesize_family", synthesize_family)
    with pytest.raises(Stop):
        cli("synthesize-family", "--grid", "DX=0:0.2:2,DTHETA=0:0:1", "--out", "fam")
    assert asked == [None]  # None: progress_bar's terminal bar, or lines off a terminal
