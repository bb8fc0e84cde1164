"""Steering in gaits: the Python API, gait files, clear errors, and the shown gait
steer-sideways (docs/steering.md)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from rollerblader import ParameterError, Robot, get_gait
from rollerblader.gaits import load_gait, save_gait
from rollerblader.gaits.steering import BladeSteering, Steering
from rollerblader.simulation import simulate
from rollerblader.simulation.singular import SingularConfigurationError

GAIT_TOML = """
name = "steered"
period = 1.0
[left]
type = "sinusoidal"
gamma = { offset = 0.3, amplitude = 0.2 }
d = 0.35
[right]
type = "sinusoidal"
gamma = { offset = -0.3, amplitude = 0.2 }
d = 0.35
[steering.left]
offset = 0.2
amplitude = 0.3
phase = 1.0
"""


def test_existing_gaits_are_unchanged_and_compare_equal():
    g = get_gait("symmetric")
    assert g.steering is None
    assert replace(g) == g and replace(g, steering=Steering()) != g
    assert "steering" not in g.to_dict()


def test_a_gait_file_with_steering_round_trips(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text(GAIT_TOML)
    g = load_gait(p)
    assert g.steering == Steering(left=BladeSteering(0.2, 0.3, 1.0))
    q = tmp_path / "back.toml"
    save_gait(g, q)
    back = load_gait(q)
    assert back.steering == g.steering and back.left == g.left
    d, dd, ddd = g.steering(0.25, 1.0)
    assert d[0] == pytest.approx(0.2 + 0.3 * math.sin(0.5 * math.pi + 1.0))
    assert d[1] == 0.0 and dd[0] == pytest.approx(0.3 * 2 * math.pi * math.cos(0.5 * math.pi
                                                                              + 1.0))


@pytest.mark.parametrize("edit, field", [
    ("amplitude = 0.3", "gait.steering.left.amplitude"),
    ("offset = 0.2", "gait.steering.left.offset"),
    ("phase = 1.0", "gait.steering.left.phase"),
])
def test_bad_steering_values_name_the_field(tmp_path, edit, field):
    bad = {"amplitude = 0.3": "amplitude = 1.5", "offset = 0.2": "offset = 2.0",
           "phase = 1.0": "phase = nan"}[edit]
    p = tmp_path / "g.toml"
    p.write_text(GAIT_TOML.replace(edit, bad))
    with pytest.raises(ParameterError) as err:
        load_gait(p)
    assert field in str(err.value) and "\n" not in str(err.value)


def test_unknown_steering_keys_and_tables_are_refused(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text(GAIT_TOML.replace("phase = 1.0", "phaze = 1.0"))
    with pytest.raises(ParameterError, match=r"gait\.steering\.left\.phaze"):
        load_gait(p)
    p.write_text(GAIT_TOML + "[steering.middle]\noffset = 0.1\n")
    with pytest.raises(ParameterError, match=r"gait\.steering\.middle"):
        load_gait(p)


def test_the_python_api_checks_steering_too():
    with pytest.raises(ParameterError, match=r"gait\.steering\.right\.harmonic"):
        replace(get_gait("symmetric"), steering=Steering(right=BladeSteering(0.0, 0.1,
                                                                             harmonic=0)))
    with pytest.raises(ParameterError, match=r"gait\.steering"):
        replace(get_gait("symmetric"), steering="left")


def test_robot_file_reads_and_writes_the_blade_inertia(tmp_path):
    p = tmp_path / "r.toml"
    p.write_text("[robot]\nIb = 0.002\n")
    assert Robot.from_toml(p).Ib == 0.002
    assert "Ib" not in Robot().to_dict() and Robot(Ib=0.002).to_dict()["Ib"] == 0.002
    with pytest.raises(ParameterError, match=r"robot\.Ib"):
        Robot(Ib=-1.0)


def test_steering_with_a_slipping_robot_runs_the_steered_slip_plant():
    res = simulate(Robot(mu=0.5), get_gait("steer-sideways"), cycles=0.1)
    assert res.summary()["plant"] == "slip" and res.steering.shape == (len(res.t), 2)
    # the ideal steering plant is not for slipping blades: asking for it says so
    with pytest.raises(ParameterError, match=r"plant"):
        simulate(Robot(mu=0.5), get_gait("steer-sideways"), cycles=0.1, plant="steering")


def test_steer_sideways_moves_the_robot_sideways_without_turning():
    res = simulate(Robot(), get_gait("steer-sideways"), cycles=2, rate=20, rtol=1e-10,
                   atol=1e-12)
    dx, dy, dth = res.cycle_displacements()[-1]
    assert dy < -0.8  # to the right
    assert abs(dx) < 0.06 * abs(dy) and abs(dth) < 1e-9
    per = res.periodicity()
    assert per["settled"]


def test_the_same_legs_without_steering_go_nowhere():
    g = get_gait("steer-sideways")
    # steering held at its start values: the robot only shuffles back and forth
    held = replace(g, steering=Steering(BladeSteering(0.0), BladeSteering(-0.5 * math.pi)))
    res = simulate(Robot(), held, cycles=2, rate=20)
    assert np.max(np.abs(res.cycle_displacements())) < 1e-9
    # fixed blades: both axle lines on the body y axis the whole time
    with pytest.raises(SingularConfigurationError, match="whole interval"):
        simulate(Robot(), replace(g, steering=None), cycles=1)


def test_steer_sideways_mirrored_moves_left():
    res = simulate(Robot(), get_gait("steer-sideways").mirrored(), cycles=1, rate=20,
                   rtol=1e-10, atol=1e-12)
    assert res.cycle_displacements()[-1][1] > 0.8


def test_layers_that_cannot_steer_refuse_a_steering_gait_or_keep_its_steering():
    """Sequences, the servo model and scaling the strokes keep the steering paths (the
    servo model has no parameters for the steering servos: they follow exactly)."""
    from rollerblader.gaits import gait_sequence
    from rollerblader.gaits.scaling import scale_strokes
    from rollerblader.hardware.servo_model import ServoDynamics, follow

    g = get_gait("steer-sideways")
    seq = gait_sequence([(g, 1)])
    assert seq.steers and seq.steering_segments() == g.steering_segments()
    lagged = follow(g, ServoDynamics(tau=0.02))
    assert lagged.gait.steering == g.steering  # the steering servos follow exactly
    assert lagged.gait.left != g.left  # while the legs lag
    assert follow(g, ServoDynamics()).gait.steering == g.steering
    scaled = scale_strokes(g, (0.9, 1.0), np.zeros(4))
    assert scaled.steering == g.steering


def test_the_csv_carries_the_steering_after_the_usual_columns(tmp_path):
    """delta1, delta2 and their rates follow the fixed-blade columns, read back by the
    project's CSV reader and equal to the gait's own steering path at the sample times."""
    from rollerblader.trajectory import CSV_HEADER, Trajectory

    g = get_gait("steer-sideways")
    res = simulate(Robot(), g, cycles=0.5, rate=20)
    path = tmp_path / "s.csv"
    res.to_csv(path)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:len(CSV_HEADER)] == list(CSV_HEADER)
    assert header[-4:] == ["delta1", "delta2", "delta1dot", "delta2dot"]
    back = Trajectory.from_csv(path)
    delta, rate = g.steering(res.t, g.period)[:2]
    np.testing.assert_allclose(back.column("delta1"), delta[:, 0], atol=1e-9)
    np.testing.assert_allclose(back.column("delta2dot"), rate[:, 1], atol=1e-9)
