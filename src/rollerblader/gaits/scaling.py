"""Gaits with each leg's stroke scaled: what a weak motor (gain below 1) or a stronger one
plays instead of the commanded gait, scaled about a fixed shape so that a gait that starts
there still does."""

from __future__ import annotations

import numpy as np

from .._validation import ParameterError
from .fourier import FourierLeg, FourierSeries
from .gait import Gait
from .sinusoidal import Sinusoid, SinusoidalLeg


def _scaled_leg(leg, g: float, ag: float, ad: float):
    if isinstance(leg, FourierLeg):
        def fs(s, a):
            return FourierSeries(a + g * (s.offset - a), tuple(g * c for c in s.cos),
                                 tuple(g * c for c in s.sin))
        return FourierLeg(fs(leg.gamma, ag), fs(leg.d, ad), leg.down)

    def ss(s, a):
        return Sinusoid(a + g * (s.offset - a), g * s.amplitude, s.period, s.phase)
    return SinusoidalLeg(ss(leg.gamma, ag), ss(leg.d, ad), leg.down)


def scale_strokes(gait: Gait, gains: tuple[float, float], about: np.ndarray) -> Gait:
    """``gait`` with each leg's stroke scaled by its gain about the shape ``about``
    (gamma1, d1, gamma2, d2): a weak motor that turns its leg less far. Two-blade gaits
    (sinusoidal and Fourier legs) are scaled; any other gait is returned as it is (a
    brake's slow positioning moves, which a weak motor completes).

    Parameters
    ----------
    gait : Gait
        The commanded gait.
    gains : (float, float)
        Left and right gains (1: the commanded stroke).
    about : numpy.ndarray, shape (4,)
        The shape the scaling keeps fixed [rad, m] (the join shape, so that cycles meet).
    """
    if gains == (1.0, 1.0) or not all(isinstance(leg, (FourierLeg, SinusoidalLeg))
                                      for leg in (gait.left, gait.right)):
        return gait  # other gaits (a brake's slow positioning moves) play as commanded
    if len(gains) != 2:
        raise ParameterError("gains", gains, "two gains (left, right)")
    legs = []
    for i, leg in enumerate((gait.left, gait.right)):
        g, ag, ad = gains[i], float(about[2 * i]), float(about[2 * i + 1])
        legs.append(_scaled_leg(leg, g, ag, ad))
    return Gait(gait.name, legs[0], legs[1], gait.period, gait.description,
                family=gait.family, steering=gait.steering)
