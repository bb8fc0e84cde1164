"""A sweep whose local cluster cannot start, or that loses the forkserver its workers are
forked from, recovers or stops with one line that says to --resume: never a Dask
traceback (issue 21, item 12). Real command, real LocalCluster, real SIGKILLs."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest
from sweep_helpers import cli, write_spec

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="the local workers come from a forkserver on Linux")

N_RUNS = 24
SPEC = (f'gait = "asymmetric"\ncycles = 2\n[sample]\nn = {N_RUNS}\nseed = 0\n'
        '"robot.M" = [2.0, 6.0]\n')
DEADLINE_S = 240.0   # for a whole sweep on a loaded 2-core machine


def forkservers(pid: int) -> list[psutil.Process]:
    """The multiprocessing forkservers among the children of process ``pid``."""
    try:
        children = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    out = []
    for c in children:
        try:
            if "forkserver" in " ".join(c.cmdline()):
                out.append(c)
        except (psutil.NoSuchProcess, psutil.ZombieProcess, psutil.AccessDenied):
            pass
    return out


def start_sweep(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    spec = write_spec(tmp_path, SPEC)
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", "sweep",
                             str(spec), "--out", str(out), "--workers", "2", "--chunk-size",
                             "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)
    return proc, out


def kill_forkservers(proc: subprocess.Popen, out: Path, until) -> int:
    """SIGKILL every forkserver the command starts while ``until()`` is false; the count."""
    killed: set[int] = set()
    t0 = time.monotonic()
    while not until() and proc.poll() is None:
        assert time.monotonic() - t0 < DEADLINE_S, "the sweep made no progress"
        for fs in forkservers(proc.pid):
            if fs.pid not in killed:
                with_suppress_kill(fs)
                killed.add(fs.pid)
        time.sleep(0.002)
    return len(killed)


def with_suppress_kill(p: psutil.Process) -> None:
    try:
        p.send_signal(signal.SIGKILL)
    except psutil.NoSuchProcess:
        pass


def finish(proc: subprocess.Popen) -> str:
    try:
        _, err = proc.communicate(timeout=DEADLINE_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    return err


def parts(out: Path) -> list[Path]:
    return list(out.glob("part-*.parquet"))


def assert_recovered_or_one_line(proc, err: str, out: Path, tmp_path: Path) -> None:
    """Either all rows are there (exit 0), or one line says to --resume, which then
    finishes the sweep."""
    # no traceback, and Dask's own words only inside the one line that names the cause
    assert "Traceback" not in err, err
    assert not [ln for ln in err.splitlines()
                if "Nanny failed" in ln and not ln.startswith("rollerblader sweep")], err
    if proc.returncode != 0:
        lines = [ln for ln in err.splitlines() if ln.startswith("rollerblader sweep")]
        assert proc.returncode == 1, err
        assert len(lines) == 1 and "--resume" in lines[0], err
        again = cli("sweep", tmp_path / "spec.toml", "--out", out, "--resume",
                    timeout=DEADLINE_S)
        assert again.returncode == 0, again.stderr
    df = pd.read_parquet(out)
    assert len(df) == N_RUNS and df["key"].is_unique and (df["status"] == "ok").all()


def test_a_forkserver_killed_while_the_cluster_starts(tmp_path):
    """Killed after _spec.toml is written and before the first part file."""
    proc, out = start_sweep(tmp_path)
    t0 = time.monotonic()
    while not (out / "_spec.toml").exists() or not forkservers(proc.pid):
        assert proc.poll() is None, proc.communicate()[1]
        assert time.monotonic() - t0 < DEADLINE_S
        time.sleep(0.002)
    assert not parts(out)
    for fs in forkservers(proc.pid):
        with_suppress_kill(fs)
    err = finish(proc)
    assert_recovered_or_one_line(proc, err, out, tmp_path)


def test_every_forkserver_killed_until_the_cluster_gives_up_or_runs(tmp_path):
    """The cluster cannot start from a forkserver at all (each one is killed at once)."""
    proc, out = start_sweep(tmp_path)
    n = kill_forkservers(proc, out, lambda: bool(parts(out)))
    err = finish(proc)
    assert n >= 1
    assert_recovered_or_one_line(proc, err, out, tmp_path)


def test_a_forkserver_killed_mid_sweep_costs_nothing(tmp_path):
    proc, out = start_sweep(tmp_path)
    t0 = time.monotonic()
    while not parts(out):
        assert proc.poll() is None, proc.communicate()[1]
        assert time.monotonic() - t0 < DEADLINE_S
        time.sleep(0.002)
    for fs in forkservers(proc.pid):
        with_suppress_kill(fs)
    err = finish(proc)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    assert len(pd.read_parquet(out)) == N_RUNS


def test_a_cluster_that_cannot_start_at_all_is_one_line_and_resume_finishes(tmp_path):
    """Every worker fails to start (a preload module that does not exist): three
    attempts, then one line naming the cause and --resume; exit 1, nothing but the spec
    in the folder; --resume on a working setup then runs every run."""
    spec = write_spec(tmp_path, 'gait = "asymmetric"\ncycles = 1\n[grid]\n'
                      '"robot.M" = [2.0, 3.0]\n')
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg",
           "DASK_DISTRIBUTED__WORKER__PRELOAD": '["rollerblader_no_such_module"]'}
    res = subprocess.run([sys.executable, "-m", "rollerblader.cli.main", "sweep", str(spec),
                          "--out", str(out), "--workers", "1"], capture_output=True,
                         text=True, env=env, timeout=DEADLINE_S)
    assert res.returncode == 1, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("rollerblader sweep: the local Dask cluster of 1 worker(s) "
                               "failed to start (3 attempts; the last: ")
    assert "rollerblader_no_such_module" in lines[0]
    assert lines[0].endswith(f"0 of 2 runs are in {str(out)!r}; continue with --resume")
    assert not parts(out)
    again = cli("sweep", spec, "--out", out, "--resume", timeout=DEADLINE_S)
    assert again.returncode == 0, again.stderr
    assert len(pd.read_parquet(out)) == 2


def test_the_command_leaves_no_forkserver_behind_when_it_exits(tmp_path):
    """The forkserver is stopped before the command exits (left alone it would tear down
    for a second or more after, holding the command's output pipes open)."""
    spec = write_spec(tmp_path, 'gait = "asymmetric"\ncycles = 1\n[grid]\n'
                      '"robot.M" = [2.0, 3.0]\n')
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", "sweep",
                             str(spec), "--out", str(tmp_path / "out"), "--workers", "2",
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "MPLBACKEND": "Agg"}, start_new_session=True)
    try:
        proc.wait(timeout=DEADLINE_S)
        ps = subprocess.run(["ps", "-o", "pid=,stat=,args=", "-g", str(proc.pid)],
                            capture_output=True, text=True).stdout.splitlines()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
    assert proc.returncode == 0, err
    left = [line for line in ps if line.strip() and "Z" not in line.split()[1]]
    assert not left, left
