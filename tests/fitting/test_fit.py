"""fit(): what the data determine and what they cannot, from simulated experiments with
tracker-like noise (the rendered, tracked case is in test_fit_end_to_end.py)."""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import fields

import numpy as np
import pytest
from fitting_data import noisy_experiment

from rollerblader import Robot, RollerbladerError, get_gait
from rollerblader._validation import ParameterError
from rollerblader.fitting import PARAMETERS, fit, fit_figure, get_parameters
from rollerblader.hardware.servo_model import ServoDynamics, follow
from rollerblader.simulation import simulate
from rollerblader.tracking import Experiment


@pytest.fixture(scope="module")
def heavy_platform():
    """The asymmetric gait (its path depends on the masses) on a robot with a 4 kg
    platform, tracked with 0.5 mm and 0.3 degree noise at 10 Hz."""
    res = simulate(Robot(M=4.0), get_gait("asymmetric"), cycles=3, rate=100)
    return noisy_experiment(res.trajectory)


def test_every_mass_and_inertia_scaled_together_is_undetermined(heavy_platform):
    # the equations of motion are homogeneous in the masses and inertias: scaling all of
    # them leaves the motion exactly as it is, so only their ratios can be found
    r = fit(heavy_platform, "asymmetric", params="M,m,Ic,Ip")
    for name in ("M", "m", "Ic", "Ip"):
        k = r.names.index(name)
        assert not r.determined[k] and r.uncertainty[k] is None, name
    assert len(r.undetermined) == 1 and "scaled together" in r.undetermined[0]
    assert "undetermined by the data" in r.report()
    assert r.rms_after[0] < 0.001 < r.rms_before[0]     # the data are still fitted
    # the claim itself: the same gait on every mass scaled by 1.7 moves exactly alike
    a = simulate(Robot(M=4.0), get_gait("asymmetric"), cycles=1)
    b = simulate(Robot(M=4.0).scaled(1.7), get_gait("asymmetric"), cycles=1)
    assert np.abs(a.q - b.q).max() < 1e-8


def test_the_platform_mass_alone_is_determined_and_recovered(heavy_platform):
    r = fit(heavy_platform, "asymmetric", params=["M"])
    k = r.names.index("M")
    assert r.determined[k] and r.undetermined == ()
    assert abs(r.value("M") - 4.0) <= 3 * r.uncertainty[k] < 0.1


def test_on_a_gait_that_holds_the_legs_only_ic_plus_2_ip_is_determined():
    # gait2 holds gamma fixed, so each leg turns with the platform and the kinetic energy
    # has Ic and Ip only in (Ic + 2 Ip) theta'^2 / 2: the data fix Ic + 2 Ip, not each
    truth = Robot(Ic=0.06, Ip=0.004)
    res = simulate(truth, get_gait("gait2"), cycles=3, rate=100)
    r = fit(noisy_experiment(res.trajectory, seed=2), "gait2", params="Ic,Ip")
    assert not r.determined[r.names.index("Ic")] and not r.determined[r.names.index("Ip")]
    assert len(r.undetermined) == 1
    assert "dIc : dIp = +2.00 : -1.00" in r.undetermined[0]
    assert r.value("Ic") + 2 * r.value("Ip") == pytest.approx(0.06 + 2 * 0.004, rel=0.01)
    # one of them alone (the other as given, here 1 g m^2 too high) is determined, and
    # takes up the difference in the combination
    r1 = fit(noisy_experiment(res.trajectory, seed=2), "gait2", params="Ic")
    assert r1.determined[0]
    assert r1.value("Ic") == pytest.approx(0.068 - 2 * Robot().Ip, abs=3 * r1.uncertainty[0])


@pytest.fixture(scope="module")
def weak_left_leg():
    """The symmetric gait with the left leg at 90 % of its stroke (a gain-only servo
    model, so every run is cheap), the video started 0.8 s early."""
    g = get_gait("symmetric")
    res = simulate(Robot(), follow(g, ServoDynamics(gain=(0.9, 1.0))).gait, cycles=3)
    return noisy_experiment(res.trajectory, pre_roll=0.8, seed=4)


