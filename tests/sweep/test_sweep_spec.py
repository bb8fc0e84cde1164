"""Sweep specs: the runs a grid or a seeded sample stands for, parameter paths, stable
keys, and bad specs refused before anything is written, naming the key."""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from sweep_helpers import write_spec

from rollerblader import RollerbladerError, get_gait
from rollerblader.cli.main import main
from rollerblader.sweep import params
from rollerblader.sweep.run import RunContext, run_key
from rollerblader.sweep.spec import FORMULATIONS, load_spec, parse_spec

GRID = """
gait = "asymmetric"
cycles = 10
[grid]
"left.gamma.amplitude" = [0.1, 0.2, 0.3]
"right.d.phase" = { start = 0.0, stop = 6.283185307179586, num = 8 }
"robot.M" = [3.0, 6.0]
"""


def test_a_grid_is_the_full_factorial_last_axis_fastest():
    spec = parse_spec({"gait": "asymmetric", "cycles": 2,
                       "grid": {"left.gamma.amplitude": [0.1, 0.2],
                                "right.d.phase": {"start": 0.0, "stop": 1.0, "num": 3}}})
    runs = spec.runs()
    assert spec.n_runs == len(runs) == 6
    assert runs[0] == {"left.gamma.amplitude": 0.1, "right.d.phase": 0.0}
    assert runs[1] == {"left.gamma.amplitude": 0.1, "right.d.phase": 0.5}
    assert runs[3] == {"left.gamma.amplitude": 0.2, "right.d.phase": 0.0}


def test_the_issue_example_spec_stands_for_48_runs(tmp_path):
    spec = load_spec(write_spec(tmp_path, GRID))
    assert spec.n_runs == 3 * 8 * 2
    phases = spec.axes[1].values
    assert phases[0] == 0.0 and phases[-1] == 2 * math.pi and len(phases) == 8
    assert spec.axes[0].unit == "rad" and spec.axes[2].unit == "kg"


def test_a_sample_is_uniform_in_its_ranges_and_fixed_by_its_seed():
    data = {"gait": "asymmetric", "cycles": 1,
            "sample": {"n": 400, "seed": 7, "left.gamma.amplitude": [0.1, 0.3],
                       "robot.M": [2.0, 5.0]}}
    a, b = parse_spec(data).runs(), parse_spec(data).runs()
    assert a == b
    other = parse_spec({**data, "sample": {**data["sample"], "seed": 8}}).runs()
    assert other != a
    amp = np.array([r["left.gamma.amplitude"] for r in a])
    mass = np.array([r["robot.M"] for r in a])
    assert amp.min() >= 0.1 and amp.max() < 0.3 and mass.min() >= 2.0 and mass.max() < 5.0
    # uniform: the mean of 400 draws within 4 standard errors of the midpoint
    assert abs(mass.mean() - 3.5) < 4 * 3.0 / math.sqrt(12 * 400)
    # numpy's documented generator, drawn point by point
    expected = np.random.default_rng(7).uniform([0.1, 2.0], [0.3, 5.0], size=(400, 2))
    assert np.array_equal(np.column_stack([amp, mass]), expected)


def test_gait_paths_are_the_gait_file_keys():
    full = get_gait("asymmetric").to_dict()
    paths = params.gait_paths(full)
    for p in ("period", "left.gamma.offset", "left.gamma.amplitude", "left.gamma.period",
              "left.gamma.phase", "right.d.offset", "right.d.phase"):
        assert p in paths
    assert paths["left.d.amplitude"] == "m" and paths["right.gamma.phase"] == "rad"
    stroke = params.gait_paths(get_gait("gait1").to_dict())
    assert {"left.gamma", "left.d_start", "left.d_end", "left.offset"} <= set(stroke)
    assert not any("phases" in p or p.endswith(".down") for p in stroke)


def test_a_value_lands_where_its_path_says():
    spec = parse_spec({"gait": "asymmetric", "cycles": 1,
                       "grid": {"right.d.phase": [1.25], "robot.b": [0.2]}})
    g, r = params.build(*params.apply(spec.gait, spec.robot, spec.runs()[0]))
    assert g.right.d.phase == 1.25 and g.left.d.phase == 1.5 * math.pi
    assert r.b == 0.2 and r.M == 3.0


def test_varying_the_period_stretches_the_whole_gait_in_time():
    spec = parse_spec({"gait": "asymmetric", "cycles": 1, "grid": {"period": [2.0]}})
    g, _ = params.build(*params.apply(spec.gait, spec.robot, spec.runs()[0]))
    assert g.period == 2.0
    assert g.left.gamma.period == g.right.d.period == 2.0   # sinusoids follow the gait


