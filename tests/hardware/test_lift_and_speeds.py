"""Blade lift over a gait, the gait -> servo series, and the servo speed rating."""

from __future__ import annotations

import math

import hardware_support as hs  # the tests' own derivations (tests/hardware)
import numpy as np
import pytest

from rollerblader._validation import ParameterError
from rollerblader.gaits import get_gait
from rollerblader.hardware import (
    HS805BB,
    LiftProfile,
    ReachError,
    Rig,
    SpeedError,
    blade_heights,
    check_gait,
    gait_series,
    plan_playback,
)
from rollerblader.hardware.playback import PlaybackOptions
from rollerblader.hardware.servos import speed_report

DEG = math.pi / 180


def test_blade_height_is_zero_while_down_and_the_lift_profile_while_up(gait1):
    t = np.linspace(0, 2, 4001)
    h, hd, down = blade_heights(gait1, t, LiftProfile(0.03, 0.5))
    assert np.all(h[down] == 0.0)
    assert np.all(h[~down] >= 0.0) and np.mean(h[~down] > 0.0) > 0.99
    # leg 1 is up during RETURN, 0.75 T .. T; peak clearance in the middle
    up1 = ~down[:, 0]
    assert t[up1].min() == pytest.approx(0.7505, abs=1e-3)
    i_mid = np.argmin(np.abs(t - 0.875))
    assert h[i_mid, 0] == pytest.approx(0.03)
    # leg 2 runs half a cycle behind: up 0.25 .. 0.5
    assert h[np.argmin(np.abs(t - 0.375)), 1] == pytest.approx(0.03)
    assert down[np.argmin(np.abs(t - 0.6)), 1]


def test_blade_height_is_smooth_at_touchdown_and_liftoff(gait1):
    lift = LiftProfile(0.03, 0.3)
    eps = 1e-6
    for t_event in (0.75, 1.0, 0.25, 0.5):  # liftoff/touchdown of each leg
        t = np.array([t_event - eps, t_event + eps])
        h, hd, _ = blade_heights(gait1, t, lift)
        assert np.all(np.abs(h) < 1e-9)      # continuous: zero on both sides
        assert np.all(np.abs(hd) < 1e-3)     # and its slope is zero there


def test_blade_height_rate_is_the_derivative_of_the_height(gait2):
    t = np.linspace(0.0, 1.0, 20001)
    h, hd, _ = blade_heights(gait2, t, LiftProfile(0.025, 0.3))
    fd = np.gradient(h, t, axis=0)
    np.testing.assert_allclose(hd[2:-2], fd[2:-2], atol=2e-3)


def test_a_blade_that_never_touches_down_is_held_at_the_clearance(hovering):
    t = np.linspace(0, 1, 101)
    h, hd, down = blade_heights(hovering, t, LiftProfile(0.02))
    assert not down[:, 0].any() and down[:, 1].all()
    np.testing.assert_allclose(h[:, 0], 0.02)
    np.testing.assert_allclose(h[:, 1], 0.0)


def test_lift_profile_refuses_bad_parameters():
    with pytest.raises(ParameterError, match="lift.rise"):
        LiftProfile(rise=0.0)
    with pytest.raises(ParameterError, match="lift.clearance"):
        LiftProfile(clearance=-0.01)


def test_servo_speeds_are_the_time_derivative_of_the_servo_angles(rig, gait1):
    t = np.linspace(0.0, 1.0, 40001)
    s = gait_series(gait1, rig.leg, rig.lift, t)
    fd = np.gradient(s.servo, t, axis=0)
    err = np.abs(s.servo_rates - fd)[5:-5]
    assert err.max() < 0.5 * DEG  # rad/s; the exact rates, not smeared differences


def test_type2_gait_keeps_blades_on_the_ground_through_the_servo_series(rig):
    g = get_gait("asymmetric")
    t = np.linspace(0, 1, 501)
    s = gait_series(g, rig.leg, rig.lift, t)
    back = np.stack([rig.leg.forward(rig.leg.joints_from_servo(s.servo[:, 3 * i:3 * i + 3]))
                     for i in range(2)], axis=1)
    np.testing.assert_allclose(back[:, :, 2], 0.0, atol=1e-12)  # on the ground
    r = g.shape(t).r
    np.testing.assert_allclose(back[:, 0, :2], r[:, 0:2], atol=1e-12)
    np.testing.assert_allclose(back[:, 1, :2], r[:, 2:4], atol=1e-12)


