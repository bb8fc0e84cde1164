"""One run of a sweep, as a worker does it: parameters in, one row out, never raising.

The functions here are sent to Dask workers by reference, so this module imports the
simulator only inside :func:`run_one` (the process that plans a sweep does not need the
compiled kernels).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

from . import params
from .columns import FIGURES as FIGURES  # noqa: F401 - also importable from here
from .columns import RESULT_COLUMNS, TRAJECTORY_KEY


@dataclass(frozen=True)
class RunContext:
    """What every run of a sweep shares (sent once per chunk).

    Parameters
    ----------
    gait, robot : dict
        The base gait table (file form) and robot table.
    cycles : float
        Gait cycles per run.
    formulation : str
        "reduced" or "full".
    rate : float
        Output sampling rate [Hz].
    tolerances : dict
        ``rtol``/``atol`` for the integrator (empty: the simulator's defaults).
    trajectories : bool
        Whether each row also carries the run's sampled trajectory.
    """

    gait: dict
    robot: dict
    cycles: float
    formulation: str = "reduced"
    rate: float = 100.0
    tolerances: dict = field(default_factory=dict)
    trajectories: bool = False


def run_key(ctx: RunContext, values: dict[str, float]) -> str:
    """A stable 16-hex-digit key of a run: SHA-256 of the canonical JSON of the base
    gait and robot tables, cycles, formulation, rate, tolerances (when given) and the
    run's values (sorted by path; floats written exactly), truncated.

    Parameters
    ----------
    ctx : RunContext
        The sweep's shared settings.
    values : dict
        The run's parameter values by path.
    """
    doc = {"gait": ctx.gait, "robot": ctx.robot, "cycles": float(ctx.cycles),
           "formulation": ctx.formulation, "rate": float(ctx.rate),
           "values": {k: float(values[k]) for k in sorted(values)}}
    if ctx.tolerances:
        doc["tolerances"] = {k: float(v) for k, v in sorted(ctx.tolerances.items())}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _empty_row(key: str, values: dict[str, float]) -> dict[str, Any]:
    row: dict[str, Any] = dict(values)
    row.update({c: None for c in RESULT_COLUMNS})
    row["key"] = key
    return row


def run_one(ctx: RunContext, item: tuple[str, dict[str, float]]) -> dict[str, Any]:
    """Simulate one run of a sweep; a failure is a row, never an exception.

    Parameters
    ----------
    ctx : RunContext
        The sweep's shared settings.
    item : (str, dict)
        The run's key and its parameter values by path.

    Returns
    -------
    dict
        The row: the values, ``key``, ``status`` ("ok" or "failed"), ``message`` (the
        error's type and text for a failed run, "" otherwise), the summary figures (None
        for a failed run; ``settled_*`` None unless periodic) and ``wall_s`` [s]; with
        ``ctx.trajectories`` also the trajectory's columns under ``"_trajectory"``.
    """
    key, values = item
    row = _empty_row(key, values)
    simulate, summary_figures = _simulator(ctx.formulation)
    t0 = time.perf_counter()
    try:
        g, r = params.build(*params.apply(ctx.gait, ctx.robot, values))
        res = simulate(r, g, cycles=ctx.cycles, formulation=ctx.formulation,
                       rate=ctx.rate, **ctx.tolerances)
        if not getattr(res, "success", True):
            raise _RunFailed(str(getattr(res, "message", "the run failed")))
        row.update(summary_figures(res.summary()))
        row["status"], row["message"] = "ok", ""
        if ctx.trajectories:
            tr = res.trajectory
            row[TRAJECTORY_KEY] = {c: tr.column(c) for c in tr.columns}
    except Exception as exc:  # noqa: BLE001 - a batch records every failure as a row
        row = _empty_row(key, values)
        text = str(exc).splitlines()[0] if str(exc) else ""
        if not isinstance(exc, _RunFailed):
            text = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
        row["status"], row["message"] = "failed", text
    row["wall_s"] = time.perf_counter() - t0
    return row


@functools.cache
def _simulator(formulation: str):
    """(:func:`~rollerblader.simulation.simulate`, the batch engine's
    ``summary_figures``), with the compiled kernels of ``formulation`` loaded (once per
    process, so that ``wall_s`` is the run's own time)."""
    from ..gaits.library import get_gait
    from ..model.robot import Robot
    from ..simulation import simulate
    from ..simulation.batch import summary_figures

    with contextlib.suppress(Exception):
        simulate(Robot(), get_gait("asymmetric"), cycles=0.01, formulation=formulation)
    return simulate, summary_figures


def load_kernels(formulation: str = "reduced") -> None:
    """Load the simulator and its compiled kernels in this process (a worker's first
    run does it anyway; benchmarks do it first, e.g. ``client.run(load_kernels)``).

    Parameters
    ----------
    formulation : {"reduced", "full"}
        Which formulation's kernels.
    """
    _simulator(formulation)


class _RunFailed(Exception):
    """A result that came back with success False."""


def is_failed(row: dict[str, Any]) -> bool:
    """Whether a row is a failed run (for progress bars).

    Parameters
    ----------
    row : dict
        A result row.
    """
    return row.get("status") != "ok"


def simulated_seconds(row: dict[str, Any], ctx: RunContext) -> float:
    """The simulated time of a row's run [s] (its ``period`` if varied).

    Parameters
    ----------
    row : dict
        A result row.
    ctx : RunContext
        The sweep's run context.
    """
    period = row.get("period", ctx.gait.get("period", 1.0))
    return float(ctx.cycles) * float(period) if math.isfinite(float(period)) else 0.0


def context_of(spec, trajectories: bool = False) -> RunContext:
    """The :class:`RunContext` of a :class:`~rollerblader.sweep.spec.SweepSpec`.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    trajectories : bool, optional
        Whether each run's samples are kept too.
    """
    return RunContext(spec.gait, spec.robot, spec.cycles, spec.formulation, spec.rate,
                      dict(spec.tolerances), trajectories)


@dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did.

    Parameters
    ----------
    out : str
        The output folder.
    runs : int
        Runs the spec stands for.
    skipped : int
        Runs already in the folder (``resume``), not run again.
    ok, failed : int
        Runs done now that succeeded / failed.
    wall_s : float
        Wall time of the whole call [s] (cluster start and shut-down included).
    simulated_s : float
        Simulated time of the runs done now [s].
    """

    out: str
    runs: int
    skipped: int
    ok: int
    failed: int
    wall_s: float
    simulated_s: float

    @property
    def throughput(self) -> float:
        """Simulated seconds per wall second [s/s] of this call."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else math.inf


def run_sweep(spec, out, *, options=None, resume: bool = False,
              trajectories: bool = False) -> SweepReport:
    """Run every run of ``spec`` not yet in ``out`` on Dask, writing rows as they come.

    Parameters
    ----------
    spec : SweepSpec
        The checked spec (:func:`~rollerblader.sweep.spec.load_spec`).
    out : str or Path
        The output folder (see :mod:`rollerblader.sweep.store`).
    options : EngineOptions, optional
        Where to run (default: a LocalCluster with one worker per core).
    resume : bool
        Continue the sweep already in ``out`` (same spec), skipping its keys.
    trajectories : bool
        Also write each run's sampled trajectory (``_trajectories/KEY.parquet``).

    Returns
    -------
    SweepReport

    Raises
    ------
    RollerbladerError
        If the output folder cannot be used (before any run starts).
    ClusterError
        If the local cluster cannot be started (the message says how many runs are in
        ``out`` and to resume).
    KeyboardInterrupt
        On Ctrl-C; the folder then holds every chunk finished so far and can be resumed.
    """
    from functools import partial

    from .._validation import RollerbladerError
    from ..parallel import ClusterError, EngineOptions, map_chunks, start_forkserver
    from .store import SweepStore

    t0 = time.perf_counter()
    options = options or EngineOptions()
    if options.scheduler is None and options.client is None:
        start_forkserver()  # it loads the kernels while this process plans the sweep
    ctx = context_of(spec, trajectories)
    runs = spec.runs()
    keys = [run_key(ctx, v) for v in runs]
    first: dict[str, int] = {}
    for i, k in enumerate(keys):
        if k in first:
            raise RollerbladerError(
                f"{spec.kind}: runs {first[k]} and {i} have the same parameters "
                f"({params.format_values(runs[i])}); every run must differ")
        first[k] = i
    store = SweepStore.open(out, spec.describe(), spec.text, spec.paths, resume=resume)
    done = store.done_keys() if resume else set()
    todo = [i for i, k in enumerate(keys) if k not in done]
    writer = _ChunkWriter(store, todo, ctx)
    try:
        map_chunks(partial(run_one, ctx), [(keys[i], runs[i]) for i in todo],
                   options=options, on_chunk=writer, failed=is_failed, desc="sweep",
                   keep=False)
    except ClusterError as exc:
        have = len(runs) - len(todo) + writer.ok + writer.failed
        raise ClusterError(f"{exc}; {have} of {len(runs)} runs are in {str(out)!r}; "
                           "continue with --resume") from None
    return SweepReport(str(out), len(runs), len(runs) - len(todo), writer.ok, writer.failed,
                       time.perf_counter() - t0, writer.simulated_s)


class _ChunkWriter:
    """``on_chunk`` of a sweep: writes each finished chunk and counts its rows."""

    def __init__(self, store, todo: list[int], ctx: RunContext):
        self.store, self.todo, self.ctx = store, todo, ctx
        self.ok = self.failed = 0
        self.simulated_s = 0.0

    def __call__(self, indices: list[int], rows: list[dict]) -> None:
        self.store.write_chunk(rows, self.todo[indices[0]])
        for row in rows:
            row.pop(TRAJECTORY_KEY, None)
            if is_failed(row):
                self.failed += 1
            else:
                self.ok += 1
            self.simulated_s += simulated_seconds(row, self.ctx)
