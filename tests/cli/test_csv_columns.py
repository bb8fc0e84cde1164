"""Every documented CSV column is written: each command's CSV header is what docs/results.md
says (its tables parsed here), and ``simulate --out`` writes what ``SimResult.to_csv`` does
(the steering columns included, which the streamed CSV once left out)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results.md"
STEERING = ["delta1", "delta2", "delta1dot", "delta2dot"]


def _section() -> str:
    text = RESULTS.read_text()
    return text.split("## The CSV samples", 1)[1].split("\n## ", 1)[0]


def documented_header() -> list[str]:
    """The header line the doc gives "exactly"."""
    return re.search(r"```text\n([^\n]+)\n```", _section()).group(1).split(",")


def _table_rows(title: str) -> list[list[str]]:
    """The rows (cells) of the table whose header row begins with ``| title |``."""
    lines = _section().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {title} |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def documented_columns() -> list[str]:
    """Every column name in the table of columns, in the table's order."""
    return [n for row in _table_rows("column") for n in re.findall(r"`([^`]+)`", row[0])]


def expand(cell: str, header: list[str]) -> list[str]:
    """``a``–``b`` (the header from a to b) and single names, in order."""
    names: list[str] = []
    for a, b, single in re.findall(r"`([^`]+)`–`([^`]+)`|`([^`]+)`", cell):
        names += header[header.index(a):header.index(b) + 1] if a else [single]
    return names


def documented_commands() -> dict[str, list[str]]:
    """The table of each command's columns: its command cell -> the columns."""
    header = documented_header()
    return {row[0]: expand(row[1], header) for row in _table_rows("command")}


def test_the_table_of_columns_and_the_header_line_agree():
    header = documented_header()
    assert header[0] == "t" and header[-1] == "residual"
    assert sorted(documented_columns()) == sorted(header + STEERING)


def _follow(tmp: Path) -> list[str]:
    (tmp / "path.csv").write_text("x,y\n0,0\n0.3,0\n")
    return ["follow", "path.csv", "--cycles", "2", "--out", "o.csv"]


def _teleop(tmp: Path) -> list[str]:
    (tmp / "script.csv").write_text("t,v,omega\n0,0.1,0\n1,,,\n")
    return ["teleop", "--script", "script.csv", "--duration", "2", "--out", "o.csv"]


def _steering_robot(tmp: Path) -> list[str]:
    (tmp / "spin.toml").write_text("Ib = 1e-4\n")
    return ["simulate", "gait2", "--robot", "spin.toml", "--cycles", "0.25", "--rate",
            "20", "--out", "o.csv"]


def _steering_slip(tmp: Path) -> list[str]:
    (tmp / "slippy.toml").write_text("[robot]\nmu = 0.5\n")
    return ["simulate", "steer-sideways", "--robot", "slippy.toml", "--cycles", "0.25",
            "--rate", "20", "--out", "o.csv"]


def _mujoco(tmp: Path) -> list[str]:
    pytest.importorskip("mujoco")
    return ["simulate", "gait2", "--engine", "mujoco", "--cycles", "0.2", "--rate", "20",
            "--out", "o.csv", "--quiet"]


# each row of the doc's table -> the runs that show it (every row and every run is here)
RUNS = {
    "`simulate GAIT --out FILE.csv`":
        [lambda tmp: ["simulate", "gait1", "--cycles", "0.25", "--rate", "20", "--out",
                      "o.csv"]],
    "`simulate` of steerable blades (a steering gait such as `steer-sideways`, or a robot "
    "with `Ib` > 0)":
        [lambda tmp: ["simulate", "steer-sideways", "--cycles", "0.25", "--rate", "20",
                      "--out", "o.csv"], _steering_robot, _steering_slip],
    "`simulate --engine mujoco`": [_mujoco],
    "`follow --out`, `teleop --out`": [_follow, _teleop],
}


def test_every_documented_command_is_run_here():
    assert sorted(documented_commands()) == sorted(RUNS)


@pytest.mark.parametrize("row, k", [(row, k) for row, runs in RUNS.items()
                                    for k in range(len(runs))])
def test_each_commands_csv_has_the_documented_columns(cli, tmp_path, row, k):
    argv = RUNS[row][k](tmp_path)
    code, _, err = cli(*argv)
    assert code == 0, err
    header = (tmp_path / "o.csv").read_text().split("\n", 1)[0].split(",")
    assert header == documented_commands()[row]


def test_the_steering_columns_are_the_runs_steering_as_python_writes_them(cli, tmp_path):
    from rollerblader.gaits import load_gait
    from rollerblader.model.robot import Robot
    from rollerblader.simulation import simulate

    code, _, err = cli("simulate", "steer-sideways", "--cycles", "0.5", "--rate", "20",
                       "--out", "cli.csv")
    assert code == 0, err
    res = simulate(Robot(), load_gait("steer-sideways"), cycles=0.5, rate=20)
    res.to_csv(tmp_path / "py.csv")
    assert (tmp_path / "cli.csv").read_text() == (tmp_path / "py.csv").read_text()
    # and the columns hold the steering: steer-sideways turns both blades a quarter turn
    import numpy as np

    rows = np.genfromtxt(tmp_path / "cli.csv", delimiter=",", names=True)
    assert np.abs(rows["delta1"]).max() == pytest.approx(np.pi / 2, rel=1e-3)
    assert np.allclose(rows["delta1"], res.steering[:, 0])
