"""Ranges every gait family checks against (the planar model's leg).

LEG_REACH is the range of leg extension d [m] a gait may ask for: the reference gaits use
0.27-0.42 m; a real leg (see docs/hardware.md) reaches less far than this and checks its
own limits before playing a gait. |gamma| must stay below pi/2: a leg folded onto the body's
y axis from the other side would put the pivot between blade and platform.
"""

import math

LEG_REACH = (0.15, 0.60)
GAMMA_LIMIT = 0.5 * math.pi
