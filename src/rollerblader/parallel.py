"""The parallel map that batches, sweeps and synthesis share: the one place in the package
that talks to Dask. It sits below them all (it imports nothing of the simulator;
``rollerblader.sweep.engine`` re-exports its public names for older code).

:func:`map_chunks` applies a module-level function to many items on a Dask cluster: a
``distributed.LocalCluster`` of worker processes started for the call (one single-threaded
worker per core by default), or an existing cluster given by its scheduler address, or an
existing ``distributed.Client``. The same code path serves all three. Items travel in
chunks (one Dask task per chunk) so that the scheduler's per-task overhead (about a
millisecond) stays small against the work, and results come back to the calling process
chunk by chunk, where ``on_chunk`` can write them as they arrive.

Dask, not this module, keeps the work safe: a worker process that dies mid-chunk (killed
by a signal, out of memory) is restarted by its nanny and the scheduler sends its tasks
elsewhere, so the only cost is recomputing the chunks it held.
"""

from __future__ import annotations

import logging
import math
import os
import re
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from typing import Any

from ._progress import progress_bar
from ._validation import ParameterError, RollerbladerError

# chunks per worker the default chunk size aims at (load balance at the end of a sweep)
_CHUNKS_PER_WORKER = 16
# the largest default chunk [items]: bounds the work lost with one worker
_MAX_DEFAULT_CHUNK = 64
_SCHEDULER_RE = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")
# how long to wait for an existing scheduler to answer [s]
CONNECT_TIMEOUT = 10.0


