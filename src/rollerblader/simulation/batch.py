"""Many independent simulations: in this process, or on every core through Dask.

Runs go to worker processes through :func:`rollerblader.parallel.map_chunks` (a
``distributed.LocalCluster`` by default, or an existing cluster), in chunks. Processes,
not threads: the hybrid loop's bookkeeping between compiled pieces is Python and holds
the GIL (a thread pool was once measured at a speed-up of 1.5 on two cores, and slower
than one thread on a loaded machine), and worker processes are what a Dask cluster
scales across machines; ``benchmarks/bench_simulation.py`` measures both.
One kernel stepping all runs in lockstep was not built: runs with different contact
events, knots and singular instants cut their pieces at different times, and a shared
adaptive step would be the smallest any run needs (docs/batch.md).

A run that fails is kept as a :class:`FailedRun` with its status and message, and the
others are returned as usual: a batch of thousands never loses its finished runs to one
bad variant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .._validation import ParameterError, RollerbladerError
from ..gaits.gait import Gait
from ..model.robot import Robot
from .result import RunStatus, SimResult
from .simulate import SimulationError, simulate
from .singular import SingularConfigurationError

# Figures of a run's summary that a batch or a sweep reports, one column each.
SUMMARY_COLUMNS = ("final_x", "final_y", "final_theta", "dx_per_cycle", "dy_per_cycle",
                   "dtheta_per_cycle", "periodic", "settled_dx", "settled_dy",
                   "settled_dtheta", "energy_final", "max_constraint_residual")


def summary_figures(summary: dict[str, Any]) -> dict[str, Any]:
    """The :data:`SUMMARY_COLUMNS` of a :meth:`SimResult.summary` dict.

    Parameters
    ----------
    summary : dict
        A run's summary.

    Returns
    -------
    dict
        final pose [m, m, rad], world-frame displacement per cycle [m, m, rad], whether
        periodic and the settled body-frame displacement per cycle (None unless periodic),
        final kinetic energy [J] and largest constraint residual [m/s].
    """
    fp, dp, per = summary["final_pose"], summary["displacement_per_cycle"], \
        summary["periodic"]
    settled = per["displacement_per_cycle"] if per["settled"] else None
    return {"final_x": fp["x"], "final_y": fp["y"], "final_theta": fp["theta"],
            "dx_per_cycle": dp["x"], "dy_per_cycle": dp["y"], "dtheta_per_cycle": dp["theta"],
            "periodic": bool(per["settled"]),
            "settled_dx": settled["x"] if settled else None,
            "settled_dy": settled["y"] if settled else None,
            "settled_dtheta": settled["theta"] if settled else None,
            "energy_final": summary["energy"]["final"],
            "max_constraint_residual": summary["max_constraint_residual"]}


@dataclass(frozen=True)
class FailedRun:
    """A run of a batch that did not finish.

    Attributes
    ----------
    robot, gait : Robot, Gait
        What was to be simulated.
    status : RunStatus
        Why it failed (never ``RunStatus.OK``).
    message : str
        The error's text.
    error : str
        The error's type name.
    """

    robot: Robot
    gait: Gait
    status: RunStatus
    message: str
    error: str

    @property
    def success(self) -> bool:
        """Always False."""
        return False


def status_of(exc: BaseException) -> RunStatus:
    """The :class:`RunStatus` that an exception of a run stands for.

    Parameters
    ----------
    exc : BaseException
        The exception a run raised.
    """
    if isinstance(exc, SingularConfigurationError):
        return RunStatus.SINGULAR
    if isinstance(exc, SimulationError):
        return RunStatus.SOLVER_FAILED
    if isinstance(exc, RollerbladerError):
        return RunStatus.INVALID_INPUT
    return RunStatus.ERROR


def run_one(job: tuple[Robot, Gait, dict[str, Any]]) -> SimResult | FailedRun:
    """Simulate one job ``(robot, gait, simulate keyword arguments)``; a failure is
    returned as a :class:`FailedRun`, never raised.

    Parameters
    ----------
    job : (Robot, Gait, dict)
        The robot, the gait and the keyword arguments of :func:`simulate`.
    """
    robot, gait, kwargs = job
    try:
        return simulate(robot, gait, **kwargs)
    except Exception as exc:  # noqa: BLE001 - a batch records every failure
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return FailedRun(robot, gait, status_of(exc), text, type(exc).__name__)


class BatchResult(list):
    """The runs of a batch, in order: each a :class:`SimResult` or a :class:`FailedRun`
    (both have ``success``, ``status`` and ``message``)."""

    @property
    def ok(self) -> list[SimResult]:
        """The runs that finished."""
        return [r for r in self if r.success]

    @property
    def failed(self) -> list[FailedRun]:
        """The runs that did not."""
        return [r for r in self if not r.success]

    def rows(self) -> list[dict[str, Any]]:
        """One dict per run: ``run`` (its index), ``gait``, the robot's parameters,
        ``status`` and ``message``, and the :data:`SUMMARY_COLUMNS` (None for a failed
        run), ``nfev`` and ``wall_s`` [s]."""
        out = []
        for i, r in enumerate(self):
            row: dict[str, Any] = {"run": i, "gait": r.gait.name, **r.robot.to_dict(),
                                   "status": RunStatus(r.status).label,
                                   "message": r.message}
            if r.success:
                row.update(summary_figures(r.summary()))
                row.update(nfev=r.nfev, wall_s=r.options.get("wall_time"))
            else:
                row.update(dict.fromkeys(SUMMARY_COLUMNS), nfev=None, wall_s=None)
            out.append(row)
        return out

    def to_pandas(self):
        """:meth:`rows` as a pandas DataFrame indexed by ``run`` (needs pandas: the
        ``data`` extra)."""
        import pandas as pd

        return pd.DataFrame(self.rows()).set_index("run")


def simulate_many(robot: Robot | Sequence[Robot], gaits: Sequence[Gait], *,
                  workers: int | None = None, scheduler: str | None = None,
                  client: Any = None, chunk_size: int | None = None,
                  progress: bool = False, **kwargs) -> BatchResult:
    """Simulate each gait (with one robot, or one robot per gait), in parallel.

    Parameters
    ----------
    robot : Robot or sequence of Robot
        One robot for all gaits, or one per gait.
    gaits : sequence of Gait
        The gaits to simulate.
    workers : int, optional
        Worker processes of the local Dask cluster (default: one per core); 1 runs the
        batch in this process without Dask.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of an existing Dask scheduler to run on instead.
    client : distributed.Client, optional
        An existing Dask client to reuse (it is left open).
    chunk_size : int, optional
        Runs per Dask task (default: sized so that scheduling costs little).
    progress : bool
        Show a progress bar over the runs (with the number failed).
    **kwargs
        Passed to :func:`~rollerblader.simulation.simulate` (``cycles``, ``formulation``,
        ``rate``, ``options``, ``max_samples``, ...).

    Returns
    -------
    BatchResult
        The runs in the order of ``gaits``; a run that failed is a :class:`FailedRun`.
    """
    gaits = list(gaits)
    robots = list(robot) if isinstance(robot, (list, tuple)) else [robot] * len(gaits)
    if len(robots) != len(gaits):
        raise ParameterError("robot", f"{len(robots)} robots",
                             f"one robot or one per gait ({len(gaits)})")
    for i, (r, g) in enumerate(zip(robots, gaits, strict=True)):
        if not isinstance(r, Robot):
            raise ParameterError(f"robot[{i}]", r, "a rollerblader.Robot")
        if not isinstance(g, Gait):
            raise ParameterError(f"gaits[{i}]", g, "a rollerblader.Gait")
    if "output" in kwargs:
        raise ParameterError("output", kwargs["output"], "no output sinks in a batch (each "
                             "run's samples come back in its result)")
    jobs = [(r, g, kwargs) for r, g in zip(robots, gaits, strict=True)]
    if not jobs:
        return BatchResult()
    local = workers == 1 and scheduler is None and client is None
    if local:
        from .._progress import progress_bar

        bar = progress_bar(len(jobs), "simulate", "run", show=progress)
        out = BatchResult()
        try:
            for job in jobs:
                out.append(run_one(job))
                bar.update(1)
        finally:
            bar.close()
        return out
    from ..parallel import EngineOptions, map_chunks

    options = EngineOptions(scheduler=scheduler, workers=workers, chunk_size=chunk_size,
                            progress=progress, client=client)
    return BatchResult(map_chunks(run_one, jobs, options=options,
                                  failed=lambda r: not r.success, desc="simulate"))


def simulated_seconds(batch: BatchResult) -> float:
    """Simulated time of the finished runs of a batch [s] (for throughput figures).

    Parameters
    ----------
    batch : BatchResult
        The batch.
    """
    return math.fsum(float(r.t[-1]) for r in batch.ok)
