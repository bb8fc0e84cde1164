"""Sweeps end to end on Dask: rows equal single simulations, failures are rows, nothing is
lost to a killed worker or Ctrl-C, --resume adds only the missing rows, the same spec gives
the same rows, and a scheduler address runs the same code path."""

import math
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sweep_helpers import cli, write_spec

from rollerblader import Robot, RollerbladerError, get_gait
from rollerblader.simulation import simulate
from rollerblader.sweep.engine import EngineOptions
from rollerblader.sweep.run import RESULT_COLUMNS, context_of, run_key, run_sweep
from rollerblader.sweep.spec import load_spec, parse_spec
from rollerblader.sweep.store import TRAJECTORY_DIR, read_trajectory

SYM_PHASE = 1.5 * math.pi   # the symmetric gait's d phase; 0.0 on one leg is incompatible


def rows(folder) -> pd.DataFrame:
    return pd.read_parquet(folder).sort_values("key").reset_index(drop=True)


def expected_keys(spec) -> set[str]:
    ctx = context_of(spec)
    return {run_key(ctx, v) for v in spec.runs()}


def test_rows_equal_single_simulate_runs_of_the_same_parameters(client, tmp_path):
    spec = parse_spec({"gait": "asymmetric", "cycles": 3,
                       "grid": {"left.gamma.amplitude": [0.15, 0.3], "robot.M": [3.0, 5.0]}})
    report = run_sweep(spec, tmp_path / "out", options=EngineOptions(client=client))
    assert (report.runs, report.ok, report.failed, report.skipped) == (4, 4, 0, 0)
    df = rows(tmp_path / "out")
    assert list(df.columns) == ["left.gamma.amplitude", "robot.M", *RESULT_COLUMNS]
    base = get_gait("asymmetric")
    for _, row in df.iterrows():
        # the gait built by hand, not through the sweep's paths
        gait = replace(base, left=replace(base.left, gamma=replace(
            base.left.gamma, amplitude=row["left.gamma.amplitude"])))
        s = simulate(Robot(M=row["robot.M"]), gait, cycles=3).summary()
        assert row["status"] == "ok" and row["message"] == ""
        for col, want in [("final_x", s["final_pose"]["x"]), ("final_y", s["final_pose"]["y"]),
                          ("final_theta", s["final_pose"]["theta"]),
                          ("dx_per_cycle", s["displacement_per_cycle"]["x"]),
                          ("dy_per_cycle", s["displacement_per_cycle"]["y"]),
                          ("dtheta_per_cycle", s["displacement_per_cycle"]["theta"]),
                          ("energy_final", s["energy"]["final"]),
                          ("max_constraint_residual", s["max_constraint_residual"])]:
            assert abs(row[col] - want) <= 1e-12, col
        assert not row["periodic"] and math.isnan(row["settled_dx"])
        assert 0 < row["wall_s"] < 60
    assert report.simulated_s == 4 * 3.0


def test_a_failing_run_is_a_row_and_the_others_succeed(client, tmp_path):
    spec = parse_spec({"gait": "symmetric", "cycles": 2,
                       "grid": {"right.d.phase": [SYM_PHASE, 0.0], "robot.M": [3.0, 4.0]}})
    report = run_sweep(spec, tmp_path / "out", options=EngineOptions(client=client))
    assert (report.ok, report.failed) == (2, 2)
    df = rows(tmp_path / "out")
    bad = df[df["right.d.phase"] == 0.0]
    good = df[df["right.d.phase"] == SYM_PHASE]
    assert (bad["status"] == "failed").all() and (good["status"] == "ok").all()
    for msg in bad["message"]:
        assert msg.startswith("SingularConfigurationError: symmetric: at t = 0 s")
        assert "\n" not in msg
    assert bad[["final_x", "dx_per_cycle", "energy_final"]].isna().all().all()
    assert bad["periodic"].isna().all()
    for _, row in good.iterrows():                    # settled body-frame figures
        per = simulate(Robot(M=row["robot.M"]), get_gait("symmetric"),
                       cycles=2).summary()["periodic"]
        assert row["periodic"] and per["settled"]
        assert abs(row["settled_dx"] - per["displacement_per_cycle"]["x"]) <= 1e-12
        assert abs(row["settled_dtheta"] - per["displacement_per_cycle"]["theta"]) <= 1e-12


def test_the_same_spec_gives_the_same_rows(client, tmp_path):
    data = {"gait": "asymmetric", "cycles": 2,
            "sample": {"n": 6, "seed": 3, "right.gamma.amplitude": [0.05, 0.2],
                       "robot.m": [0.2, 0.5]}}
    a = run_sweep(parse_spec(data), tmp_path / "a", options=EngineOptions(client=client,
                                                                          chunk_size=1))
    b = run_sweep(parse_spec(data), tmp_path / "b", options=EngineOptions(client=client,
                                                                          chunk_size=4))
    assert a.ok == b.ok == 6
    ra, rb = rows(tmp_path / "a"), rows(tmp_path / "b")
    pd.testing.assert_frame_equal(ra.drop(columns="wall_s"), rb.drop(columns="wall_s"))
    assert set(ra["key"]) == expected_keys(parse_spec(data))