@dataclass(frozen=True)
class EngineOptions:
    """Where and how :func:`map_chunks` runs its work.

    Parameters
    ----------
    scheduler : str, optional
        Address ``tcp://HOST:PORT`` of an existing Dask scheduler. Default: start a
        ``LocalCluster`` of worker processes for the call and close it at the end.
    workers : int, optional
        Worker processes of the ``LocalCluster`` (>= 1), one thread each; default: the
        number of cores. Not allowed with ``scheduler`` or ``client``.
    chunk_size : int, optional
        Items per task (>= 1); default: enough chunks for about 16 per worker, at most
        64 items each.
    progress : bool
        Show a progress bar on stderr (runs done, failed, time left) once the work has
        taken half a second.
    client : distributed.Client, optional
        An existing client to reuse (benchmarks, notebooks); it is left open.
    """

    scheduler: str | None = None
    workers: int | None = None
    chunk_size: int | None = None
    progress: bool = False
    client: object | None = None

    def __post_init__(self) -> None:
        if self.scheduler is not None:
            m = (_SCHEDULER_RE.match(self.scheduler) if isinstance(self.scheduler, str)
                 else None)
            if m is None or not 1 <= int(m.group(2)) <= 65535:
                raise ParameterError("scheduler", self.scheduler,
                                     "an address tcp://HOST:PORT with PORT in 1..65535")
        for name in ("workers", "chunk_size"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise ParameterError(name, v, "a whole number >= 1")
        if self.workers is not None and self.workers > 1024:
            raise ParameterError("workers", self.workers, "a whole number in 1..1024")
        if not isinstance(self.progress, bool):
            raise ParameterError("progress", self.progress, "true or false")
        if self.workers is not None and (self.scheduler is not None or self.client is not None):
            raise ParameterError("workers", self.workers, "no worker count with a scheduler "
                                 "address or a client (that cluster has its own workers)")
        if self.client is not None and self.scheduler is not None:
            raise ParameterError("scheduler", self.scheduler,
                                 "no scheduler address when a client is given")


def default_chunk_size(n_items: int, n_workers: int) -> int:
    """Items per task when none is given: about 16 chunks per worker (so the last chunks
    balance out), at most 64 items each (so a lost worker costs little), at least 1.

    Parameters
    ----------
    n_items : int
        Number of items to process.
    n_workers : int
        Number of worker threads in the cluster.
    """
    want = math.ceil(n_items / (_CHUNKS_PER_WORKER * max(1, n_workers)))
    return max(1, min(_MAX_DEFAULT_CHUNK, want))


def _run_chunk(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
    """The Dask task: ``fn`` over one chunk, in the worker."""
    return [fn(item) for item in items]


def _dashboard_available() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


@contextmanager
def _quiet_dask() -> Iterator[None]:
    """Silence Dask's log messages below CRITICAL while a cluster runs: its start-up and
    shut-down chatter, and the nannies' warnings about a worker that died (the engine
    survives those, and reports what it cannot survive as an error of its own)."""
    names = ("distributed", "distributed.nanny", "distributed.scheduler",
             "distributed.worker", "distributed.core", "distributed.comm",
             "distributed.batched", "tornado", "asyncio")
    loggers = [logging.getLogger(n) for n in names]
    saved = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, level in zip(loggers, saved, strict=True):
            lg.setLevel(level)


@contextmanager
def _workers_ignore_ctrl_c() -> Iterator[None]:
    """Worker processes started in this block ignore SIGINT (they inherit the ignored
    disposition): a terminal's Ctrl-C reaches the whole process group, and it is this
    process that stops the work and closes the cluster, without a traceback from every
    worker. Only the main thread can change signal handlers; elsewhere this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


# the modules the forkserver imports before it forks any worker (by name: this module
# imports neither; the second loads the simulator's compiled kernels, see its docstring)
FORKSERVER_PRELOAD = ("distributed", "rollerblader.sweep._warm")


@contextmanager
def _warm_forkserver() -> Iterator[None]:
    """While the block runs, Dask forks its local worker processes (also those a nanny
    restarts) from a forkserver that has imported ``distributed`` and loaded the
    simulator's kernels once (:data:`FORKSERVER_PRELOAD`), instead of spawning fresh
    interpreters that each import and load everything: the workers start warm, and in
    parallel with the scheduler (about a second saved on two cores, and a faster
    shut-down). Linux only; elsewhere Dask's default (spawn) stays. The forkserver is
    started with SIGINT ignored, like the workers (see :func:`_workers_ignore_ctrl_c`).
    """
    if not sys.platform.startswith("linux"):
        yield
        return
    import dask

    try:
        from distributed.utils import get_mp_context
    except ImportError:  # pragma: no cover - another distributed: its default method
        yield
        return
    import distributed.utils as dask_utils

    # Dask's first get_mp_context() sets its own preload list, importing numpy, pandas
    # and lz4 into this process to see which exist (about 0.5 s, and this process needs
    # none of them); ours replaces that list, so tell Dask it is set
    if hasattr(dask_utils, "_forkserver_preload_set"):
        dask_utils._forkserver_preload_set = True
    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        get_mp_context()
        start_forkserver()
        yield


def start_forkserver() -> None:
    """Start (or restart, if it has died) the forkserver that local workers are forked
    from, with :data:`FORKSERVER_PRELOAD`, SIGINT ignored and Dask's worker environment;
    it starts loading at once, so a caller may start it early (while it reads its input)
    and the cluster's workers then start warm sooner. Linux only; elsewhere it does
    nothing."""
    if not sys.platform.startswith("linux"):
        return
    import multiprocessing
    from multiprocessing import forkserver

    multiprocessing.set_forkserver_preload(list(FORKSERVER_PRELOAD))
    with _workers_ignore_ctrl_c(), _forkserver_environment():
        forkserver.ensure_running()


def stop_forkserver() -> None:
    """Stop the forkserver that :func:`start_forkserver` started, at once (SIGKILL): a
    command calls this when its last cluster has closed. Left alone, the forkserver sees
    its parent exit and then takes about a second and a half to tear down the modules it
    loaded, and whoever reads the command's output through a pipe (a script, ``| tee``,
    ``subprocess.run``) waits for that too. A later :func:`start_forkserver` starts a
    new one. Does nothing when no forkserver runs (or off Linux)."""
    if not sys.platform.startswith("linux"):
        return
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    pid = getattr(server, "_forkserver_pid", None)
    if pid is None:
        return
    with suppress(OSError):
        os.kill(pid, signal.SIGKILL)
    with suppress(Exception):  # closes its fds, reaps it, forgets it
        server._stop()


@contextmanager
def _forkserver_environment() -> Iterator[None]:
    """The environment the forkserver (and so every worker forked from it) starts with:
    this process's, with Dask's one-thread-per-library settings (``OMP_NUM_THREADS=1``
    and the like, from ``distributed.nanny.pre-spawn-environ``), which a forked worker
    would otherwise miss. Dask's ``MALLOC_TRIM_THRESHOLD_=65536`` is left out: it made a
    plain loop of the benchmark's runs about 10 % slower here (three paired trials; no
    difference was measurable between workers, under other load), and a sweep's workers
    hold only small rows, which is not the fragmentation it guards against.
    """
    import dask

    env = {k: str(v) for k, v in
           (dask.config.get("distributed.nanny.pre-spawn-environ", {}) or {}).items()
           if k != "MALLOC_TRIM_THRESHOLD_"}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextmanager
def connect(options: EngineOptions = EngineOptions()) -> Iterator[Any]:
    """A ``distributed.Client`` for ``options``: the given client, one connected to the
    given scheduler, or one on a new ``LocalCluster`` (closed when the block ends, also on
    Ctrl-C). Prints the dashboard address on stderr when it starts a cluster.

    Parameters
    ----------
    options : EngineOptions
        Where to run.

    Raises
    ------
    RollerbladerError
        If the scheduler does not answer within 10 s.
    ClusterError
        If a LocalCluster cannot be started, also from a restarted forkserver and from
        spawned workers.
    """
    if options.client is not None:
        yield options.client
        return
    with _quiet_dask():
        from distributed import Client

        if options.scheduler is not None:
            try:
                client = Client(options.scheduler, timeout=CONNECT_TIMEOUT,
                                set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise RollerbladerError(
                    f"scheduler {options.scheduler!r}: cannot connect ({exc})") from None
            try:
                link = client.dashboard_link
                print(f"dask scheduler {options.scheduler}, dashboard {link}",
                      file=sys.stderr)
            except Exception:  # noqa: BLE001 - a link is a courtesy
                print(f"dask scheduler {options.scheduler}", file=sys.stderr)
            try:
                yield client
            finally:
                with suppress(Exception):
                    client.close()
            return
        workers = options.workers or os.cpu_count() or 1
        with _warm_forkserver():
            yield from _local_cluster(workers)


class ClusterError(RollerbladerError):
    """The local Dask cluster could not be started (after every fallback)."""


# how a LocalCluster is tried: its workers forked from the warm forkserver, again from a
# restarted forkserver (the one before may have been killed), then spawned as fresh
# interpreters (no forkserver to lose)
_START_METHODS = ("forkserver", "forkserver", "spawn")


def _start_local_cluster(workers: int):
    """A started ``LocalCluster`` of ``workers`` processes, tried as in
    :data:`_START_METHODS` (on Linux; elsewhere once, Dask's default), or
    :class:`ClusterError` naming the last failure."""
    import dask
    from distributed import LocalCluster

    methods = _START_METHODS if sys.platform.startswith("linux") else (None,)
    last: BaseException | None = None
    for i, method in enumerate(methods):
        cfg = {} if method is None else {"distributed.worker.multiprocessing-method": method}
        try:
            with dask.config.set(cfg):
                if method == "forkserver" and i > 0:
                    start_forkserver()
                # ":0" also without bokeh: the scheduler's HTTP server then takes a free
                # port instead of warning that 8787 is in use
                with _workers_ignore_ctrl_c():
                    return LocalCluster(n_workers=workers, threads_per_worker=1,
                                        processes=True, dashboard_address=":0",
                                        silence_logs=logging.CRITICAL)
        except Exception as exc:  # noqa: BLE001 - every start failure is tried again
            last = exc
    text = str(last).strip() or type(last).__name__
    cause = last.__cause__
    if cause is not None and str(cause).strip():
        text = f"{text} {str(cause).strip()}"
    raise ClusterError(f"the local Dask cluster of {workers} worker(s) failed to start "
                       f"({len(methods)} attempts; the last: {text})")


def _local_cluster(workers: int) -> Iterator[Any]:
    """The body of :func:`connect` for a LocalCluster started here."""
    from distributed import Client

    dash = _dashboard_available()
    cluster = _start_local_cluster(workers)
    try:
        client = Client(cluster, set_as_default=False)
        if dash:
            print(f"dask LocalCluster of {workers} worker(s), dashboard "
                  f"{client.dashboard_link}", file=sys.stderr)
        else:
            print(f"dask LocalCluster of {workers} worker(s) (no dashboard: install "
                  "bokeh for one)", file=sys.stderr)
        try:
            yield client
        except BaseException:
            _stop_workers_now(cluster)
            raise
        finally:
            with suppress(Exception):
                client.close()
    finally:
        with suppress(Exception):
            cluster.close()


def _stop_workers_now(cluster) -> None:
    """Kill the worker processes of a LocalCluster this module started (on Ctrl-C or an
    error): a graceful close would wait up to 4 s for each running task to finish, and
    their results are not wanted any more. Their nannies are told not to restart them."""
    for nanny in list(getattr(cluster, "workers", {}).values()):
        with suppress(Exception):
            nanny.auto_restart = False
            pid = nanny.pid
            if pid:
                os.kill(pid, signal.SIGKILL)


def _n_threads(client) -> int:
    """Worker threads the client's cluster has now (at least 1)."""
    try:
        info = client.scheduler_info()
        workers = info.get("workers", {})
        return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))
    except Exception:  # noqa: BLE001 - only used to size chunks
        return 1


