"""``fit`` on a steered experiment: the steering gait ``steer-sideways`` simulated with known
servo lag, leg gains and platform mass, sampled as a 10 Hz tracker with white noise, written
as an experiment CSV and fitted; the truth is what the run was simulated with. The servo
parameters of a steered gait sequence (which the servo model cannot follow) are refused in
one line naming them."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from fitting_data import noisy_experiment

from rollerblader import ParameterError, Robot, get_gait
from rollerblader.hardware.servo_model import ServoDynamics, follow
from rollerblader.simulation import simulate

GAIT = "steer-sideways"
CYCLES = 2


def _experiment(path, robot: Robot, servos: ServoDynamics, seed: int):
    res = simulate(robot, follow(get_gait(GAIT), servos).gait, cycles=CYCLES)
    assert res.options["plant"] == "steering"
    noisy_experiment(res.trajectory, seed=seed).to_csv(path)
    return path


def test_fit_recovers_the_servo_lag_of_a_steered_run(cli, tmp_path):
    true_lag = 0.04
    exp = _experiment(tmp_path / "exp.csv", Robot(), ServoDynamics(tau=true_lag), seed=3)
    code, out, err = cli("fit", exp, "--gait", GAIT, "--params", "lag", "--json", "fit.json",
                         "--no-progress")
    assert code == 0, err
    r = json.loads((tmp_path / "fit.json").read_text())
    lag = r["parameters"]["lag"]
    assert lag["determined"] and lag["uncertainty"] < 0.005
    assert abs(lag["value"] - true_lag) <= 3 * lag["uncertainty"], lag
    off = r["parameters"]["time_offset"]
    assert abs(off["value"] + 0.5) <= max(3 * off["uncertainty"], 1e-3), off
    # the ideal servos miss the steered run by centimetres; the fitted ones by the noise
    assert r["rms_position_before_m"] > 0.01 > 0.002 > r["rms_position_after_m"]


def test_fit_recovers_the_leg_gains_and_the_platform_mass_of_a_steered_run(tmp_path):
    from rollerblader.fitting import fit

    truth = replace(Robot(), M=2.4)
    exp = _experiment(tmp_path / "exp.csv", truth, ServoDynamics(gain=(0.9, 1.0)), seed=5)
    r = fit(exp, GAIT, Robot(), params="leg_gain,M", progress=False)
    want = {"leg_gain.left": 0.9, "leg_gain.right": 1.0, "M": 2.4, "time_offset": -0.5}
    assert r.success and not r.undetermined
    for name, value in want.items():
        u = r.uncertainty[r.names.index(name)]
        assert u is not None and abs(r.value(name) - value) <= max(3 * u, 1e-3), \
            (name, r.value(name), u, value)
    assert r.rms_after[0] < 0.002


def test_fitting_the_servos_to_a_steered_sequence_is_refused_naming_the_parameter(tmp_path):
    """The servo model follows a single steering gait only (a followed gait carries one
    steering sinusoid per blade), so lag and leg_gain are refused for a sequence whose
    members steer; the masses (ideal servos: the sequence itself) are not."""
    from rollerblader.fitting import fit
    from rollerblader.gaits import gait_sequence

    exp = _experiment(tmp_path / "exp.csv", Robot(), ServoDynamics(), seed=1)
    g = get_gait(GAIT)
    seq = gait_sequence([(g, 1), (g, 1)], name="steer-twice")
    for name in ("lag", "leg_gain"):
        with pytest.raises(ParameterError, match=rf"params: got '{name}'.*sequence "
                                                 r"'steer-twice', whose members steer"):
            fit(exp, seq, params=["M", name])
    with pytest.raises(ParameterError, match="max_iterations"):
        fit(exp, seq, params=["M"], max_iterations=0)
