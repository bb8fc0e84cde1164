"""Parameter sweeps over gaits and robots, run on Dask (docs/sweeps.md)."""

from .engine import EngineOptions, map_chunks

__all__ = ["EngineOptions", "map_chunks"]
