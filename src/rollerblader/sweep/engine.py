"""The sweep engine's public names, kept importable here: the parallel map lives in
:mod:`rollerblader.parallel` (below the simulator, batches, sweeps and synthesis, which
all use it)."""

from ..parallel import CONNECT_TIMEOUT, EngineOptions, connect, default_chunk_size, map_chunks

__all__ = ["CONNECT_TIMEOUT", "EngineOptions", "connect", "default_chunk_size", "map_chunks"]
