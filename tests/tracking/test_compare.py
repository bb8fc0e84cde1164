"""Comparing a real run with the simulation: alignment, gaps, drift, per-cycle motion."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rollerblader import RollerbladerError
from rollerblader.tracking import (
    CompareOptions,
    Experiment,
    compare,
    comparison_figure,
    demo_trajectory,
    save_figure,
    track_figure,
)


def _sim(kind: str, duration: float = 8.0) -> Experiment:
    return Experiment.from_trajectory(demo_trajectory(kind, duration=duration),
                                      {"period": "1.0"})


def _experiment(sim: Experiment, *, pre: float, place: tuple[float, float, float],
                seed: int = 0, rate: float = 10.0, noise: float = 0.002,
                heading_noise: float = math.radians(0.5), drop: float = 0.1,
                jitter: float = 0.005, speed: float = 1.0, drift: float = 0.0,
                branch: float = 0.0, post: float = 0.5) -> Experiment:
    """What a camera would record: the simulation started ``pre`` s into the video, placed
    at ``place`` on the floor, sampled unevenly with noise, dropped frames and wrapped theta.
    ``speed`` scales the motion (slip), ``drift`` adds a heading drift [rad/s]."""
    rng = np.random.default_rng(seed)
    te = np.arange(0.0, sim.duration + pre + post, 1.0 / rate)
    te = np.sort(te + rng.normal(0.0, jitter, te.size))
    te = te[rng.random(te.size) > drop]
    ts = np.clip(te - pre, 0.0, None)
    s = np.column_stack([np.interp(speed * ts, sim.t, c) for c in (sim.x, sim.y, sim.theta)])
    s[:, 2] += drift * ts
    c, sn = math.cos(place[2]), math.sin(place[2])
    x = place[0] + c * s[:, 0] - sn * s[:, 1] + rng.normal(0, noise, te.size)
    y = place[1] + sn * s[:, 0] + c * s[:, 1] + rng.normal(0, noise, te.size)
    th = s[:, 2] + place[2] + branch + rng.normal(0, heading_noise, te.size)
    return Experiment(te, x, y, np.unwrap(np.angle(np.exp(1j * th))))


@pytest.mark.parametrize("seed, kind", list(enumerate(["wander", "undulate", "spin", "circle"])))
def test_comparison_recovers_a_known_time_offset_and_initial_pose(seed, kind):
    sim = _sim(kind)
    place = (0.8, -0.3, 2.0)
    exp = _experiment(sim, pre=1.37, place=place, seed=seed)
    cmp = compare(sim, exp)
    # a fifth of the 0.1 s between frames (over 60 noise draws the worst was 0.015 s, on
    # the circle, whose steady motion says least about timing)
    assert cmp.time_offset == pytest.approx(-1.37, abs=0.02)
    assert cmp.start_pose[:2] == pytest.approx(place[:2], abs=0.003)
    assert cmp.start_pose[2] == pytest.approx(place[2], abs=math.radians(0.5))
    assert cmp.branch_offset == 0.0
    # the same run: only the measurement noise is left
    assert cmp.rms_path_gap < 0.01 and cmp.final_gap < 0.02
    assert abs(cmp.heading_drift_rate) < math.radians(0.2)
    assert cmp.sim_cycle.cycles == 8


def test_comparison_finds_the_square_markers_90_degree_branch():
    sim = _sim("wander")
    exp = _experiment(sim, pre=0.6, place=(0.1, 0.2, 0.3), branch=-math.pi / 2)
    cmp = compare(sim, exp)
    assert cmp.branch_offset == pytest.approx(math.pi / 2)
    assert cmp.start_pose[2] == pytest.approx(0.3, abs=math.radians(0.5))
    assert cmp.rms_path_gap < 0.01


def test_heading_drift_rate_and_displacement_per_cycle_of_each():
    sim = _sim("undulate")
    exp = _experiment(sim, pre=1.0, place=(0.0, 0.0, 0.0), speed=0.8,
                      drift=math.radians(2.0), noise=0.0, heading_noise=0.0, drop=0.0)
    cmp = compare(sim, exp, CompareOptions(time_offset=-1.0))
    assert not cmp.time_offset_estimated and cmp.time_offset == -1.0
    assert math.degrees(cmp.heading_drift_rate) == pytest.approx(2.0, abs=0.3)
    s, e = cmp.sim_cycle, cmp.exp_cycle
    assert s.cycles == e.cycles == 8
    assert s.forward == pytest.approx(0.25 * 7.5 / 8, rel=0.05)    # ramped start
    assert e.distance / s.distance == pytest.approx(0.8, abs=0.06)
    assert cmp.final_gap > 0.2                       # a slower robot ends up behind
    d = cmp.summary()
    assert d["exp_to_sim_distance_ratio"] == pytest.approx(e.distance / s.distance)
    assert "heading drift" in cmp.report() and str(cmp) == cmp.report()
    assert json.loads(json.dumps(d)) == d  # what compare --json writes
    assert f"final-pose gap   {100 * d['final_gap_m']:.1f} cm" in cmp.report()


def test_best_alignment_removes_the_pose_offset_and_keeps_the_shape_gap():
    sim = _sim("circle", duration=6.0)
    exp = _experiment(sim, pre=0.0, place=(2.0, 1.0, -1.0), noise=0.0, heading_noise=0.0,
                      drop=0.0, jitter=0.0)
    for mode in ("start", "best"):
        cmp = compare(sim, exp, CompareOptions(align=mode, time_offset=0.0))
        assert cmp.rms_path_gap < 1e-3
    none = compare(sim, exp, CompareOptions(align="none", time_offset=0.0))
    assert none.rms_path_gap > 1.0


def test_period_comes_from_the_simulation_file_or_the_options():
    sim = _sim("undulate", duration=6.0)
    exp = _experiment(sim, pre=0.5, place=(0, 0, 0))
    assert compare(sim, exp).period_source.startswith("the simulation's 'period'")
    cmp = compare(sim, exp, CompareOptions(period=2.0))
    assert cmp.period == 2.0 and cmp.sim_cycle.cycles == 3


def test_runs_that_do_not_move_give_a_clear_error():
    t = np.linspace(0, 5, 51)
    still = Experiment(t, 0 * t, 0 * t, 0 * t)
    with pytest.raises(RollerbladerError, match="does not move"):
        compare(_sim("undulate"), still)


def test_offsets_outside_the_allowed_range_give_a_clear_error():
    sim = _sim("undulate")
    exp = _experiment(sim, pre=0.0, place=(0, 0, 0)).shifted(100.0)   # clock 100 s off
    with pytest.raises(RollerbladerError, match="cannot overlap"):
        compare(sim, exp, CompareOptions(max_offset=10.0))
    assert compare(sim, exp).time_offset == pytest.approx(-100.0, abs=0.01)


def test_overlay_figures_are_written(tmp_path):
    sim = Experiment.from_trajectory(demo_trajectory("wander", duration=5.0))
    exp = _experiment(sim, pre=0.5, place=(0.3, 0.3, 0.5), speed=0.9)
    cmp = compare(sim, exp)
    for layout in ("grid", "rows"):
        path = tmp_path / f"cmp-{layout}.png"
        save_figure(comparison_figure(cmp, title="test", layout=layout), path)
        assert path.stat().st_size > 20_000
    save_figure(track_figure(exp, lost_times=np.array([1.0])), tmp_path / "track.pdf")
    assert (tmp_path / "track.pdf").stat().st_size > 5_000
    with pytest.raises(RollerbladerError, match="plot file"):
        save_figure(track_figure(exp), tmp_path / "x.gif")


def test_a_given_time_offset_still_finds_the_heading_branch():
    sim = _sim("wander")
    exp = _experiment(sim, pre=0.8, place=(0.0, 0.0, 1.0), branch=math.pi / 2)
    cmp = compare(sim, exp, CompareOptions(time_offset=-0.8))
    assert cmp.branch_offset == pytest.approx(-math.pi / 2)
    assert cmp.rms_path_gap < 0.01
