"""Choosing the plant: simulate's default rule, an explicit ``plant=`` (and the CLI's
``--plant``), the summary naming the plant that ran, refusals that name the field, and a
sweep whose runs slip taking the full formulation rather than silently dropping the
reduced one."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rollerblader import ParameterError, Robot, get_gait
from rollerblader.simulation import Start, simulate
from rollerblader.sweep.spec import parse_spec


def test_default_rule_and_the_summary_names_the_plant():
    assert simulate(Robot(), get_gait("gait2")).summary()["plant"] == "fixed"
    assert simulate(Robot(), get_gait("steer-sideways")).summary()["plant"] == "steering"
    assert simulate(Robot(mu=0.5), get_gait("gait2")).summary()["plant"] == "slip"
    assert simulate(Robot(Ib=0.001), get_gait("gait2")).summary()["plant"] == "steering"


def test_an_explicit_plant_runs_the_same_physics_where_the_models_coincide():
    """Fixed blades on the steering plant (delta = 0, Ib = 0) and an ideal robot on the slip
    plant run the same motion as the fixed plant."""
    g = get_gait("gait2")
    fixed = simulate(Robot(), g, cycles=2, rtol=1e-12, atol=1e-13)
    steer = simulate(Robot(), g, cycles=2, plant="steering", rtol=1e-12, atol=1e-13)
    slip = simulate(Robot(), g, cycles=2, plant="slip", rtol=1e-12, atol=1e-13)
    assert steer.summary()["plant"] == "steering" and slip.summary()["plant"] == "slip"
    np.testing.assert_allclose(steer.q, fixed.q, atol=1e-10)
    np.testing.assert_allclose(slip.q, fixed.q, atol=1e-8)


@pytest.mark.parametrize("kwargs,field", [
    (dict(plant="bogus"), "plant"),
    (dict(plant="fixed", gait="steer-sideways"), "plant"),
    (dict(plant="slip", formulation="reduced"), "formulation"),
    (dict(plant="steering", robot=Robot(mu=0.5), gait="steer-sideways"), "plant"),
    (dict(start=Start(pose=(1.0, 0.0, 0.0)), robot=Robot(mu=0.5)), "start"),
    (dict(start="rest"), "start"),
])
def test_bad_plant_choices_name_the_field(kwargs, field):
    robot = kwargs.pop("robot", Robot())
    gait = get_gait(kwargs.pop("gait", "gait2"))
    with pytest.raises(ParameterError) as exc:
        simulate(robot, gait, **kwargs)
    assert exc.value.field == field


def test_a_start_elsewhere_is_the_run_from_the_origin_moved_there():
    """The dynamics do not depend on where the robot is: a start at (t0, pose) is the run
    from the origin at t = 0, rotated and shifted, its clock offset by t0."""
    g = get_gait("asymmetric")
    base = simulate(Robot(), g, cycles=2)
    x0, y0, th0 = 0.7, -0.2, 1.1
    moved = simulate(Robot(), g, cycles=2, start=Start(t=5.0, pose=(x0, y0, th0)))
    c, s = np.cos(th0), np.sin(th0)
    x = x0 + c * base.q[:, 0] - s * base.q[:, 1]
    y = y0 + s * base.q[:, 0] + c * base.q[:, 1]
    np.testing.assert_allclose(moved.t, base.t + 5.0, atol=1e-12)
    np.testing.assert_allclose(moved.q[:, 0], x, atol=1e-9)
    np.testing.assert_allclose(moved.q[:, 1], y, atol=1e-9)
    np.testing.assert_allclose(moved.q[:, 2], base.q[:, 2] + th0, atol=1e-9)
    assert [e.t for e in moved.event_log] == pytest.approx([e.t + 5.0
                                                           for e in base.event_log])
    np.testing.assert_allclose(moved.cycle_xi, base.cycle_xi, atol=1e-9)
    assert moved.summary()["duration"] == pytest.approx(2.0)


def test_start_fields_are_checked():
    with pytest.raises(ParameterError, match="start.pose"):
        Start(pose=(1.0, 2.0))
    with pytest.raises(ParameterError, match="start.law"):
        Start(law="projected")
    with pytest.raises(ParameterError, match="start.shape_rate"):
        Start(velocity=(0.1, 0.0, 0.0), shape_rate=(0.0,) * 4)


def test_cli_plant_flag(cli):
    code, _, err = cli("simulate", "gait2", "--plant", "steering", "--json", "s.json",
                       "--quiet")
    assert code == 0, err
    assert json.load(open("s.json"))["plant"] == "steering"
    code, _, err = cli("simulate", "steer-sideways", "--plant", "fixed", "--quiet")
    assert code == 2 and "--plant" in err


def test_a_sweep_whose_runs_slip_runs_the_full_formulation(tmp_path):
    (tmp_path / "slippy.toml").write_text("[robot]\nmu = 0.5\n")
    spec = parse_spec({"gait": "gait2", "cycles": 1, "robot": "slippy.toml",
                       "grid": {"robot.M": [2.0, 3.0]}}, tmp_path)
    assert spec.formulation == "full"
    with pytest.raises(ParameterError, match="formulation") as exc:
        parse_spec({"gait": "gait2", "cycles": 1, "robot": "slippy.toml",
                    "formulation": "reduced", "grid": {"robot.M": [2.0, 3.0]}}, tmp_path)
    assert "friction" in str(exc.value)
    ideal = parse_spec({"gait": "gait2", "cycles": 1, "grid": {"robot.M": [2.0, 3.0]}})
    assert ideal.formulation == "reduced"


def test_steering_with_finite_friction_runs_the_steered_slip_plant():
    res = simulate(Robot(mu=0.5), get_gait("steer-sideways"), cycles=0.2)
    assert res.summary()["plant"] == "slip"
    assert np.abs(res.steering).max() > 1.0  # the steering is there
