"""Parameter sweeps over gaits and robots, run on Dask (docs/sweeps.md).

Importing this package is light: Dask, pyarrow, pandas and matplotlib are imported when a
sweep runs, is read or is plotted.
"""

from .engine import EngineOptions, map_chunks
from .plot import plot_sweep
from .run import RunContext, SweepReport, run_one, run_sweep
from .spec import Axis, SweepSpec, load_spec, parse_spec
from .store import read_sweep, read_trajectory

__all__ = ["Axis", "EngineOptions", "RunContext", "SweepReport", "SweepSpec", "load_spec",
           "map_chunks", "parse_spec", "plot_sweep", "read_sweep", "read_trajectory",
           "run_one", "run_sweep"]