def test_trajectories_are_written_beside_the_dataset(client, tmp_path):
    spec = parse_spec({"gait": "asymmetric", "cycles": 1, "rate": 50.0, "rtol": 1e-8,
                       "grid": {"robot.M": [3.0, 4.0]}})
    run_sweep(spec, tmp_path / "out", options=EngineOptions(client=client), trajectories=True)
    df = rows(tmp_path / "out")
    assert len(df) == 2                                  # the dataset holds the rows only
    assert len(list((tmp_path / "out" / TRAJECTORY_DIR).glob("*.parquet"))) == 2
    for _, row in df.iterrows():
        tr = read_trajectory(tmp_path / "out", row["key"])
        res = simulate(Robot(M=row["robot.M"]), get_gait("asymmetric"), cycles=1, rate=50.0,
                       rtol=1e-8)
        assert np.array_equal(tr["t"].to_numpy(), res.t)
        assert np.array_equal(tr["x"].to_numpy(), res.q[:, 0])
        assert tr["x"].iloc[-1] == row["final_x"]


def _stop_after_first_part(folder, pids, deadline=240.0):
    """Wait for the first part file, then SIGSTOP the workers (nothing more can finish);
    returns the number of part files at that moment."""
    t0 = time.monotonic()
    while not list(folder.glob("part-*.parquet")):
        if time.monotonic() - t0 > deadline:
            raise AssertionError("no part file appeared")
        time.sleep(0.002)
    for pid in pids:
        os.kill(pid, signal.SIGSTOP)
    return len(list(folder.glob("part-*.parquet")))


MANY = """
gait = "asymmetric"
cycles = 4
[grid]
"left.gamma.amplitude" = { start = 0.1, stop = 0.3, num = 10 }
"robot.M" = { start = 2.0, stop = 6.0, num = 6 }
"""


def test_a_worker_killed_mid_sweep_loses_nothing_and_duplicates_nothing(client, tmp_path):
    spec = load_spec(write_spec(tmp_path, MANY))
    out = tmp_path / "out"
    pids = list(client.run(os.getpid).values())
    seen = {}

    def saboteur():
        seen["parts"] = _stop_after_first_part(out, pids)
        os.kill(pids[0], signal.SIGKILL)
        os.kill(pids[1], signal.SIGCONT)

    th = threading.Thread(target=saboteur)
    th.start()
    try:
        report = run_sweep(spec, out, options=EngineOptions(client=client, chunk_size=2))
    finally:
        th.join()
        for pid in pids[1:]:
            os.kill(pid, signal.SIGCONT)
    assert seen["parts"] < 30                            # killed mid-sweep
    df = pd.read_parquet(out)
    assert len(df) == 60 and df["key"].is_unique         # every run exactly once
    assert set(df["key"]) == expected_keys(spec)
    assert (df["status"] == "ok").all() and report.ok == 60
    client.wait_for_workers(2, timeout=60)
    assert pids[0] not in set(client.run(os.getpid).values())


def test_ctrl_c_leaves_a_resumable_folder_and_resume_adds_only_the_missing_rows(client,
                                                                               tmp_path):
    spec_path = write_spec(tmp_path, MANY)
    out = tmp_path / "out"
    pids = list(client.run(os.getpid).values())
    address = client.scheduler.address
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", "sweep",
                             str(spec_path), "--out", str(out), "--scheduler", address,
                             "--chunk-size", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        n_parts = _stop_after_first_part(out, pids)
        proc.send_signal(signal.SIGINT)                   # Ctrl-C
    finally:
        for pid in pids:
            os.kill(pid, signal.SIGCONT)
    try:
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=60)
        assert time.monotonic() - t0 < 10                 # Ctrl-C is prompt
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert n_parts < 30
    assert "interrupted;" in err and "continue with --resume" in err
    # consistent: whole part files only, no temporaries, readable by pandas
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    before = {p.name: p.read_bytes() for p in out.glob("part-*.parquet")}
    first = pd.read_parquet(out)
    k = len(first)
    assert 0 < k < 60 and first["key"].is_unique
    assert f"{k} of 60 runs are in" in err
    # resuming skips the k runs there and adds the others
    res = cli("sweep", spec_path, "--out", out, "--scheduler", address, "--resume")
    assert res.returncode == 0, res.stderr
    assert f"({60 - k} ok, 0 failed, {k} already in" in res.stdout
    after = pd.read_parquet(out)
    assert len(after) == 60 and after["key"].is_unique
    assert set(after["key"]) == expected_keys(load_spec(spec_path))
    for name, data in before.items():                     # earlier rows untouched
        assert (out / name).read_bytes() == data
    # a second resume has nothing left to do
    again = cli("sweep", spec_path, "--out", out, "--scheduler", address, "--resume")
    assert again.returncode == 0 and "(0 ok, 0 failed, 60 already in" in again.stdout


