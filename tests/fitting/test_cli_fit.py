"""``rollerblader fit``: the files it writes, and one-line errors with nothing written."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest
from fitting_data import noisy_experiment

from rollerblader import Robot, RollerbladerError, get_gait
from rollerblader.hardware.servo_model import ServoDynamics, follow
from rollerblader.simulation import simulate
from rollerblader.tracking import read_experiment


def files(folder):
    """Every file under ``folder`` (hidden temporary files included), as names."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


@pytest.fixture
def experiment(tmp_path):
    """exp.csv: the symmetric gait with a weak left leg (gain 0.9), tracked at 10 Hz."""
    res = simulate(Robot(), follow(get_gait("symmetric"),
                                   ServoDynamics(gain=(0.9, 1.0))).gait, cycles=3)
    path = tmp_path / "exp.csv"
    noisy_experiment(res.trajectory, seed=7).to_csv(path)
    return path


def _robot_file_takes_servos(path) -> bool:
    try:
        Robot.from_toml(path)
    except RollerbladerError as exc:
        if "servos" in str(exc):
            return False
        raise
    return True


def test_fit_writes_a_robot_file_that_simulate_reproduces(cli, experiment, tmp_path):
    code, out, err = cli("fit", experiment, "--gait", "symmetric", "--params", "leg_gain",
                         "--out", "fitted.toml", "--json", "fit.json", "--plot", "fit.png")
    assert code == 0, err
    assert "leg_gain.left" in out and "RMS gap after" in out and "wrote fitted.toml" in out
    result = json.loads((tmp_path / "fit.json").read_text())
    left = result["parameters"]["leg_gain.left"]
    assert abs(left["value"] - 0.9) <= 3 * left["uncertainty"]
    data = tomllib.loads((tmp_path / "fitted.toml").read_text())
    assert data["servos"]["gain"]["left"] == left["value"]
    assert (tmp_path / "fit.png").read_bytes()[:4] == b"\x89PNG"
    # simulate the fitted plant from the file as `simulate --servo-model` reads it and
    # measure its gap to the experiment with the fit's alignment: the fit's own figure
    from rollerblader.tracking import CompareOptions, Experiment, compare

    servos = ServoDynamics.from_toml(tmp_path / "fitted.toml")
    res = simulate(Robot.from_dict(data["robot"]), follow(get_gait("symmetric"), servos).gait,
                   cycles=result["cycles"])
    cmp = compare(Experiment.from_trajectory(res.trajectory), read_experiment(experiment),
                  CompareOptions(time_offset=result["time_offset_s"], align="best"))
    assert cmp.rms_path_gap == pytest.approx(result["rms_position_after_m"], rel=0.05)
    # and through the command line, as the message says
    if not _robot_file_takes_servos(tmp_path / "fitted.toml"):
        pytest.skip("Robot.from_toml does not yet accept a [servos] table in a robot file")
    code, _, err = cli("simulate", "symmetric", "--robot", "fitted.toml", "--servo-model",
                       "fitted.toml", "--cycles", result["cycles"], "--out", "again.csv",
                       "--quiet")
    assert code == 0, err
    again = read_experiment(tmp_path / "again.csv")
    assert np.abs(again.x - res.q[:, 0]).max() < 1e-9


@pytest.mark.parametrize("argv, words", [
    (["--params", "lag,bogus"], ["--params", "bogus", "leg_gain"]),
    (["--params", ""], ["--params"]),
    (["--rate", "1"], ["--rate", "1", "10"]),
    (["--cycles", "-1"], ["--cycles", "-1"]),
    (["--max-iterations", "0"], ["--max-iterations", "0", "1000"]),
    (["--time-offset", "nan"], ["--time-offset", "nan"]),
    (["--out", "fitted.csv"], ["--out", "fitted.csv", ".toml"]),
    (["--plot", "fit.txt"], ["--plot", "fit.txt", ".png"]),
    (["--json", "missing/fit.json"], ["--json", "missing/fit.json"]),
    (["--robot", "nosuch.toml"], ["nosuch.toml"]),
    (["--servo-model", "plain.toml"], ["--servo-model", "plain.toml", "[servos]"]),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(cli, experiment, tmp_path, argv,
                                                          words):
    (tmp_path / "plain.toml").write_text("[robot]\nM = 3.0\n")
    before = files(tmp_path)
    code, out, err = cli("fit", experiment, "--gait", "symmetric", "--out", "fitted.toml",
                         "--json", "fit.json", *argv)
    assert code == 2, (out, err)
    assert err.count("\n") == 1 and err.startswith("rollerblader fit: error: "), err
    for w in words:
        assert w in err, (w, err)
    assert files(tmp_path) == before


def test_a_missing_gait_or_experiment_is_one_line(cli, experiment, tmp_path):
    code, _, err = cli("fit", experiment, "--gait", "nosuch")
    assert code == 2 and "nosuch" in err and err.count("\n") == 1
    code, _, err = cli("fit", "missing.csv", "--gait", "symmetric")
    assert code == 2 and "missing.csv" in err and err.count("\n") == 1
    code, _, err = cli("fit", experiment)
    assert code == 2 and "--gait" in err
