"""Many simulations at once, on all cores.

The compiled kernels release the GIL, so a pool of threads runs the integrations in
parallel while each run's bookkeeping stays in Python.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

from .._validation import ParameterError
from ..gaits.gait import Gait
from ..model.robot import Robot
from .result import SimResult
from .simulate import simulate


def simulate_many(robot: Robot | Sequence[Robot], gaits: Sequence[Gait], *,
                  workers: int | None = None, progress: bool = False,
                  **kwargs) -> list[SimResult]:
    """Simulate each gait (with one robot, or one robot per gait), in parallel.

    Parameters
    ----------
    robot : Robot or sequence of Robot
        One robot for all gaits, or one per gait.
    gaits : sequence of Gait
        The gaits to simulate.
    workers : int, optional
        Threads to use; default: the number of cores.
    progress : bool
        Show a progress bar over the runs.
    **kwargs
        Passed to :func:`~rollerblader.simulation.simulate` (cycles, formulation, rate,
        options, ...).

    Returns
    -------
    list of SimResult, in the order of ``gaits``.
    """
    gaits = list(gaits)
    robots = list(robot) if isinstance(robot, (list, tuple)) else [robot] * len(gaits)
    if len(robots) != len(gaits):
        raise ParameterError("robot", f"{len(robots)} robots",
                             f"one robot or one per gait ({len(gaits)})")
    workers = workers or os.cpu_count() or 1
    if not gaits:
        return []
    # compile (or load) the kernels once before the threads start
    simulate(robots[0], gaits[0], **{**kwargs, "cycles": min(kwargs.get("cycles", 1.0), 0.01)})
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(gaits), unit="run", desc="simulate", leave=False)

    def one(args):
        r, g = args
        res = simulate(r, g, **kwargs)
        if bar is not None:
            bar.update(1)
        return res

    try:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            return list(pool.map(one, zip(robots, gaits, strict=True)))
    finally:
        if bar is not None:
            bar.close()
