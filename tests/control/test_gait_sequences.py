"""Gait sequences: a sequence runs like its members back to back, joins that would need
an infinite shape velocity or a blade dragged sideways are refused, segment
displacements, files that round-trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import ParameterError, Robot
from rollerblader.gaits import (
    Gait,
    Sinusoid,
    SinusoidalLeg,
    gait_sequence,
    get_gait,
    load_gait,
    save_gait,
)
from rollerblader.gaits.braking import brake_for, coast
from rollerblader.gaits.sequence import SequenceGait, segment_displacements
from rollerblader.simulation import simulate

ROBOT = Robot()


def compose(a, b):
    """The pose b (relative, in the frame of pose a) after pose a: SE(2) product."""
    x, y, th = a
    c, s = math.cos(th), math.sin(th)
    return np.array([x + c * b[0] - s * b[1], y + s * b[0] + c * b[1], th + b[2]])


def velocity_before(res, t):
    """Body velocity just before the events at ``t`` (from the first event there), or the
    last sample's when nothing happens at t."""
    evs = [e for e in res.events if abs(e.t - t) < 1e-12 and e.kind != "start"]
    th = res.q[-1, 2]
    gd = np.array(evs[0].qdot_before[:3]) if evs else res.qdot[-1, :3]
    c, s = math.cos(th), math.sin(th)
    return np.array([c * gd[0] + s * gd[1], -s * gd[0] + c * gd[1], gd[2]])


def test_a_sequence_equals_its_members_run_back_to_back_by_hand():
    # gait2 x 2 ends with the right blade lifting off (a liftoff at the join), coast
    # lifts both, the brake starts with both up: no touchdown at a join, so each hand
    # run can start from the velocity the one before ended with
    g2 = get_gait("gait2")
    seq = gait_sequence([("gait2", 2), ("coast", 1), ("brake", 1)])
    res = simulate(ROBOT, seq)
    a = simulate(ROBOT, g2, cycles=2)
    shape = tuple(g2.path.before(2.0).r)
    b = simulate(ROBOT, coast(shape), initial_velocity=velocity_before(a, 2.0))
    c = simulate(ROBOT, brake_for(ROBOT, shape), initial_velocity=velocity_before(b, 1.0))
    pose_a = a.q[-1, :3]
    pose_b = compose(pose_a, b.q[-1, :3])
    pose_c = compose(pose_b, c.q[-1, :3])
    k2, k3 = (int(np.argmin(np.abs(res.t - t))) for t in (2.0, 3.0))
    assert np.abs(res.q[k2, :3] - pose_a).max() < 1e-9
    assert np.abs(res.q[k3, :3] - pose_b).max() < 1e-9
    assert np.abs(res.q[-1, :3] - pose_c).max() < 1e-9
    # and between the joins too: the middle of the coast
    km = int(np.argmin(np.abs(res.t - 2.5)))
    kb = int(np.argmin(np.abs(b.t - 0.5)))
    assert np.abs(res.q[km, :3] - compose(pose_a, b.q[kb, :3])).max() < 1e-9


def test_a_long_sequence_is_not_undersampled():
    # 60 cycles of symmetric as one 60 s "cycle": the singular instants at every half
    # cycle must all be found, so it ends exactly where 60 cycles of the gait do
    seq = gait_sequence([("symmetric", 60)])
    assert seq.period == 60.0
    assert seq.peak_shape_rates == pytest.approx(get_gait("symmetric").peak_shape_rates)
    a = simulate(ROBOT, seq, rate=10.0)
    b = simulate(ROBOT, get_gait("symmetric"), cycles=60, rate=10.0)
    assert np.abs(a.q[-1, :3] - b.q[-1, :3]).max() < 1e-9


def test_a_jump_in_shape_at_a_join_is_refused_naming_the_segment():
    # gait2 ends with gamma1 = 0.4; symmetric starts at gamma1 = 0
    with pytest.raises(ParameterError, match=r"^segment\[1\]: .*gamma1 would jump by "
                                             r"-0\.4 rad, an infinite shape velocity"):
        gait_sequence([("gait2", 1), ("symmetric", 1)])