def test_resume_refuses_a_different_spec_and_a_new_sweep_refuses_a_used_folder(client,
                                                                               tmp_path):
    data = {"gait": "asymmetric", "cycles": 1, "grid": {"robot.M": [3.0, 4.0]}}
    out = tmp_path / "out"
    run_sweep(parse_spec(data), out, options=EngineOptions(client=client))
    with pytest.raises(RollerbladerError, match=r"--resume: .* holds a sweep of a different "
                                                r"spec: spec\.cycles: 2\.0 here, 1\.0 in the "
                                                r"folder"):
        run_sweep(parse_spec({**data, "cycles": 2}), out, resume=True)
    with pytest.raises(RollerbladerError, match=r"spec\.axes\[0\]\.values\[1\]: 5\.0 here"):
        run_sweep(parse_spec({**data, "grid": {"robot.M": [3.0, 5.0]}}), out, resume=True)
    with pytest.raises(RollerbladerError, match=r"--out .*: already holds a sweep; add "
                                                r"--resume"):
        run_sweep(parse_spec(data), out)
    (tmp_path / "other").mkdir()
    with pytest.raises(RollerbladerError, match=r"--resume: .* holds no sweep to resume"):
        run_sweep(parse_spec(data), tmp_path / "other", resume=True)
    assert list((tmp_path / "other").iterdir()) == []


def test_identical_runs_are_refused_before_anything_is_written(tmp_path):
    spec = parse_spec({"gait": "asymmetric", "cycles": 1,
                       "sample": {"n": 3, "seed": 0, "robot.M": [4.0, 4.0]}})
    with pytest.raises(RollerbladerError, match=r"sample: runs 0 and 1 have the same "
                                                r"parameters \(robot\.M = 4\)"):
        run_sweep(spec, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_the_cli_on_its_own_local_cluster_and_on_a_scheduler_address_gives_the_same_rows(
        client, tmp_path):
    spec = write_spec(tmp_path, 'gait = "gait1"\ncycles = 2\n[grid]\n'
                      '"left.d_end" = [0.38, 0.42]\n"right.gamma" = [-0.4, -0.3]\n')
    local = cli("sweep", spec, "--out", tmp_path / "local", "--workers", "2")
    assert local.returncode == 0, local.stderr
    assert "dask LocalCluster of 2 worker(s)" in local.stderr
    assert local.stdout.startswith("sweep: 4 runs (4 ok, 0 failed); 8 simulated s in ")
    assert "warn" not in local.stderr.lower()
    assert "simulated s per wall s" in local.stdout
    remote = cli("sweep", spec, "--out", tmp_path / "remote", "--scheduler",
                 client.scheduler.address)
    assert remote.returncode == 0, remote.stderr
    assert f"dask scheduler {client.scheduler.address}" in remote.stderr
    a, b = rows(tmp_path / "local"), rows(tmp_path / "remote")
    pd.testing.assert_frame_equal(a.drop(columns="wall_s"), b.drop(columns="wall_s"))
    assert (tmp_path / "local" / "_spec.toml").read_text() == spec.read_text()


def test_ctrl_c_to_the_whole_process_group_stops_a_local_cluster_promptly(tmp_path):
    """As a terminal's Ctrl-C: SIGINT to the command and its worker processes at once."""
    spec = write_spec(tmp_path, 'gait = "asymmetric"\ncycles = 100\n[sample]\nn = 200\n'
                      'seed = 0\n"robot.M" = [2.0, 6.0]\n')
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", "sweep",
                             str(spec), "--out", str(out), "--workers", "2",
                             "--chunk-size", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    try:
        t0 = time.monotonic()
        while not list(out.glob("part-*.parquet")):
            assert proc.poll() is None and time.monotonic() - t0 < 120
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGINT)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=60)
        stop_s = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert stop_s < 3.6, stop_s         # no wait for running tasks (a graceful close: 4 s)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert "continue with --resume" in err
    t0 = time.monotonic()
    while True:                          # the workers (and their forkserver) go away
        ps = subprocess.run(["ps", "-o", "pid=,stat=,args=", "-g", str(proc.pid)],
                            capture_output=True, text=True).stdout.splitlines()
        left = [line for line in ps if line.strip() and "Z" not in line.split()[1]]
        if not left or time.monotonic() - t0 > 10:
            break
        time.sleep(0.1)
    assert not left, left
    df = pd.read_parquet(out)
    assert 0 < len(df) < 200 and df["key"].is_unique


def test_an_output_folder_that_cannot_be_written_is_one_clear_error(tmp_path):
    if os.geteuid() == 0:
        locked = Path("/proc/rollerblader-sweep-test")       # root may write anywhere else
    else:
        locked = tmp_path / "ro" / "out"
        locked.parent.mkdir()
        locked.parent.chmod(0o555)
    spec = parse_spec({"gait": "asymmetric", "cycles": 1, "grid": {"robot.M": [3.0]}})
    with pytest.raises(RollerbladerError, match=r"^--out '.*': cannot create it \("):
        run_sweep(spec, locked)
