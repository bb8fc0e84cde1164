"""Servo dynamics (hardware.servo_model): the gait the robot follows when its servos lag,
saturate at their rated speed, or one leg's motor is weak."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import Robot
from rollerblader._io import write_toml
from rollerblader._validation import ParameterError
from rollerblader.gaits import get_gait
from rollerblader.hardware import SERVO_NAMES
from rollerblader.hardware.servo_model import (
    FollowedLeg,
    ServoDynamics,
    follow,
    periodic_response,
)
from rollerblader.hardware.servos import HS805BB
from rollerblader.simulation import SingularConfigurationError, simulate

W = 2.0 * math.pi  # the reference gaits' angular frequency (T = 1 s)
TT = np.linspace(0.0, 1.0, 1001)


def test_ideal_model_follows_the_commanded_gait_exactly():
    g = get_gait("symmetric")
    resp = follow(g, ServoDynamics())
    assert resp.gait is g and resp.exact
    a = simulate(Robot(), g, cycles=1)
    b = simulate(Robot(), resp.gait, cycles=1)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.qdot, a.qdot, rtol=0, atol=1e-12)


@pytest.mark.parametrize("tau", [0.02, 0.1, 0.4])
def test_first_order_lag_on_a_sinusoid_has_the_closed_form_amplitude_and_phase(tau):
    # gamma1 = 0.3 sin(2 pi t) is servo left1's angle (alpha1 = gamma, zero at 0), so in
    # the periodic regime it is 0.3 / sqrt(1 + (w tau)^2) sin(w t - atan(w tau)).
    resp = follow(get_gait("symmetric"), ServoDynamics(tau=tau))
    got = resp.gait.shape(TT).r[:, 0]
    amp, phase = 0.3 / math.sqrt(1.0 + (W * tau) ** 2), -math.atan(W * tau)
    np.testing.assert_allclose(got, amp * np.sin(W * TT + phase), rtol=0, atol=1e-8)
    # the same through a Fourier projection: amplitude ratio and phase
    t = np.arange(4096) / 4096
    y = resp.gait.shape(t).r[:, 0]
    s, c = 2 * np.mean(y * np.sin(W * t)), 2 * np.mean(y * np.cos(W * t))
    assert math.hypot(s, c) / 0.3 == pytest.approx(1.0 / math.sqrt(1.0 + (W * tau) ** 2),
                                                   abs=1e-8)
    assert math.atan2(c, s) == pytest.approx(-math.atan(W * tau), abs=1e-8)
    assert max(resp.error) < 1e-7
    # the same contact schedule, and a periodic response
    assert resp.gait.schedule == get_gait("symmetric").schedule
    np.testing.assert_allclose(resp.response[-1], resp.response[0], atol=1e-11)


def test_periodic_response_of_a_lag_matches_the_closed_form_for_a_cosine_input():
    n, tau = 2000, 0.3
    t = np.arange(n + 1) / n
    u = np.cos(W * t)[:, None]
    ud = (-W * np.sin(W * t))[:, None]
    s, cycles = periodic_response(u, ud, 1.0 / n, np.array([tau]), np.array([math.inf]))
    exact = np.cos(W * t - math.atan(W * tau)) / math.sqrt(1 + (W * tau) ** 2)
    np.testing.assert_allclose(s[:, 0], exact, atol=1e-10)
    assert cycles <= 4  # a linear cycle map: one secant step finds its fixed point


def test_rate_limit_is_never_exceeded_and_binds_where_the_command_is_faster():
    # symmetric: servo 1 (= gamma) peaks at 0.3 * 2 pi rad/s = 108 deg/s; limit it to 80.
    # (With a small lag the servo speed stays continuous where the servo catches up; a
    # pure rate limiter has a kink there, which the C2 spline rounds with a few % overshoot.)
    limit = math.radians(80.0)
    resp = follow(get_gait("symmetric"), ServoDynamics(tau=0.02, rate_limit=limit))
    h = resp.t[1] - resp.t[0]
    rates = np.abs(np.diff(resp.response, axis=0)) / h
    assert rates.max() <= limit * (1 + 1e-12)
    assert rates[:, 0].max() == pytest.approx(limit, rel=1e-9)        # it binds
    cmd_rates = np.abs(np.diff(resp.command, axis=0)) / h
    assert cmd_rates[:, 0].max() > 1.3 * limit
    # the followed gait's own gamma rate (its spline) stays within the limit too
    t = np.linspace(0.0, 1.0, 20001)
    gd = np.abs(resp.gait.shape(t).rdot[:, [0, 2]])
    assert gd.max() <= limit * (1 + 1e-3)


def test_rate_limit_at_the_rated_speed_leaves_a_slow_gait_unchanged():
    g = get_gait("asymmetric")  # peak servo speed 115 deg/s, rated 316 deg/s at 4.8 V
    servos = ServoDynamics.rated(voltage=4.8)
    assert servos.rate_limit[0] == pytest.approx(HS805BB.rated_speed(4.8))
    resp = follow(g, servos)
    assert not resp.exact
    np.testing.assert_allclose(resp.gait.shape(TT).r, g.shape(TT).r, rtol=0, atol=1e-8)
    np.testing.assert_allclose(resp.response, resp.command, rtol=0, atol=1e-12)
    assert max(resp.ground_error) < 1e-12


def test_a_gait_too_fast_for_the_rating_is_slowed_by_the_rate_limit():
    g = get_gait("gait1")  # servo 3 needs 269 deg/s; allow half of 316 deg/s
    resp = follow(g, ServoDynamics.rated(voltage=4.8, speed_fraction=0.5))
    h = resp.t[1] - resp.t[0]
    rates = np.abs(np.diff(resp.response, axis=0)) / h
    assert rates.max() <= 0.5 * HS805BB.rated_speed(4.8) * (1 + 1e-12)
    d_cmd, d_got = g.shape(TT).r[:, 1], resp.gait.shape(TT).r[:, 1]
    assert np.ptp(d_got) < np.ptp(d_cmd) - 0.005   # the stroke is cut short
    assert max(resp.ground_error) > 1e-3           # the late blade misses the ground


def test_weak_left_leg_curves_the_symmetric_gait_as_the_mirror_of_a_weak_right_leg():
    g = get_gait("symmetric")
    left = follow(g, ServoDynamics(gain=(0.85, 1.0)))
    right = follow(g, ServoDynamics(gain=(1.0, 0.85)))
    assert left.exact and isinstance(left.gait.left, FollowedLeg)
    # the gain scales the stroke about the offsets: amplitudes 0.85 x, offsets kept
    r_cmd, r_left = g.shape(TT).r, left.gait.shape(TT).r
    np.testing.assert_allclose(r_left[:, 0], 0.85 * r_cmd[:, 0], atol=1e-15)
    np.testing.assert_allclose(r_left[:, 1] - 0.345, 0.85 * (r_cmd[:, 1] - 0.345), atol=1e-15)
    np.testing.assert_allclose(r_left[:, 2:], r_cmd[:, 2:], atol=0)
    a = simulate(Robot(), left.gait, cycles=2)
    b = simulate(Robot(), right.gait, cycles=2)
    x, y, th = a.cycle_q[:, 0], a.cycle_q[:, 1], a.cycle_q[:, 2]
    assert abs(th[1]) > 0.05 and abs(y[1]) > 0.05          # it curves
    assert abs(th[2]) == pytest.approx(2 * abs(th[1]), rel=1e-6)  # steadily: an arc
    assert abs(y[2]) > abs(y[1])
    np.testing.assert_allclose(b.cycle_q[:, 0], x, atol=1e-9)     # mirror images
    np.testing.assert_allclose(b.cycle_q[:, 1], -y, atol=1e-9)
    np.testing.assert_allclose(b.cycle_q[:, 2], -th, atol=1e-9)
    assert th[1] > 0  # a weak left leg turns the robot to the left (counter-clockwise)


def test_a_lagged_gait_without_singular_configurations_simulates_unchanged():
    g = get_gait("asymmetric")
    resp = follow(g, ServoDynamics(tau=0.04))
    a = simulate(Robot(), g, cycles=1)
    b = simulate(Robot(), resp.gait, cycles=1)
    assert b.success and b.residual.max() < 1e-9
    assert np.abs(b.cycle_q[-1] - a.cycle_q[-1]).max() > 1e-3


def test_servo_lag_makes_the_symmetric_gaits_singular_crossing_incompatible():
    # d's harmonics (servo 2 and 3 are nonlinear in d) lag by different phases, so d1dot
    # is no longer 0 when gamma1 = gamma2 = 0: the ideal blades would have to slide.
    resp = follow(get_gait("symmetric"), ServoDynamics(tau=0.05))
    assert resp.singular_mismatch > 1e-3 and "passes gamma1 = gamma2 = 0" in resp.report()
    with pytest.raises(SingularConfigurationError, match="d1dot"):
        simulate(Robot(), resp.gait, cycles=1)


def test_shape_space_lag_is_exact_and_keeps_the_symmetric_gait_on_its_axis():
    tau = 0.1
    resp = follow(get_gait("symmetric"), ServoDynamics(tau=tau, space="shape"))
    assert resp.exact and resp.knots == 0
    k, ph = 1.0 / math.sqrt(1.0 + (W * tau) ** 2), -math.atan(W * tau)
    r = resp.gait.shape(TT).r
    np.testing.assert_allclose(r[:, 1], 0.345 + 0.075 * k * np.sin(W * TT + 1.5 * math.pi + ph),
                               atol=1e-14)
    np.testing.assert_allclose(r[:, 2], -0.3 * k * np.sin(W * TT + ph), atol=1e-14)
    assert max(resp.error) < 1e-9        # the integrated response agrees with it
    assert resp.singular_mismatch < 1e-9
    res = simulate(Robot(), resp.gait, cycles=2)
    assert res.success
    assert np.abs(res.q[:, 1]).max() < 1e-9 and np.abs(res.q[:, 2]).max() < 1e-9
    assert res.q[-1, 0] > 1.0            # and it still moves forwards


def test_servo_model_round_trips_through_toml_and_reads_the_short_forms(tmp_path):
    m = ServoDynamics(tau=(0.01, 0.02, 0.03, 0.04, 0.05, 0.06),
                      rate_limit=(1.0, 2.0, math.inf, 4.0, 5.0, 6.0), gain=(0.85, 1.0),
                      space="shape")
    p = write_toml(tmp_path / "servos.toml", {"servos": m.to_dict()})
    back = ServoDynamics.from_toml(p)
    np.testing.assert_allclose(back.tau, m.tau, rtol=1e-15)
    np.testing.assert_allclose(back.rate_limit, m.rate_limit, rtol=1e-15)
    assert back.gain == m.gain and back.space == "shape"
    p.write_text('[servos]\ntau = 0.05\nrate_limit_deg_s = "rated"\nvoltage = 6.0\n'
                 'gain = { left = 0.9 }\n')
    s = ServoDynamics.from_toml(p)
    assert s.tau == (0.05,) * 6 and s.gain == (0.9, 1.0)
    assert s.rate_limit == (HS805BB.rated_speed(6.0),) * 6
    p.write_text("# no [servos] table\n")
    assert ServoDynamics.from_toml(p).is_ideal


@pytest.mark.parametrize("kwargs, match", [
    ({"tau": -0.1}, r"servos.tau.left1: got -0.1"),
    ({"tau": (0.0,) * 5}, r"servos.tau: got \[0.0"),
    ({"rate_limit": 0.0}, r"servos.rate_limit.left1: got 0.0, expected a finite number > 0"),
    ({"gain": (0.0, 1.0)}, r"servos.gain.left: got 0.0"),
    ({"gain": (1.0, float("nan"))}, r"servos.gain.right: got nan"),
    ({"space": "joint"}, r"servos.space: got 'joint', expected 'servo' or 'shape'"),
])
def test_bad_servo_parameters_name_the_field(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        ServoDynamics(**kwargs)


def test_bad_servo_files_name_the_file_and_field(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[servos]\ntua = 0.1\n")
    with pytest.raises(ParameterError, match=r"s.toml'?: servos.tua"):
        ServoDynamics.from_toml(p)
    p.write_text('[servos]\nrate_limit_deg_s = "rated"\nvoltage = 7.5\n')
    with pytest.raises(ParameterError, match=r"servos.voltage: got 7.5"):
        ServoDynamics.from_toml(p)
    p.write_text('[servos]\nrate_limit_deg_s = "fast"\n')
    with pytest.raises(ParameterError, match=r"rate_limit_deg_s: got 'fast'"):
        ServoDynamics.from_toml(p)
    assert set(SERVO_NAMES) == set(ServoDynamics().to_dict()["tau"])


def test_simulate_command_follows_the_servo_model_file(tmp_path, capsys):
    """A weak left leg (gain 0.85) given to ``simulate --servo-model`` curves the
    symmetric gait to the left, as the API's follow() + simulate() do."""
    from rollerblader import Robot, get_gait
    from rollerblader.cli.main import main
    from rollerblader.hardware.servo_model import ServoDynamics, follow
    from rollerblader.simulation import simulate

    f = tmp_path / "weak.toml"
    f.write_text('[servos]\ngain = { left = 0.85, right = 1.0 }\nspace = "shape"\n')
    out = tmp_path / "run.json"
    assert main(["simulate", "symmetric", "--cycles", "2", "--servo-model", str(f),
                 "--json", str(out)]) == 0
    assert "servo response" in capsys.readouterr().out
    import json

    got = json.loads(out.read_text())["final_pose"]
    ref = simulate(Robot(), follow(get_gait("symmetric"),
                                   ServoDynamics.from_toml(f)).gait, cycles=2).q[-1]
    assert got["theta"] == ref[2] and got["theta"] > 0.5 and got["y"] > 0.5
    bad = tmp_path / "bad.toml"
    bad.write_text("[servos]\ngainn = 1\n")
    assert main(["simulate", "symmetric", "--servo-model", str(bad)]) == 2
    assert "servos.gainn" in capsys.readouterr().err
    empty = tmp_path / "robot.toml"
    empty.write_text("M = 3.0\n")  # a file without [servos] is a mistake, not ideal servos
    assert main(["simulate", "symmetric", "--servo-model", str(empty)]) == 2
    assert "[servos] table" in capsys.readouterr().err
