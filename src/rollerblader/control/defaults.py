"""The gait family shipped with the package, for ``plan``, ``follow`` and ``teleop``.

It was made by the package itself (nothing in it is typed by hand), with

    rollerblader synthesize-family --grid "DX=0:0.3:4,DTHETA=-0.5:0.5:5" \\
        --out src/rollerblader/data/families/type2-join --cost robust --budget 30

(type2, order 2, joined at (0.35, 0.345, -0.35, 0.345) with the legs still, each member
the gait least changed by a leg 10 % weak), and ``tests/control/test_follow.py`` checks
every member against the simulator.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from ..synthesis.gait_family import GaitFamily

DEFAULT_FAMILY = Path(__file__).resolve().parent.parent / "data" / "families" / "type2-join"


@lru_cache(maxsize=1)
def default_family() -> GaitFamily:
    """The shipped family (loaded once)."""
    return GaitFamily.load(DEFAULT_FAMILY)
