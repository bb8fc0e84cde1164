"""Fitting recovers known parameters from a synthetic experiment rendered, tracked and
fitted end to end, all through the command line as a user would run it:

    simulate (known lag and leg gains) -> render (overhead H.264 video) -> track -> fit

The truth is what the run was simulated with; nothing here is a value the fit produced.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

pytest.importorskip("cv2")

from rollerblader.cli.main import main  # noqa: E402

GAIT = "asymmetric"          # no symmetry, no singular configuration: servo lag simulates
TRUE_LAG = 0.05              # [s]
TRUE_GAIN = (0.9, 1.0)       # a weak left motor
PRE_ROLL = 0.5               # [s] of video before the robot moves: time offset -0.5 s
CYCLES = 3


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fit-e2e")
    truth = tmp / "truth.toml"
    truth.write_text(f"[servos]\ntau = {TRUE_LAG}\n"
                     f"gain = {{ left = {TRUE_GAIN[0]}, right = {TRUE_GAIN[1]} }}\n")
    sim = tmp / "sim.csv"
    assert main(["simulate", GAIT, "--servo-model", str(truth), "--cycles", str(CYCLES),
                 "--out", str(sim), "--quiet"]) == 0
    video = tmp / "run.mp4"
    assert main(["render", str(sim), "--out", str(video), "--pre-roll", str(PRE_ROLL),
                 "--place", "0.3,-0.2,40", "--tilt", "10", "--noise", "4", "--blur", "0.7",
                 "--no-progress"]) == 0
    run = tmp / "run.csv"
    assert main(["track", str(video), "--calibration", str(tmp / "run.calibration.json"),
                 "--out", str(run), "--no-progress"]) == 0
    out = {"dir": tmp, "run": run, "fitted": tmp / "fitted.toml", "json": tmp / "fit.json",
           "plot": tmp / "fit.png"}
    assert main(["fit", str(run), "--gait", GAIT, "--params", "lag,leg_gain", "--out",
                 str(out["fitted"]), "--json", str(out["json"]), "--plot", str(out["plot"]),
                 "--no-progress"]) == 0
    out["result"] = json.loads(out["json"].read_text())
    return out


# A floor under 3 standard uncertainties: the reported uncertainty takes the tracker's
# errors as white from frame to frame, but H.264 codes neighbouring frames together, so its
# heading errors are correlated (here the lag comes out about 2.5 sigma low; on white
# noise, tests/fitting/test_fit.py, the 3-sigma bound alone holds). The floors are 2 % of
# the lag and a fifth of a per cent of a gain, far below what the fit is for.
FLOOR = {"lag": 0.001, "leg_gain.left": 0.002, "leg_gain.right": 0.002,
         "time_offset": 0.001}


def test_fit_recovers_the_lag_the_leg_gains_and_the_time_offset(pipeline):
    par = pipeline["result"]["parameters"]
    truth = {"lag": TRUE_LAG, "leg_gain.left": TRUE_GAIN[0],
             "leg_gain.right": TRUE_GAIN[1], "time_offset": -PRE_ROLL}
    for name, value in truth.items():
        p = par[name]
        assert p["determined"] and p["uncertainty"] is not None, name
        assert abs(p["value"] - value) <= max(3 * p["uncertainty"], FLOOR[name]), \
            (name, p, value)
    # and the uncertainties are small enough to mean something
    assert par["lag"]["uncertainty"] < 0.005 and par["leg_gain.left"]["uncertainty"] < 0.01


def test_the_fit_closes_the_gap_to_the_tracking_noise(pipeline):
    r = pipeline["result"]
    assert r["success"] and r["undetermined"] == []
    assert r["rms_position_before_m"] > 0.03          # ideal servos: centimetres off
    assert r["rms_position_after_m"] < 0.002          # tracking error: a fraction of a mm
    assert r["rms_heading_after_rad"] < math.radians(1.0)
    assert r["simulations"] > 10 and r["wall_time_s"] > 0


def test_the_fitted_robot_file_holds_the_fitted_values_and_the_plot_is_written(pipeline):
    data = tomllib.loads(pipeline["fitted"].read_text())
    par = pipeline["result"]["parameters"]
    assert set(data) == {"robot", "servos"}
    assert data["servos"]["gain"] == {"left": par["leg_gain.left"]["value"],
                                      "right": par["leg_gain.right"]["value"]}
    assert set(data["servos"]["tau"].values()) == {par["lag"]["value"]}
    assert pipeline["plot"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_fitted_file_simulated_again_matches_the_experiment_as_well(pipeline):
    # the file, read back by the servo model and the robot's table, gives a run whose gap
    # to the experiment (aligned as the fit aligns) is the fit's
    from rollerblader import Robot, get_gait
    from rollerblader.hardware.servo_model import ServoDynamics, follow
    from rollerblader.simulation import simulate
    from rollerblader.tracking import CompareOptions, Experiment, compare, read_experiment

    r = pipeline["result"]
    data = tomllib.loads(pipeline["fitted"].read_text())
    robot = Robot.from_dict(data["robot"])
    servos = ServoDynamics.from_toml(pipeline["fitted"])
    res = simulate(robot, follow(get_gait(GAIT), servos).gait, cycles=r["cycles"])
    cmp = compare(Experiment.from_trajectory(res.trajectory), read_experiment(pipeline["run"]),
                  CompareOptions(time_offset=r["time_offset_s"], align="best"))
    assert cmp.rms_path_gap < 0.002
    assert np.isclose(cmp.rms_path_gap, r["rms_position_after_m"], rtol=0.2)
