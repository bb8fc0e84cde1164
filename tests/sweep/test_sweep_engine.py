"""The Dask engine: results in order, chunks delivered once each, options checked, and a
worker killed by a signal mid-map costing only a recomputation."""

import os
import sys

import pytest
from sweep_helpers import die_on_three, slow_square, square, square_or_die, worker_state

from rollerblader import ParameterError
from rollerblader.sweep.engine import EngineOptions, connect, default_chunk_size, map_chunks


def test_results_come_back_in_item_order_and_each_chunk_once(client):
    seen = []
    out = map_chunks(square, range(101), options=EngineOptions(client=client, chunk_size=7),
                     on_chunk=lambda idx, res: seen.append((list(idx), [r[0] for r in res])))
    assert [r[0] for r in out] == [x * x for x in range(101)]
    indices = sorted(i for idx, _ in seen for i in idx)
    assert indices == list(range(101))                      # every item once
    assert all(len(idx) <= 7 for idx, _ in seen)
    assert len(seen) == 15                                  # ceil(101 / 7) chunks
    for idx, res in seen:                                   # results match their indices
        assert res == [i * i for i in idx]


def test_results_need_not_be_kept_when_on_chunk_stores_them(client):
    got = {}
    out = map_chunks(square, range(20), options=EngineOptions(client=client, chunk_size=3),
                     on_chunk=lambda idx, res: got.update(zip(idx, res, strict=True)),
                     keep=False)
    assert out is None and {i: r[0] for i, r in got.items()} == {x: x * x for x in range(20)}


def test_work_is_spread_over_both_worker_processes(client):
    out = map_chunks(slow_square, range(40), options=EngineOptions(client=client,
                                                                   chunk_size=2))
    pids = {pid for _, pid in out}
    assert len(pids) == 2 and os.getpid() not in pids


def test_empty_input_needs_no_cluster():
    assert map_chunks(square, [], options=EngineOptions(scheduler="tcp://127.0.0.1:1")) == []


def test_a_worker_killed_mid_map_costs_only_a_recomputation(client, tmp_path):
    marker = tmp_path / "killed"
    pids_before = set(client.run(os.getpid).values())
    calls = []
    out = map_chunks(square_or_die, [(x, str(marker)) for x in range(100)],
                     options=EngineOptions(client=client, chunk_size=5),
                     on_chunk=lambda idx, res: calls.append(list(idx)))
    assert marker.exists()                                  # a worker did die (SIGKILL)
    killed = int(marker.read_text())
    assert killed in pids_before
    assert [r[0] for r in out] == [x * x for x in range(100)]
    assert sorted(i for idx in calls for i in idx) == list(range(100))   # each once
    client.wait_for_workers(2, timeout=60)                  # the nanny restarted it
    assert killed not in set(client.run(os.getpid).values())


def test_default_chunks_are_small_and_balance_the_workers():
    assert default_chunk_size(1000, 2) == 32                # 32 chunks: 16 per worker
    assert default_chunk_size(10, 2) == 1
    assert default_chunk_size(10**6, 2) == 64               # capped
    assert default_chunk_size(1, 64) == 1


@pytest.mark.parametrize("field, value, match", [
    ("workers", 0, r"workers: got 0, expected a whole number >= 1"),
    ("workers", 2.5, r"workers: got 2.5"),
    ("chunk_size", 0, r"chunk_size: got 0, expected a whole number >= 1"),
    ("scheduler", "localhost:8786", r"scheduler: got 'localhost:8786', expected an address "
                                    r"tcp://HOST:PORT"),
    ("scheduler", "tcp://localhost:99999", r"PORT in 1..65535"),
    ("progress", "yes", r"progress: got 'yes', expected true or false"),
])
def test_bad_engine_options_name_the_field(field, value, match):
    with pytest.raises(ParameterError, match=match):
        EngineOptions(**{field: value})


def test_a_worker_count_with_a_scheduler_address_is_refused():
    with pytest.raises(ParameterError, match=r"workers: got 2, expected no worker count with "
                                             r"a scheduler address"):
        EngineOptions(scheduler="tcp://127.0.0.1:8786", workers=2)


def test_an_unreachable_scheduler_is_one_clear_error(monkeypatch):
    from rollerblader import RollerbladerError, parallel

    monkeypatch.setattr(parallel, "CONNECT_TIMEOUT", 2.0)
    with pytest.raises(RollerbladerError, match=r"scheduler 'tcp://127.0.0.1:9': cannot "
                                                r"connect"):
        map_chunks(square, [1], options=EngineOptions(scheduler="tcp://127.0.0.1:9"))


def test_a_chunk_that_keeps_killing_its_workers_is_one_clear_error():
    import logging

    import dask
    from distributed import Client, LocalCluster

    from rollerblader import RollerbladerError

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
    client = Client(cluster, set_as_default=False)
    try:
        # the chunk 2..3 kills its worker; a chunk queued on that worker may be given up too
        with pytest.raises(RollerbladerError, match=r"^runs: the workers holding the chunk "
                                                    r"of items \d\.\.\d died too often"):
            map_chunks(die_on_three, range(6), options=EngineOptions(client=client,
                                                                     chunk_size=2))
    finally:
        client.close()
        cluster.close()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forkserver on Linux only")
def test_local_workers_start_warm_and_leave_ctrl_c_to_the_command():
    with connect(EngineOptions(workers=1)) as c:
        states = list(c.run(worker_state).values())
    assert states == [{"simulator": True, "sigint_ignored": True, "omp_threads": "1"}]


def test_the_parallel_map_sits_below_the_simulator_and_keeps_its_old_names():
    import subprocess

    code = ("import sys, rollerblader.parallel as p; "
            "bad = [m for m in sys.modules if m.startswith(('rollerblader.simulation', "
            "'rollerblader.sweep', 'rollerblader.synthesis'))]; "
            "print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
    from rollerblader import parallel
    from rollerblader.sweep import engine

    for name in ("EngineOptions", "connect", "default_chunk_size", "map_chunks",
                 "CONNECT_TIMEOUT"):
        assert getattr(engine, name) is getattr(parallel, name)


def test_the_sweep_store_reads_its_columns_without_importing_the_runs():
    import ast
    from pathlib import Path

    import rollerblader.sweep.store as store

    tree = ast.parse(Path(store.__file__).read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert "run" not in imported and "columns" in imported