def test_rated_speed_is_interpolated_between_the_datasheet_voltages():
    assert HS805BB.rated_speed(4.8) == pytest.approx(60 * DEG / 0.19)
    assert HS805BB.rated_speed(6.0) == pytest.approx(60 * DEG / 0.14)
    assert HS805BB.transit_time(5.4) == pytest.approx(0.165)
    assert HS805BB.rated_speed(5.4) == pytest.approx(60 * DEG / 0.165)
    for v in (4.79, 6.01, float("nan")):
        with pytest.raises(ParameterError, match="voltage"):
            HS805BB.rated_speed(v)


def test_speed_report_finds_each_servos_peak_and_when():
    t = np.linspace(0, 1, 1001)
    rates = np.zeros((1001, 6))
    rates[:, 2] = 400 * DEG * np.sin(2 * np.pi * t)  # peak at t = 0.25
    rates[:, 4] = -100 * DEG * np.ones(1001)
    rep = speed_report(t, rates, ("a", "b", "c", "d", "e", "f"), 4.8, what="gait 'x'")
    assert rep.worst.servo == "c" and rep.worst.t == pytest.approx(0.25)
    assert math.degrees(rep.peaks[4].speed) == pytest.approx(100)
    assert not rep.ok
    msg = rep.refusal()
    assert "servo c" in msg and "400 deg/s at t=0.250 s" in msg
    assert "26.7% (84 deg/s) more than the 316 deg/s allowed" in msg
    assert "it would keep up at 5.76 V" in msg


def test_gait_needing_more_than_the_rating_is_refused_saying_how_much_where_and_when(
        rig, gait1):
    # gait1 is within the rating at 4.8 V but not at 80 % of it
    assert check_gait(gait1, rig, voltage=4.8).speeds.ok
    with pytest.raises(SpeedError) as err:
        plan_playback(gait1, rig, PlaybackOptions(speed_fraction=0.8))
    msg = str(err.value)
    assert "gait 'gait1' needs servo" in msg and "3 to turn at 269 deg/s" in msg
    assert "more than the 253 deg/s allowed" in msg and "x 0.8" in msg
    # at twice the speed (half the period) no supply is enough
    fast = type(gait1)("fast", gait1.left, gait1.right, 0.5)
    with pytest.raises(SpeedError, match=r"no supply in 4.8..6.0 V is enough; slow the "
                                         r"gait by x1\.[0-9]+"):
        plan_playback(fast, rig)


def test_peak_servo_speeds_of_the_reference_gaits(rig, gait1, gait2):
    """The peak servo speeds against an independent derivation: the law-of-cosines leg
    (tests/hardware_support) differentiated numerically over a cycle. docs/hardware.md
    quotes them: 115, 115, 115, 269 and 134 deg/s, all below the 316 deg/s rated at
    4.8 V (60 deg in 0.19 s)."""
    quoted = {"symmetric": 115, "antisymmetric": 115, "asymmetric": 115, "gait1": 269,
              "gait2": 134}
    for g in (get_gait("symmetric"), get_gait("antisymmetric"), get_gait("asymmetric"),
              gait1, gait2):
        c = check_gait(g, rig, voltage=4.8)
        peak, _ = hs.peak_servo_speed(
            g, lambda t, g=g: blade_heights(g, t, rig.lift)[0])
        assert c.speeds.worst.speed == pytest.approx(peak, rel=1e-4), g.name
        assert round(math.degrees(peak)) == quoted[g.name]
        assert c.speeds.ok and peak < math.radians(60 / 0.19)


def test_a_gait_out_of_reach_is_refused_naming_leg_time_and_target(rig):
    from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg

    far = Gait("far", SinusoidalLeg(Sinusoid(0.0), Sinusoid(0.45, 0.1)),
               SinusoidalLeg(Sinusoid(0.0), Sinusoid(0.345)), 1.0)
    with pytest.raises(ReachError) as err:
        check_gait(far, rig)
    msg = str(err.value)
    assert msg.startswith("left leg in gait 'far' at t=0.")
    assert "out of reach" in msg


def test_clearance_too_high_for_the_leg_is_refused_before_playing(gait1):
    rig = Rig.load(lift=LiftProfile(clearance=0.2))
    with pytest.raises(ReachError, match=r"left leg in gait 'gait1' at t=0\.8.* "
                                         r"height=0\.19[0-9]+ m is out of reach"):
        plan_playback(gait1, rig)