def test_run_keys_are_stable_and_depend_on_every_input():
    ctx = RunContext({"a": 1.0}, {"M": 3.0}, 10.0)
    k = run_key(ctx, {"x": 0.1, "y": 0.2})
    assert len(k) == 16 and int(k, 16) >= 0
    assert run_key(ctx, {"y": 0.2, "x": 0.1}) == k              # order of paths
    assert run_key(ctx, {"x": 0.1, "y": 0.2 + 1e-16}) != k       # every bit of a value
    assert run_key(RunContext({"a": 1.0}, {"M": 3.0}, 5.0), {"x": 0.1, "y": 0.2}) != k
    # the same key in another interpreter (no per-process hash seed)
    code = ("from rollerblader.sweep.run import RunContext, run_key; "
            "print(run_key(RunContext({'a': 1.0}, {'M': 3.0}, 10.0), {'x': 0.1, 'y': 0.2}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == k


def test_the_row_figures_are_the_batch_engine_summary_columns():
    from rollerblader.simulation.batch import SUMMARY_COLUMNS
    from rollerblader.sweep.run import RESULT_COLUMNS

    assert list(RESULT_COLUMNS) == ["key", "status", "message", *SUMMARY_COLUMNS, "wall_s"]


def test_the_spec_lists_the_simulator_formulations():
    from rollerblader.simulation import FORMULATIONS as SIM

    assert tuple(FORMULATIONS) == tuple(SIM)


@pytest.mark.parametrize("name, value", [("rtol", 1e-15), ("rtol", 1e-14), ("rtol", 1e-2),
                                         ("rtol", 0.02), ("atol", 0.0), ("atol", 1.0),
                                         ("atol", 1.5)])
def test_the_spec_takes_the_tolerances_the_simulator_takes(name, value):
    from rollerblader.simulation import SolverOptions

    try:
        SolverOptions(**{name: value})
        simulator_ok = True
    except RollerbladerError:
        simulator_ok = False
    data = {"gait": "asymmetric", "cycles": 1, name: value, "grid": {"robot.M": [3.0]}}
    if simulator_ok:
        assert parse_spec(data).tolerances == {name: value}
    else:
        with pytest.raises(RollerbladerError, match=rf"^{name}: got "):
            parse_spec(data)


BAD = [
    ({"grid": {"left.gama.amplitude": [0.1]}},
     r"grid\.left\.gama\.amplitude: got 'an unknown parameter path', expected one of: "),
    ({"grid": {"robot.mass": [1.0]}}, r"grid\.robot\.mass: got 'an unknown parameter path'"),
    ({"grid": {"left.d.amplitude": [0.05, 0.4]}},
     r"grid: run 1 \(left\.d\.amplitude = 0\.4\) is refused: gait\.left\.d: got 'range "),
    ({"grid": {"robot.M": [3.0, -1.0]}},
     r"grid: run 1 \(robot\.M = -1\) is refused: robot\.M: got -1\.0"),
    ({"grid": {"robot.M": []}}, r"grid\.robot\.M: got \[\], expected a non-empty list"),
    ({"grid": {"robot.M": [3.0, 3.0]}}, r"grid\.robot\.M: .*distinct values"),
    ({"grid": {"robot.M": [3.0, "x"]}}, r"grid\.robot\.M\[1\]: got 'x'"),
    ({"grid": {"robot.M": {"start": 1, "stop": 2}}}, r"grid\.robot\.M\.num: missing"),
    ({"grid": {}}, r"grid: got 'no parameters'"),
    ({"grid": {"robot.M": [3.0]}, "sample": {"n": 2, "seed": 0, "robot.M": [1, 2]}},
     r"spec: got 'both \[grid\] and \[sample\]', expected one of them"),
    ({}, r"spec: got 'neither \[grid\] nor \[sample\]'"),
    ({"sample": {"seed": 0, "robot.M": [1, 2]}}, r"sample\.n: missing"),
    ({"sample": {"n": 0, "seed": 0, "robot.M": [1, 2]}}, r"sample\.n: got 0"),
    ({"sample": {"n": 3, "seed": -1, "robot.M": [1, 2]}}, r"sample\.seed: got -1"),
    ({"sample": {"n": 3, "seed": 1, "robot.M": [2, 1]}}, r"sample\.robot\.M: .*low <= high"),
    ({"sample": {"n": 5, "seed": 1, "robot.Ic": [0.01, 0.02], "robot.M": [-2.0, 1.0]}},
     r"sample: run \d \(robot\.Ic = 0\.0\d+, robot\.M = -.*\) is refused: robot\.M: got -"),
    ({"cycles": 0, "grid": {"robot.M": [3.0]}}, r"cycles: got 0, expected a finite number > 0"),
    ({"formulation": "fast", "grid": {"robot.M": [3.0]}}, r"formulation: got 'fast'"),
    ({"gait": "nope", "grid": {"robot.M": [3.0]}}, r"gait: got 'nope', expected one of "),
    ({"extra": 1, "grid": {"robot.M": [3.0]}}, r"spec\.extra: got 1, expected one of the known"),
]


@pytest.mark.parametrize("change, match", BAD)
def test_bad_specs_are_refused_naming_the_key(change, match):
    data = {"gait": "asymmetric", "cycles": 1, **change}
    with pytest.raises(RollerbladerError, match=match):
        parse_spec(data)


def toml_of(data: dict) -> str:
    from rollerblader._io import dumps_toml

    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    text = dumps_toml(top)
    for k, v in data.items():
        if isinstance(v, dict):
            text += f"[{k}]\n" + "".join(f"{json.dumps(p)} = {json.dumps(x)}\n"
                                         for p, x in v.items())
    return text


@pytest.mark.parametrize("change, match", [BAD[0], BAD[2], BAD[9]])
def test_the_cli_refuses_a_bad_spec_in_one_line_and_writes_nothing(tmp_path, capsys, change,
                                                                   match):
    spec = write_spec(tmp_path, toml_of({"gait": "asymmetric", "cycles": 1, **change}))
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rollerblader sweep: error: ")
    assert re.search(match, lines[0])
    assert not out.exists()


def test_a_gait_file_and_robot_file_are_read_relative_to_the_spec(tmp_path):
    from rollerblader.gaits import save_gait

    (tmp_path / "sub").mkdir()
    save_gait(get_gait("gait2"), tmp_path / "sub" / "g.toml")
    (tmp_path / "sub" / "r.toml").write_text("M = 4.5\n")
    spec = load_spec(write_spec(tmp_path / "sub", 'gait = "g.toml"\nrobot = "r.toml"\n'
                                'cycles = 1\n[grid]\n"left.d_end" = [0.40, 0.42]\n'))
    assert spec.robot["M"] == 4.5 and spec.gait["left"]["type"] == "stroke"
    assert spec.n_runs == 2
