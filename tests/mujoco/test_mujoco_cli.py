"""``rollerblader simulate GAIT --engine mujoco`` end to end: the usual outputs from the
MuJoCo run, the gap to our slip plant, and one line with exit status 2 for bad input."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("mujoco")

from rollerblader.trajectory import Trajectory  # noqa: E402


def test_simulate_with_mujoco_writes_the_outputs_and_the_gap(cli, tmp_path):
    (tmp_path / "slippy.toml").write_text("[robot]\nmu = 0.5\ncaster_viscous = 0.5\n")
    code, out, err = cli("simulate", "gait2", "--engine", "mujoco", "--cycles", "2",
                         "--robot", "slippy.toml", "--dt", "2.5e-4", "--out", "m.csv",
                         "--json", "m.json", "--plot", "m.png", "--quiet")
    assert (code, out, err) == (0, "", "")
    tr = Trajectory.from_csv(tmp_path / "m.csv")
    assert tr.t[-1] == 2.0 and len(tr) == 201
    summary = json.loads((tmp_path / "m.json").read_text())
    assert summary["plant"] == "mujoco" and summary["mu"] == 0.5
    assert summary["robot"]["caster_viscous"] == 0.5
    gap = summary["comparison"]
    assert len(gap["displacement_per_cycle"]["mujoco"]) == 2
    assert 0.0 < gap["rms_position_gap"] < 0.05
    assert (tmp_path / "m.png").stat().st_size > 20_000


def test_the_report_has_both_engines_table(cli):
    code, out, err = cli("simulate", "symmetric", "--engine", "mujoco", "--cycles", "1",
                         "--dt", "2.5e-4")
    assert code == 0, err
    assert "(mujoco formulation)" in out
    assert "engines compared: gait symmetric, 1 cycle(s), mu = 1" in out
    row = next(ln for ln in out.splitlines() if ln.split()[:1] == ["1"])
    dx_ours, dx_mujoco = float(row.split()[1]), float(row.split()[2])
    assert abs(dx_mujoco - dx_ours) <= 0.01 * dx_ours
    assert "position gap    RMS" in out


@pytest.mark.parametrize("argv,line", [
    (("--formulation", "full"), "--formulation: got 'full', expected no "
     "--formulation with --engine mujoco (MuJoCo has its own equations; our two "
     "formulations are for --engine rollerblader)"),
    (("--rtol", "1e-8"), "--rtol: got 1e-08, expected no --rtol with --engine "
     "mujoco (MuJoCo takes fixed steps: set them with --dt)"),
    (("--dt", "0.01"), "--dt: got 0.01, expected a finite number >= 1e-05 and "
     "<= 0.002"),
    (("--cycles", "0"), "--cycles: got 0.0, expected a finite number > 0 and "
     "<= 100000"),
])
def test_bad_input_with_mujoco_is_one_line_and_exit_2(cli, tmp_path, argv, line):
    code, out, err = cli("simulate", "symmetric", "--engine", "mujoco", *argv,
                         "--out", "never.csv")
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [err.strip()]
    assert line in err
    assert not (tmp_path / "never.csv").exists()
    assert [p.name for p in tmp_path.iterdir()] == []


def test_dt_without_mujoco_is_refused(cli):
    code, out, err = cli("simulate", "symmetric", "--dt", "1e-4")
    assert code == 2
    assert "--dt: got 0.0001, expected no --dt without --engine mujoco" in err


def test_an_unknown_engine_is_refused(cli):
    code, out, err = cli("simulate", "symmetric", "--engine", "bullet")
    assert code == 2
    assert "invalid choice: 'bullet'" in err