def test_a_jump_in_shape_rate_while_blades_stay_down_is_refused():
    # symmetric ends at gamma = 0 with gamma2dot = -0.6 pi; antisymmetric starts at the
    # same shape with gamma2dot = +0.6 pi: both blades stay down across the join
    with pytest.raises(ParameterError, match=r"^segment\[1\]: .*gamma2dot = 1\.88496 "
                                             r"rad/s.*while the left and right blades stay "
                                             r"down.*dragged sideways"):
        gait_sequence([("symmetric", 1), ("antisymmetric", 1)])


def test_a_jump_in_shape_rate_where_no_blade_stays_down_is_allowed_and_runs():
    # coast (blades up, shape held) -> symmetric (blades down, gamma moving): both blades
    # touch down at the join, at the singular shape gamma1 = gamma2 = 0; the touchdown
    # takes the shape rate after it (docs/conventions.md, "Contact transitions")
    seq = gait_sequence([("coast", 1), ("symmetric", 1)])
    res = simulate(ROBOT, seq, initial_velocity=(0.3, 0.0, 0.0))
    td = [e for e in res.events if e.kind == "touchdown"]
    assert [e.t for e in td] == [1.0, 1.0]
    assert np.isfinite(res.q).all() and res.extremes["residual_max"] < 1e-9


def test_a_sequence_that_does_not_close_is_refused_at_the_wrap():
    leg = SinusoidalLeg(Sinusoid(0.3, 0.1, 2.0, -0.5 * math.pi), Sinusoid(0.345), False)
    half = Gait("half-swing", leg, SinusoidalLeg(Sinusoid(-0.3), Sinusoid(0.345), False), 1.0)
    with pytest.raises(ParameterError, match=r"^segment\[0\]: .*this is the wrap"):
        gait_sequence([(half, 1)])


@pytest.mark.parametrize("cycles", [0, 1.5, True, -2])
def test_cycles_must_be_a_positive_integer(cycles):
    with pytest.raises(ParameterError, match=r"^segment\[0\]\.cycles: .*whole number"):
        gait_sequence([("gait2", cycles)])


def test_segment_displacements_add_up_to_the_total_and_match_the_members():
    seq = gait_sequence([("gait2", 3), ("coast", 2), ("brake", 1)])
    res = simulate(ROBOT, seq, cycles=1.75)  # 10.5 s: the second coast is cut short
    segs = segment_displacements(res)
    assert [(s.index, s.repeat) for s in segs] == [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1)]
    assert [s.complete for s in segs] == [True] * 4 + [False]
    total = np.sum([s.world for s in segs], axis=0)
    assert np.abs(total - (res.q[-1, :3] - res.q[0, :3])).max() < 1e-12
    # the first segment is gait2 alone for 3 cycles
    alone = simulate(ROBOT, get_gait("gait2"), cycles=3)
    assert np.abs(np.array(segs[0].world) - alone.q[-1, :3]).max() < 1e-9
    # the brake stops the robot: the second pass's gait2 starts from rest, so it moves the
    # robot as the first did, in the body frame of its start
    assert np.abs(np.array(segs[3].body) - np.array(segs[0].body)).max() < 1e-7
    summary = res.summary()
    assert [s["gait"] for s in summary["segments"]] == ["gait2", "coast", "brake", "gait2",
                                                        "coast"]


def test_pose_between_samples_is_interpolated_closely():
    seq = gait_sequence([("gait2", 1), ("coast", 1)])
    fine = simulate(ROBOT, seq, rate=1000.0)
    coarse = simulate(ROBOT, seq, rate=30.0)  # 1.0 s falls between samples
    a, b = segment_displacements(fine), segment_displacements(coarse)
    assert np.abs(np.array(a[0].world) - np.array(b[0].world)).max() < 1e-4


