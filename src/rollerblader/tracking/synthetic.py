"""Made-up trajectories with known motion, for checking a tracking set-up end to end.

They are kinematic stand-ins (not simulations): smooth paths of the platform with legs that
swing as in the reference gaits, starting from rest. Render one
(:func:`~.render.render_video`), track it, and compare with the truth.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import ParameterError, finite
from ..trajectory import Trajectory

KINDS = ("undulate", "circle", "spin", "wander")


def _smoothstep(t: np.ndarray, t1: float) -> np.ndarray:
    """0 -> 1 over [0, t1] with zero slope at both ends."""
    s = np.clip(t / t1, 0.0, 1.0) if t1 > 0 else np.ones_like(t)
    return s * s * (3.0 - 2.0 * s)


def _ramped_integral(t: np.ndarray, rate: float, t1: float) -> np.ndarray:
    """Integral of rate * smoothstep(t / t1) dt (starts from rest)."""
    if t1 <= 0:
        return rate * t
    s = np.clip(t / t1, 0.0, 1.0)
    inside = rate * t1 * (s**3 - 0.5 * s**4)
    return np.where(t <= t1, inside, rate * (0.5 * t1 + (t - t1)))


def demo_trajectory(kind: str = "undulate", *, duration: float = 4.0, rate: float = 100.0,
                    period: float = 1.0, speed: float = 0.25, seed: int = 0) -> Trajectory:
    """A synthetic trajectory.

    Parameters
    ----------
    kind : {"undulate", "circle", "spin", "wander"}
        ``undulate``: forward along x with a sideways wave, heading along the path (like
        the ``symmetric`` gait with a wiggle). ``circle``: a circle of radius 0.5 m at
        ``speed``, heading along it, crossing +-pi. ``spin``: turning in place through
        several turns, with a wobble (like ``antisymmetric``). ``wander``: a random smooth
        path with turns both ways.
    duration : float
        Length [s].
    rate : float
        Samples per second [1/s].
    period : float
        Gait cycle period T [s] (the legs' swing, the wave).
    speed : float
        Mean forward speed [m/s] (``spin``: turning rate is ``speed / 0.1`` rad/s).
    seed : int
        For ``wander``.
    """
    if kind not in KINDS:
        raise ParameterError("kind", kind, f"one of {list(KINDS)}")
    duration = finite("duration", duration, low=0.0, low_open=True)
    rate = finite("rate", rate, low=1.0)
    period = finite("period", period, low=0.0, low_open=True)
    speed = finite("speed", speed, low=0.0)
    n = int(round(duration * rate)) + 1
    t = np.linspace(0.0, duration, n)
    w = 2.0 * math.pi / period
    ramp = _smoothstep(t, period)
    if kind == "undulate":
        x = _ramped_integral(t, speed, period)
        y = 0.02 * ramp * np.sin(w * t)
        # heading along the fully developed wave (well defined from rest)
        theta = ramp * np.arctan2(0.02 * w * np.cos(w * t), max(speed, 1e-9))
    elif kind == "circle":
        R = 0.5
        phi = _ramped_integral(t, speed / R, period)
        x = R * np.sin(phi)
        y = R * (1.0 - np.cos(phi))
        theta = phi + 0.05 * ramp * np.sin(w * t)
    elif kind == "spin":
        omega = speed / 0.1
        theta = _ramped_integral(t, omega, period) + 0.15 * ramp * np.sin(w * t)
        x = 0.01 * ramp * np.sin(2 * w * t)
        y = 0.01 * ramp * (1.0 - np.cos(2 * w * t))
    else:
        rng = np.random.default_rng(seed)
        k = np.arange(1, 5)
        amp = rng.normal(0.0, 0.6, 4) / k
        ph = rng.uniform(0, 2 * math.pi, 4)
        turn = np.sum(amp[:, None] * np.sin(2 * math.pi * k[:, None] * t[None, :] / duration
                                              + ph[:, None]), axis=0)
        omega = ramp * (turn + 0.6 * np.sin(w * t))
        theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])
        v = speed * ramp
        x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] * np.cos(theta[1:])
                                                    + v[:-1] * np.cos(theta[:-1])) * np.diff(t))])
        y = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] * np.sin(theta[1:])
                                                    + v[:-1] * np.sin(theta[:-1])) * np.diff(t))])
    g1 = 0.3 * ramp * np.sin(w * t)
    g2 = -g1 if kind != "spin" else g1
    d = 0.345 + 0.075 * np.sin(w * t + 1.5 * math.pi) * ramp
    q = np.column_stack([x, y, theta, g1, d, g2, d])
    qdot = np.gradient(q, t, axis=0)
    contacts = np.ones((n, 2), dtype=bool)
    return Trajectory(t, q, qdot, contacts)
