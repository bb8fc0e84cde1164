"""Bad input gives a one-line error naming the field and what is allowed, and writes
nothing."""

import math

import pytest

from rollerblader import ParameterError, Robot, RollerbladerError
from rollerblader.cli.main import main
from rollerblader.gaits import load_gait


def run_cli(args, capsys):
    code = main(args)
    err = capsys.readouterr().err.strip()
    return code, err


@pytest.mark.parametrize("field, value", [("M", -1.0), ("Ic", math.nan), ("b", 0.0),
                                          ("m", "heavy")])
def test_bad_robot_parameters_name_the_field(field, value):
    with pytest.raises(ParameterError, match=rf"robot\.{field}: got .*expected a finite"):
        Robot(**{field: value})


GOOD = """
name = "mine"
period = 1.0
[left]
gamma = {offset = 0.0, amplitude = 0.3}
d = {offset = 0.345, amplitude = 0.075, phase = 4.71238898038469}
[right]
gamma = {offset = 0.0, amplitude = -0.3}
d = {offset = 0.345, amplitude = 0.075, phase = 4.71238898038469}
"""


@pytest.mark.parametrize("text, match", [
    (GOOD.replace("[right]", "[rightt]"), r"gait\.rightt: got .*one of the known fields"),
    (GOOD.replace("gamma = {offset = 0.0, amplitude = -0.3}\n", ""),
     r"gait\.right\.gamma: missing, expected this field to be present"),
    (GOOD.replace("amplitude = 0.3", "amplitud = 0.3"),
     r"gait\.left\.gamma\.amplitud: got 0\.3, expected one of the known fields"),
    (GOOD.replace("amplitude = 0.3", "amplitude = nan"),
     r"gait\.left\.gamma\.amplitude: got nan, expected a finite number"),
    (GOOD.replace("period = 1.0", "period = -1"), r"gait\.period: got -1"),
    (GOOD.replace("offset = 0.345, amplitude = 0.075, phase = 4.71238898038469}\n[right]",
                  "offset = 0.9, amplitude = 0.075}\n[right]"),
     r"gait\.left\.d: got 'range 0\.825\.\.0\.975 m', expected d to stay within"),
    ("this is not toml", r"not valid TOML"),
])
def test_bad_gait_files_are_refused_with_the_field_named(tmp_path, text, match):
    p = tmp_path / "g.toml"
    p.write_text(text)
    with pytest.raises(RollerbladerError, match=match):
        load_gait(p)


def test_a_good_gait_file_loads_and_equals_the_builtin(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text(GOOD)
    g = load_gait(p)
    ref = load_gait("symmetric")
    import numpy as np

    t = np.linspace(0, 2, 17)
    assert np.allclose(g.shape(t).r, ref.shape(t).r, atol=1e-12)


@pytest.mark.parametrize("args, match", [
    (["simulate", "nosuchgait"], "gait: got 'nosuchgait', expected one of"),
    (["simulate", "symmetric", "--cycles", "nan"], "cycles: got nan"),
    (["simulate", "symmetric", "--cycles", "-2"], "cycles: got -2"),
    (["simulate", "symmetric", "--rate", "0"], "rate: got 0"),
    (["simulate", "symmetric", "--initial-velocity", "1,x,0"], "--initial-velocity"),
    (["simulate", "symmetric", "--initial-velocity", "0,1,0"], "slide sideways"),
    (["simulate", "symmetric", "--plot", "OUT.jpeg"], "--plot: got 'OUT.jpeg'"),
    (["simulate", "symmetric", "--robot", "missing.toml"], "no such file"),
])
def test_cli_errors_are_one_line_and_write_no_file(tmp_path, capsys, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    outputs = ["--out", "o.csv", "--json", "o.json"]
    code, err = run_cli(args + outputs, capsys)
    assert code == 2
    assert match in err
    assert len(err.splitlines()) == 1
    assert not any(p.name.startswith("o.") or p.name.startswith(".tmp") for p in tmp_path.iterdir())


def test_negative_mass_in_a_robot_file_is_named(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.toml").write_text("[robot]\nM = -3.0\n")
    code, err = run_cli(["simulate", "symmetric", "--robot", "r.toml", "--out", "o.csv"],
                        capsys)
    assert code == 2 and "robot.M: got -3.0, expected a finite number > 0" in err
    assert not (tmp_path / "o.csv").exists()


def test_cli_writes_csv_with_the_fixed_header_and_json(tmp_path, capsys):
    import json

    csv, js = tmp_path / "s.csv", tmp_path / "s.json"
    code = main(["simulate", "asymmetric", "--cycles", "0.5", "--rate", "20", "--out",
                 str(csv), "--json", str(js), "--quiet"])
    assert code == 0
    header = csv.read_text().splitlines()[0]
    assert header.startswith("t,x,y,theta,gamma1,d1,gamma2,d2,xdot,ydot,thetadot")
    assert len(csv.read_text().splitlines()) == 1 + 11  # t = 0, 0.05, ..., 0.5
    s = json.loads(js.read_text())
    for key in ("final_pose", "displacement_per_cycle", "max_constraint_residual", "energy"):
        assert key in s
    assert set(s["final_pose"]) == {"x", "y", "theta"}


def test_gaits_lists_one_line_each(capsys):
    from rollerblader.gaits import gait_names

    assert main(["gaits"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == gait_names()


def test_equations_prints_the_constraints_of_the_mode(capsys):
    assert main(["equations", "--mode", "right"]) == 0
    out = capsys.readouterr().out
    assert "b*thetadot*sin(gamma2) + d2dot + xdot*sin(gamma2 + theta) - ydot*cos(gamma2 + theta) = 0" in out
    assert "p2 =" in out and "dp2/dt =" in out


def test_save_gait_round_trips_every_builtin(tmp_path):
    from rollerblader.gaits import BUILTIN, save_gait

    for name, make in BUILTIN.items():
        g = make()
        p = tmp_path / f"{name}.toml"
        save_gait(g, p)
        back = load_gait(p)
        assert back.left == g.left and back.right == g.right and back.period == g.period


def test_sinusoids_in_a_file_take_the_gaits_period_by_default(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text(GOOD.replace("period = 1.0", "period = 2.0"))
    assert load_gait(p).path.periods == (2.0, 2.0, 2.0, 2.0)


def test_a_robot_without_rotational_inertia_is_refused():
    with pytest.raises(ParameterError, match=r"robot\.Ic"):
        Robot(Ic=0.0, Ip=0.0, m=0.0)


def test_a_key_with_a_newline_is_named_on_one_line(tmp_path, capsys):
    from rollerblader.cli.main import main

    f = tmp_path / "robot.toml"
    f.write_text('"a\\nb" = 1\n')
    assert main(["simulate", "symmetric", "--robot", str(f)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "a\\nb" in err
