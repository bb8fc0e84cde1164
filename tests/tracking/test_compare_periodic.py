"""``compare`` on a periodic gait: the velocity correlation repeats every half period, so the
time offset must be chosen among near-equal peaks, said to be ambiguous, and the per-cycle
block must count every cycle of the run (issue 8, item 11)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rollerblader.cli.main import main
from rollerblader.tracking import CompareOptions, Experiment, compare, read_experiment

# symmetric-paper with gamma amplitudes 1.5 % larger. (Robot parameters cannot make the
# speeds differ here: with both blades down and gamma2 = -gamma1 the motion is fixed by
# the blade constraints alone, so every mass and b give the same path.)
FASTER_LEGS = """name = "symmetric-paper-wide"
period = 1.0
[left]
gamma = { offset = 0.0, amplitude = -0.3045 }
d = { offset = 0.345, amplitude = 0.075, phase = 4.71238898038469 }
[right]
gamma = { offset = 0.0, amplitude = 0.3045 }
d = { offset = 0.345, amplitude = 0.075, phase = 4.71238898038469 }
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("periodic")
    gait = tmp / "wide.toml"
    gait.write_text(FASTER_LEGS)
    sim, exp = tmp / "sim.csv", tmp / "exp.csv"
    assert main(["simulate", "symmetric-paper", "--cycles", "3", "--out", str(sim),
                 "--json", str(tmp / "sim.json"), "--quiet"]) == 0
    assert main(["simulate", str(gait), "--cycles", "3", "--out", str(exp), "--quiet"]) == 0
    return tmp, sim, exp


def test_the_two_runs_differ_in_speed_by_about_one_and_a_half_percent(runs):
    _, sim, exp = runs
    s, e = read_experiment(sim), read_experiment(exp)
    assert s.t[-1] == e.t[-1] == pytest.approx(3.0)
    assert abs(e.x[-1] / s.x[-1] - 1.0) == pytest.approx(0.015, abs=0.003)


def test_runs_started_together_get_offset_zero_not_a_period_and_say_it_is_ambiguous(
        runs, capsys):
    tmp, sim, exp = runs
    given, est = tmp / "given.json", tmp / "est.json"
    assert main(["compare", str(sim), str(exp), "--json", str(est)]) == 0
    out = capsys.readouterr().out
    assert main(["compare", str(sim), str(exp), "--time-offset", "0", "--json",
                 str(given)]) == 0
    d, g = json.loads(est.read_text()), json.loads(given.read_text())
    assert d["time_offset_s"] == pytest.approx(0.0, abs=1e-3)
    # the final-pose gap is the one measured with the offset given: the slower run ends
    # 1.5 % of the 4.75 m short (from the two files' end points), less the shift that
    # aligned the starts (both go straight along -x with no turn)
    assert d["final_gap_m"] == pytest.approx(g["final_gap_m"], abs=1e-5)
    s, e = read_experiment(sim), read_experiment(exp)
    shift = g["experiment_start_pose"]["x_m"]
    assert g["final_gap_m"] == pytest.approx((e.x[-1] - s.x[-1]) - shift, abs=5e-4)
    assert 0.05 < g["final_gap_m"] < 0.08
    conf = d["time_offset_confidence"]
    assert conf["ambiguous"] is True and conf["resolved_by"] == "the smallest offset"
    # the near-equal peaks are half a period apart (the symmetric gait's velocity repeats
    # every T/2) and include the whole period the old estimate picked
    cands = np.array(conf["candidates_s"])
    assert np.diff(cands) == pytest.approx(0.5, abs=0.02)
    assert np.any(np.abs(cands - 1.0) < 0.02)
    assert "AMBIGUOUS" in out and "the time offset is ambiguous" in out
    # period from the simulation's JSON summary beside its CSV; 3 cycles of 3 counted
    assert d["period_source"] == "the simulation's summary sim.json"
    assert d["sim_per_cycle"]["cycles"] == d["exp_per_cycle"]["cycles"] == 3
    assert "3 cycles" in out


def test_a_video_that_starts_before_the_robot_moves_is_placed_by_the_start_of_motion(runs):
    _, sim, exp = runs
    s, e = read_experiment(sim), read_experiment(exp)
    pre = 0.7  # the camera runs 0.7 s before the robot moves
    rest = np.arange(0.0, pre, 0.01)
    late = Experiment(np.concatenate([rest, e.t + pre]),
                      np.concatenate([np.zeros_like(rest), e.x]),
                      np.concatenate([np.zeros_like(rest), e.y]),
                      np.concatenate([np.zeros_like(rest), e.theta]))
    cmp = compare(s, late)
    assert cmp.time_offset == pytest.approx(-pre, abs=0.01)
    assert cmp.offset.onset == pytest.approx(-pre, abs=0.05)
    assert cmp.sim_cycle.cycles == 3


def test_a_clear_peak_is_not_called_ambiguous_and_reports_its_margin():
    # a path with no period: one clear peak, well above every other offset
    from rollerblader.tracking import demo_trajectory
    sim = Experiment.from_trajectory(demo_trajectory("wander", duration=6.0))
    exp = sim.shifted(-0.9)
    cmp = compare(sim, exp, CompareOptions(period=1.0))
    assert cmp.time_offset == pytest.approx(0.9, abs=0.01)
    assert not cmp.offset.ambiguous and cmp.offset.margin > 0.1
    assert cmp.offset.resolved_by == "the highest correlation"
    assert "above any other offset" in cmp.report()