def test_a_weak_leg_is_found_from_the_curve_of_a_straight_gait(weak_left_leg):
    r = fit(weak_left_leg, "symmetric", params="leg_gain")
    for name, truth in (("leg_gain.left", 0.9), ("leg_gain.right", 1.0),
                        ("time_offset", -0.8)):
        k = r.names.index(name)
        assert r.determined[k] and abs(r.value(name) - truth) <= 3 * r.uncertainty[k], name
    assert r.rms_before[0] > 0.05 and r.rms_after[0] < 0.001
    d = r.to_dict()
    json.dumps(d, allow_nan=False)                       # strict JSON
    assert d["parameters"]["leg_gain.left"]["unit"] == "1"
    assert d["servos"]["rate_limit_deg_s"]["left1"] is None     # no limit: inf -> null
    fig = fit_figure(r)
    assert len(fig.axes) == 4


def test_the_fitted_file_reproduces_the_fitted_run(weak_left_leg, tmp_path):
    r = fit(weak_left_leg, "symmetric", params="leg_gain", time_offset=-0.8)
    assert "time_offset" not in r.names and r.time_offset == -0.8
    path = r.write_toml(tmp_path / "fitted.toml")
    data = tomllib.loads(path.read_text())
    robot = Robot.from_dict(data["robot"])
    servos = ServoDynamics.from_toml(path)
    assert servos.gain == tuple(r.values) and robot == r.robot
    again = simulate(robot, follow(get_gait("symmetric"), servos).gait, cycles=r.cycles)
    sim = Experiment.from_trajectory(again.trajectory)
    fitted = r.after.sim
    assert np.array_equal(sim.t, fitted.t)
    assert np.abs(sim.poses - fitted.poses).max() < 1e-9


def test_an_unknown_parameter_is_one_line_naming_it_and_the_known_ones():
    with pytest.raises(ParameterError) as exc:
        get_parameters("lag,stiffness")
    text = str(exc.value)
    assert "\n" not in text and "stiffness" in text and "leg_gain" in text and "lag" in text
    with pytest.raises(ParameterError, match="each parameter once"):
        get_parameters(["lag", "lag"])


def test_friction_and_rolling_resistance_are_one_entry_each_once_the_robot_has_them():
    names = {f.name for f in fields(Robot)}
    for field_name in ("mu", "rolling"):
        if field_name in names:
            entry = PARAMETERS[field_name]
            assert entry.size == 1 and entry.value_names() == (field_name,)
        else:
            with pytest.raises(ParameterError, match="one of the parameters lag"):
                get_parameters(field_name)


def test_a_plant_that_cannot_be_simulated_is_named():
    # a servo-space lag makes the symmetric gait pass its singular configuration with
    # velocities the ideal blades cannot take (docs/servo-model.md): the simulator refuses
    exp = Experiment(np.linspace(0, 2, 21), np.linspace(0, 2, 21), np.zeros(21), np.zeros(21))
    with pytest.raises(RollerbladerError) as exc:
        fit(exp, "symmetric", params="lag", time_offset=0.0)
    text = str(exc.value)
    assert text.startswith("fit: the plant with lag = ") and "cannot be simulated" in text


@pytest.mark.parametrize("kwargs, field", [
    ({"rate": 1.0}, "rate"), ({"cycles": -1.0}, "cycles"), ({"align": "none"}, "align"),
    ({"max_iterations": 0}, "max_iterations"), ({"time_offset": math.nan}, "time_offset"),
    ({"start": {"lag": 2.0}}, "start.lag"), ({"start": {"M": 3.0}}, "start"),
])
def test_bad_options_name_the_field(heavy_platform, kwargs, field):
    with pytest.raises(ParameterError) as exc:
        fit(heavy_platform, "asymmetric", params="lag", **kwargs)
    assert exc.value.field == field
