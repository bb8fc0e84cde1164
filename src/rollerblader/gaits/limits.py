"""Ranges every gait family checks against (the planar model's leg).

LEG_REACH is the range of leg extension d [m] a gait may ask for: the reference gaits use
0.27-0.42 m; a real leg (see docs/hardware.md) reaches less far than this and checks its
own limits before playing a gait. |gamma| must stay below pi/2: a leg folded onto the body's
y axis from the other side would put the pivot between blade and platform.
"""

import math

from .._validation import ParameterError

LEG_REACH = (0.15, 0.60)
GAMMA_LIMIT = 0.5 * math.pi


def check_ranges(where: str, d_range: tuple[float, float], gamma_range: tuple[float, float],
                 down) -> None:
    """Raise a ParameterError unless d stays within LEG_REACH, gamma strictly within
    +-GAMMA_LIMIT and ``down`` is a bool (the checks of a leg whose variables move
    over known ranges).

    Parameters
    ----------
    where : str
        The leg's name in messages (e.g. ``"gait.left"``).
    d_range, gamma_range : (float, float)
        Smallest and largest d [m] and gamma [rad] over the gait.
    down : bool
        The leg's ``down`` flag.
    """
    lo, hi = d_range
    if lo < LEG_REACH[0] or hi > LEG_REACH[1]:
        raise ParameterError(f"{where}.d", f"range {lo:.4g}..{hi:.4g} m",
                             f"d to stay within {LEG_REACH[0]}..{LEG_REACH[1]} m")
    glo, ghi = gamma_range
    if glo <= -GAMMA_LIMIT or ghi >= GAMMA_LIMIT:
        raise ParameterError(f"{where}.gamma", f"range {glo:.4g}..{ghi:.4g} rad",
                             "gamma to stay strictly within -pi/2..pi/2 rad")
    if not isinstance(down, bool):
        raise ParameterError(f"{where}.down", down, "true or false")
