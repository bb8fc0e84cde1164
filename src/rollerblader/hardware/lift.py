"""Blade height over a gait: zero while a blade is down, a lift profile while it is up.

A gait prescribes the planar shape (gamma, d) and when each blade is on the ground; the
prototype also has to lift a blade clear of the ground while it is up (RETURN of a
Type I gait). Over each flight, from liftoff at t_lo to touchdown at t_td, with
``s = (t - t_lo) / (t_td - t_lo)``, the blade's lowest point is at::

    height = clearance * ramp(s / rise)          for s < rise
           = clearance                           for rise <= s <= 1 - rise
           = clearance * ramp((1 - s) / rise)    for s > 1 - rise,
    ramp(u) = (1 - cos(pi u)) / 2,

so it leaves and meets the ground with zero vertical speed (the height is continuous
with a continuous first derivative at touchdown and liftoff) and holds the clearance for
the middle of the flight. ``rise = 0.5`` gives the plain ``sin^2(pi s)`` bump. A blade
that is up for the whole gait stays at the clearance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import finite
from ..gaits import Gait


@dataclass(frozen=True)
class LiftProfile:
    """How high and how sharply a blade is lifted while it is up.

    Parameters
    ----------
    clearance : float
        Height of the blade's lowest point above the ground at the top of the lift [m].
    rise : float
        Fraction of each flight spent rising (and as much spent lowering), in (0, 0.5].
    """

    clearance: float = 0.025
    rise: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "clearance",
                           finite("lift.clearance", self.clearance, low=0.0, high=0.2))
        object.__setattr__(self, "rise", finite("lift.rise", self.rise, low=0.0,
                                                high=0.5, low_open=True))

    def height(self, s: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Height [m] and its time derivative [m/s] at flight fraction ``s`` in [0, 1] of
        a flight lasting ``duration`` [s].

        Parameters
        ----------
        s : numpy.ndarray
            Fraction of the flight elapsed, in [0, 1].
        duration : float
            Duration of the flight (the blade-up time) [s].
        """
        s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
        f = self.rise
        u = np.where(s < 0.5, s / f, (1.0 - s) / f)
        sign = np.where(s < 0.5, 1.0, -1.0)
        inside = u < 1.0
        h = np.where(inside, 0.5 * (1.0 - np.cos(math.pi * np.minimum(u, 1.0))), 1.0)
        dh = np.where(inside, 0.5 * math.pi * np.sin(math.pi * np.minimum(u, 1.0)), 0.0)
        return self.clearance * h, self.clearance * dh * sign / (f * duration)


def blade_heights(gait: Gait, t: np.ndarray, lift: LiftProfile = LiftProfile()
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each blade's height and vertical speed over the gait at times ``t``.

    Parameters
    ----------
    gait : Gait
        Any gait; only its contact schedule is read.
    t : array, shape (n,)
        Times [s] (any order, any range: the schedule is periodic).
    lift : LiftProfile
        Clearance and shape of the lift.

    Returns
    -------
    height, height_rate : ndarray, shape (n, 2)
        [m] and [m/s], column 0 the left blade, column 1 the right one.
    down : ndarray of bool, shape (n, 2)
        Whether each blade is on the ground (right-continuous, as the gait's schedule).
    """
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    n = tt.size
    h = np.zeros((n, 2))
    hd = np.zeros((n, 2))
    down = np.array([gait.contacts(float(x)) for x in tt], dtype=bool).reshape(n, 2)
    if n == 0:
        return h, hd, down
    period = gait.period
    lo_t, hi_t = float(tt.min()) - 2 * period, float(tt.max()) + 2 * period
    events = gait.contact_events(lo_t, hi_t)
    for blade in (0, 1):
        up = ~down[:, blade]
        if not up.any():
            continue
        lifts = np.array([e.t for e in events if e.blade == blade and e.kind == "liftoff"])
        lands = np.array([e.t for e in events if e.blade == blade and e.kind == "touchdown"])
        if lifts.size == 0 or lands.size == 0:  # never touches down: held at clearance
            h[up, blade] = lift.clearance
            continue
        tu = tt[up]
        i_lo = np.searchsorted(lifts, tu, side="right") - 1  # last liftoff <= t
        i_td = np.searchsorted(lands, tu, side="right")      # first touchdown > t
        t_lo = lifts[np.clip(i_lo, 0, lifts.size - 1)]
        t_td = lands[np.clip(i_td, 0, lands.size - 1)]
        duration = t_td - t_lo
        s = (tu - t_lo) / duration
        hh, dd = lift.height(s, 1.0)
        h[up, blade] = hh
        hd[up, blade] = dd / duration
    return h, hd, down
