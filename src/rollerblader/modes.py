"""The contact modes of the robot, defined once (docs/conventions.md, Nonholonomic constraints).

A mode says which blades are on the ground. Everything that names, numbers or counts
modes (the symbolic derivation, the compiled kernels, the results, the CLI) reads this
table; the compiled kernels use a mode's position in :data:`MODES` as its index.
"""

from __future__ import annotations

# name -> indices of the blades that are down (0 left, 1 right), in index order
MODE_BLADES: dict[str, tuple[int, ...]] = {"both": (0, 1), "left": (0,), "right": (1,),
                                           "none": ()}
MODES: tuple[str, ...] = tuple(MODE_BLADES)
# index -> (left down, right down)
MODE_DOWN: tuple[tuple[bool, bool], ...] = tuple((0 in b, 1 in b)
                                                 for b in MODE_BLADES.values())


def mode_index(contacts: tuple[bool, bool]) -> int:
    """Index (into :data:`MODES`) of the mode with blades (left down, right down).

    Parameters
    ----------
    contacts : (bool, bool)
        Whether the (left, right) blades are down.
    """
    return MODE_DOWN.index((bool(contacts[0]), bool(contacts[1])))
