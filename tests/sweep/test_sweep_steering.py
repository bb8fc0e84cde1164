"""Sweeps address the blades' steering (``steering.left.amplitude``, or with ``gait.``
before it) and every robot field (``robot.mu``, ...): a sweep over the left blade's
steering amplitude runs on a real LocalCluster and its rows are single steered simulations;
a steering value out of range is refused before
any work, naming the path and what is allowed."""

import math
from dataclasses import replace

import pandas as pd
import pytest

from rollerblader import Robot, RollerbladerError, get_gait
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation import simulate
from rollerblader.sweep.engine import EngineOptions
from rollerblader.sweep.run import run_sweep
from rollerblader.sweep.spec import parse_spec

AMPLITUDES = [0.5 * math.pi, 0.25 * math.pi]


def test_a_sweep_over_the_left_blades_steering_amplitude_runs_the_steered_plant(
        client, tmp_path):
    spec = parse_spec({"gait": "steer-sideways", "cycles": 1, "rate": 20,
                       "grid": {"gait.steering.left.amplitude": AMPLITUDES}})
    assert spec.axes[0].unit == "rad"
    report = run_sweep(spec, tmp_path / "out", options=EngineOptions(client=client))
    assert (report.runs, report.ok, report.failed) == (2, 2, 0)
    df = pd.read_parquet(tmp_path / "out").set_index("gait.steering.left.amplitude")
    base = get_gait("steer-sideways")
    finals = {}
    for amp in AMPLITUDES:
        # the gait built by hand, not through the sweep's paths
        gait = replace(base, steering=replace(base.steering, left=replace(
            base.steering.left, amplitude=amp)))
        s = simulate(Robot(), gait, cycles=1, rate=20).summary()
        row = df.loc[amp]
        assert row["status"] == "ok", row["message"]
        for col, want in [("final_x", s["final_pose"]["x"]), ("final_y", s["final_pose"]["y"]),
                          ("final_theta", s["final_pose"]["theta"])]:
            assert abs(row[col] - want) <= 1e-12, col
        finals[amp] = (row["final_x"], row["final_y"], row["final_theta"])
    # steer-sideways goes sideways (-y) with both blades turned a quarter turn; turning
    # the left blade half as far breaks the left/right balance: the runs differ by far
    # more than the solver's tolerance
    full, half = finals[AMPLITUDES[0]], finals[AMPLITUDES[1]]
    assert full[1] < -0.5
    assert max(abs(a - b) for a, b in zip(full, half, strict=True)) > 0.05


def test_steering_paths_exist_for_a_gait_without_steering_and_build_a_steered_gait():
    from rollerblader.sweep import params

    spec = parse_spec({"gait": "asymmetric", "cycles": 1,
                       "grid": {"steering.right.offset": [0.0, 0.2],
                                "steering.right.harmonic": [1, 2]}})
    runs = list(spec.runs())
    assert len(runs) == 4
    gait, _ = params.build(*params.apply(spec.gait, spec.robot, runs[-1]))
    assert gait.steering == Steering(BladeSteering(), BladeSteering(0.2, 0.0, 0.0, 2))


@pytest.mark.parametrize("grid, field, allowed", [
    ({"steering.left.amplitude": [1.0, 2.0]}, "gait.steering.left.amplitude",
     "at most 1.5708"),
    ({"gait.steering.left.harmonic": [1.5]}, "gait.steering.left.harmonic",
     "a whole number from 1 to 64"),
])
def test_a_steering_value_out_of_range_is_refused(grid, field, allowed):
    with pytest.raises(RollerbladerError) as exc:
        parse_spec({"gait": "steer-sideways", "cycles": 1, "grid": grid})
    msg = str(exc.value)
    assert f"{field}: got" in msg and allowed in msg and "\n" not in msg, msg


def test_robot_friction_paths_exist_and_vary_the_robot():
    from rollerblader.sweep import params

    spec = parse_spec({"gait": "asymmetric", "cycles": 1,
                       "grid": {"robot.mu": [0.5, 2.0], "robot.rolling": [0.0, 0.02]}})
    assert [a.unit for a in spec.axes] == ["1", "1"]
    assert spec.formulation == "full"   # the slip plant's (spec.py)
    _, robot = params.build(*params.apply(spec.gait, spec.robot, list(spec.runs())[1]))
    assert robot == Robot(mu=0.5, rolling=0.02)