def map_chunks(fn: Callable[[Any], Any], items: Sequence[Any], *,
               options: EngineOptions = EngineOptions(),
               on_chunk: Callable[[list[int], list[Any]], None] | None = None,
               failed: Callable[[Any], bool] | None = None, desc: str = "runs",
               keep: bool = True) -> list[Any] | None:
    """``fn(item)`` for every item, in parallel on Dask; results in the order of ``items``.

    Parameters
    ----------
    fn : callable
        A module-level function (or a ``functools.partial`` of one) taking one item; it
        is pickled and sent to the workers, so it must be importable there.
    items : sequence
        The items (small, picklable).
    options : EngineOptions
        Where and how to run (local cluster, scheduler address, client; chunk size,
        progress bar).
    on_chunk : callable, optional
        ``on_chunk(indices, results)`` is called in this process as each chunk completes,
        with the item indices of the chunk and their results (to write results as they
        arrive). An exception it raises stops the map (and is raised).
    failed : callable, optional
        ``failed(result) -> bool``: which results count as failures on the progress bar.
    desc : str
        Label of the progress bar.
    keep : bool
        Keep the results and return them; False (when ``on_chunk`` stores them) returns
        None and holds no more than one chunk's results at a time.

    Returns
    -------
    list or None
        ``[fn(item) for item in items]`` (None if not ``keep``).

    Notes
    -----
    A worker killed mid-chunk costs only the recomputation of the chunks it held: Dask
    reschedules them (a chunk that kills three workers in turn is given up: a
    :class:`~rollerblader.RollerbladerError` names it). On Ctrl-C the pending chunks are cancelled,
    the cluster (if this call started it) is closed and ``KeyboardInterrupt`` is raised;
    every ``on_chunk`` call that returned stands.
    """
    items = list(items)
    n = len(items)
    results: list[Any] | None = [None] * n if keep else None
    if n == 0:
        return results
    bar = None
    with connect(options) as client:
        from distributed import KilledWorker, as_completed

        size = options.chunk_size or default_chunk_size(n, _n_threads(client))
        chunks = [list(range(i, min(i + size, n))) for i in range(0, n, size)]
        pending: dict[str, tuple[Any, list[int]]] = {}
        try:
            for idx in chunks:
                fut = client.submit(_run_chunk, fn, [items[i] for i in idx], pure=False)
                pending[fut.key] = (fut, idx)
            bar = progress_bar(n, desc, "run", show=options.progress)
            n_failed = 0
            for fut in as_completed([f for f, _ in pending.values()], loop=client.loop):
                idx = pending[fut.key][1]
                try:
                    chunk_results = fut.result()
                except KilledWorker as exc:
                    raise RollerbladerError(
                        f"{desc}: the workers holding the chunk of items {idx[0]}.."
                        f"{idx[-1]} died too often, so Dask gave it up ({exc}); the "
                        "chunks finished before stand") from None
                del pending[fut.key]
                fut.release()
                if results is not None:
                    for i, r in zip(idx, chunk_results, strict=True):
                        results[i] = r
                if on_chunk is not None:
                    on_chunk(idx, chunk_results)
                if failed is not None:
                    n_failed += sum(1 for r in chunk_results if failed(r))
                    bar.set_postfix_str(f"failed {n_failed}")
                bar.update(len(idx))
        except BaseException:
            with suppress(Exception):
                client.cancel([f for f, _ in pending.values()], force=True)
            raise
        finally:
            if bar is not None:
                bar.close()
    return results
