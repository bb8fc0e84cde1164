"""Batches that keep their finished runs, and long runs streamed in bounded memory."""

import io
import math

import numpy as np
import pytest

from rollerblader import ParameterError, Robot, Trajectory, get_gait
from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg
from rollerblader.simulation import (
    BatchResult,
    CsvSink,
    FailedRun,
    RunStatus,
    simulate,
    simulate_many,
)

ROBOT = Robot()


def _incompatible():
    """Through gamma1 = gamma2 = 0 with d1dot + d2dot != 0 there: the blades cannot follow."""
    return Gait("incompatible", SinusoidalLeg(Sinusoid(0.0, 0.3), Sinusoid(0.345, 0.075)),
                SinusoidalLeg(Sinusoid(0.0, -0.3), Sinusoid(0.345, 0.05)), 1.0)


def _variants():
    base = get_gait("asymmetric")
    return [Gait(f"v{a}", SinusoidalLeg(Sinusoid(0.35, a), base.left.d), base.right, 1.0)
            for a in (0.1, 0.2)]


def test_a_failing_run_is_recorded_and_the_others_are_kept():
    gaits = [_variants()[0], _incompatible(), _variants()[1]]
    batch = simulate_many(ROBOT, gaits, workers=1, cycles=2)
    assert isinstance(batch, BatchResult) and len(batch) == 3
    assert [r.success for r in batch] == [True, False, True]
    bad = batch[1]
    assert isinstance(bad, FailedRun) and bad.status == RunStatus.SINGULAR
    assert "singular" in bad.message and bad.error == "SingularConfigurationError"
    assert len(batch.ok) == 2 and len(batch.failed) == 1
    df = batch.to_pandas()
    assert list(df["status"]) == ["ok", "failed", "ok"]
    assert math.isnan(df["final_x"].iloc[1]) or df["final_x"].iloc[1] is None
    for i in (0, 2):
        assert df["final_x"].iloc[i] == batch[i].q[-1, 0]
        assert df["M"].iloc[i] == ROBOT.M


def test_batch_runs_equal_single_runs_on_a_local_dask_cluster():
    gaits = _variants()
    batch = simulate_many(ROBOT, gaits, workers=2, cycles=2, chunk_size=1)
    assert all(r.success for r in batch)
    for g, r in zip(gaits, batch, strict=True):
        single = simulate(ROBOT, g, cycles=2)
        np.testing.assert_array_equal(r.q, single.q)
        assert r.gait.name == g.name


def test_batch_input_is_checked_before_any_run():
    with pytest.raises(ParameterError, match="one robot or one per gait"):
        simulate_many([ROBOT, ROBOT], _variants() + _variants(), workers=1)
    with pytest.raises(ParameterError, match=r"gaits\[1\]"):
        simulate_many(ROBOT, [_variants()[0], "asymmetric"], workers=1)


def test_streamed_csv_equals_the_kept_samples():
    gait = get_gait("gait2")
    buf = io.StringIO()
    full = simulate(ROBOT, gait, cycles=3, output=CsvSink(buf))
    path_rows = np.loadtxt(io.StringIO(buf.getvalue()), delimiter=",", skiprows=1)
    assert path_rows.shape[0] == len(full.t) == full.n_samples
    np.testing.assert_allclose(path_rows[:, 1:8], full.q, rtol=1e-11, atol=1e-12)
    np.testing.assert_array_equal(path_rows[:, 15:17].astype(bool), full.contacts)


def test_decimated_result_keeps_exact_summary_figures(tmp_path):
    gait = get_gait("gait2")
    full = simulate(ROBOT, gait, cycles=6)
    thin = simulate(ROBOT, gait, cycles=6, max_samples=40)
    assert thin.sample_stride > 1 and len(thin.t) <= 41
    assert thin.t[-1] == full.t[-1]
    np.testing.assert_array_equal(thin.q[-1], full.q[-1])
    np.testing.assert_array_equal(thin.cycle_q, full.cycle_q)
    assert thin.extremes == full.extremes
    assert thin.extremes["energy_max"] == float(full.energy.max())
    assert thin.summary()["periodic"] == full.summary()["periodic"]
    assert len(thin.events) == len(full.events) == 1 + 4 * 6
    thin.to_csv(tmp_path / "thin.csv")
    back = Trajectory.from_csv(tmp_path / "thin.csv")
    np.testing.assert_allclose(back.q, thin.q, rtol=1e-11, atol=1e-12)