def test_a_sequence_file_round_trips(tmp_path):
    save_gait(get_gait("gait1"), tmp_path / "g1.toml")
    (tmp_path / "seq.toml").write_text('''
name = "tour"
description = "three ways to name a member"

[[segment]]
gait = "gait2"
cycles = 2

[[segment]]
file = "g1.toml"
cycles = 1

[[segment]]
cycles = 2
[segment.gait]
name = "still"
period = 0.5
[segment.gait.left]
down = false
gamma = 0.4
d = 0.27
[segment.gait.right]
down = false
gamma = -0.4
d = 0.345

[[segment]]
file = "g1.toml"
cycles = 1
''')
    # after a whole cycle of gait1 the right leg (half a cycle behind) is in its COAST at
    # d2 = d_end = 0.42 m, and "still" holds d2 = 0.345 m: refused
    with pytest.raises(ParameterError, match=r"segment\[2\]: .*d2 would jump"):
        load_gait(tmp_path / "seq.toml")
    text = (tmp_path / "seq.toml").read_text().replace("d = 0.345", "d = 0.42")
    (tmp_path / "seq.toml").write_text(text)
    seq = load_gait(tmp_path / "seq.toml")
    assert isinstance(seq, SequenceGait) and seq.name == "tour"
    assert seq.period == pytest.approx(2 + 1 + 1 + 1)
    assert [p.source for p in seq.parts] == ["gait = gait2", "file = g1.toml", "inline",
                                             "file = g1.toml"]
    save_gait(seq, tmp_path / "back.toml")
    back = load_gait(tmp_path / "back.toml")
    assert back == seq
    for u, v in zip(back.path.table(), seq.path.table(), strict=True):
        assert np.array_equal(u, v)
    assert back.schedule == seq.schedule


def test_a_sequence_file_names_the_bad_segment(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[[segment]]\ngait = "gait2"\ncycles = 1\n\n[[segment]]\ngait = "gait3"\n'
                 'cycles = 1\n')
    with pytest.raises(ParameterError, match=r"gait file '.*bad.toml': segment\[1\]\.gait: "
                                             r"got 'gait3', expected one of gait1"):
        load_gait(p)
    p.write_text('[[segment]]\ngait = "gait2"\nfile = "x.toml"\ncycles = 1\n')
    with pytest.raises(ParameterError, match=r"segment\[0\]: .*exactly one of gait"):
        load_gait(p)
    p.write_text('[[segment]]\ngait = "gait2"\ncycles = 1\ncylces = 2\n')
    with pytest.raises(ParameterError, match=r"segment\[0\]\.cylces"):
        load_gait(p)


def test_the_mirrored_sequence_mirrors_the_motion():
    seq = gait_sequence([("gait2", 2), ("coast", 1)])
    a = simulate(ROBOT, seq)
    b = simulate(ROBOT, seq.mirrored())
    assert np.abs(b.q[-1, :3] - a.q[-1, :3] * np.array([1, -1, -1])).max() < 1e-9


def test_a_member_with_layered_pieces_runs_as_it_does_alone():
    # Fourier legs are one layer per harmonic over the whole period: laid end to end they
    # must still add up in every cycle
    from rollerblader.gaits import FourierLeg, FourierSeries

    left = FourierLeg(FourierSeries(0.35, (0.05, 0.0), (0.2, 0.03)),
                      FourierSeries(0.345, (-0.06, 0.01), (0.0, 0.0)))
    right = FourierLeg(FourierSeries(-0.35, (0.0, 0.02), (0.12, 0.0)),
                       FourierSeries(0.345, (0.0, 0.0), (0.04, 0.0)))
    g = Gait("layered", left, right, 1.0)
    seq = gait_sequence([(g, 3)])
    t = np.linspace(0.0, 3.0, 301)
    assert np.abs(seq.shape(t).r - g.shape(t).r).max() < 1e-12
    a = simulate(ROBOT, seq)
    b = simulate(ROBOT, g, cycles=3)
    assert np.abs(a.q[-1, :3] - b.q[-1, :3]).max() < 1e-9
