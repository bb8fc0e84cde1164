"""Imported once by the forkserver that the sweep engine's local workers are forked from:
loads the simulator and its compiled kernels there, so that every worker starts warm.

A failure here only means the workers load the kernels themselves on their first run.
"""

import contextlib

with contextlib.suppress(Exception):
    from .run import load_kernels

    load_kernels("reduced")