def test_a_run_in_windows_matches_the_sum_of_its_cycles():
    """Linear-time windows: 40 cycles give the per-cycle motion of the periodic regime
    every cycle (symmetric is periodic from the start)."""
    res = simulate(ROBOT, get_gait("symmetric"), cycles=40, max_samples=100)
    d = res.cycle_displacements()
    assert d.shape == (40, 3)
    np.testing.assert_allclose(d[:, 0], d[0, 0], rtol=1e-9)
    assert res.q[-1, 0] == pytest.approx(40 * d[0, 0], rel=1e-9)


def test_gaits_faster_than_any_servo_are_refused():
    T = 1e-6
    d = Sinusoid(0.345, 0.075, T, 1.5 * math.pi)
    fast = Gait("fast", SinusoidalLeg(Sinusoid(0.0, 0.3, T), d),
                SinusoidalLeg(Sinusoid(0.0, -0.3, T), d), T)
    with pytest.raises(ParameterError, match=r"gait.period.*at least"):
        simulate(ROBOT, fast)


def test_the_simulate_command_streams_every_sample_of_a_long_run(tmp_path, capsys):
    from rollerblader.cli import simulate as cli_simulate
    from rollerblader.cli.main import main

    out = tmp_path / "long.csv"
    cycles = 600  # 60,001 samples at 100 Hz: more than the command keeps in memory
    assert cli_simulate.KEEP_SAMPLES < 100 * cycles + 1
    assert main(["simulate", "symmetric", "--cycles", str(cycles), "--out", str(out),
                 "--json", str(tmp_path / "long.json"), "--quiet"]) == 0
    rows = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(0, 1, 2))
    assert rows.shape[0] == 100 * cycles + 1
    np.testing.assert_allclose(rows[:, 0], np.arange(rows.shape[0]) / 100.0, atol=1e-9)
    d = simulate(ROBOT, get_gait("symmetric"), cycles=1).q[-1, 0]
    assert rows[-1, 1] == pytest.approx(cycles * d, rel=1e-8)
    assert np.abs(rows[:, 2]).max() < 1e-9


def test_a_long_run_says_up_front_how_long_it_will_take(monkeypatch, capsys):
    import sys

    monkeypatch.setattr(sys.modules["rollerblader.simulation.simulate"], "LONG_RUN_S", 0.0)
    simulate(ROBOT, get_gait("symmetric"), cycles=4, progress=None)
    err = capsys.readouterr().err
    assert "4 cycles will take about" in err and "ms per cycle" in err
    simulate(ROBOT, get_gait("symmetric"), cycles=4, progress=False)
    assert capsys.readouterr().err == ""


def test_the_event_log_reads_back_what_was_appended_across_blocks():
    from rollerblader.simulation.result import ContactChange, EventLog

    log = EventLog()
    made = []
    for i in range(2 * EventLog._BLOCK + 5):
        mode = ("both", "left", "right", "none")[i % 4]
        k = {"both": 1, "left": 2, "right": 2, "none": 3}[mode]
        p = tuple(float(i + j) for j in range(k))
        e = ContactChange(0.01 * i, ("touchdown", "liftoff")[i % 2], i % 2, mode, mode,
                          float(i), float(i) + 0.5, tuple(range(7)), tuple(range(1, 8)),
                          p, p[::-1], bool(i % 3 == 0))
        log.append(e)
        made.append(e)
    log.trim()
    assert len(log) == len(made)
    for i in (0, 1, 17, EventLog._BLOCK - 1, EventLog._BLOCK, len(made) - 1):
        assert log[i] == made[i]
    assert log.count("touchdown") == sum(e.kind == "touchdown" for e in made)
    assert log.energy_change("liftoff") == pytest.approx(
        sum(e.energy_change for e in made if e.kind == "liftoff"))


def test_the_json_summary_is_strict_json(tmp_path):
    """No NaN or Infinity (which strict parsers refuse): the start has no momenta before."""
    import json

    res = simulate(ROBOT, get_gait("gait2"), cycles=2)
    assert res.start.momenta_before == ()
    path = tmp_path / "s.json"
    res.to_json(path)

    def refuse(name):
        raise AssertionError(f"{name} in the JSON summary")

    data = json.loads(path.read_text(), parse_constant=refuse)
    assert data["events"][0]["momenta_before"] == []
