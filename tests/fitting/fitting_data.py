"""Synthetic experiments for the fitting tests."""

from __future__ import annotations

import numpy as np


def noisy_experiment(traj, *, every: int = 10, sigma: float = 5e-4,
                     sigma_theta: float = 5e-3, seed: int = 1, pre_roll: float = 0.5):
    """A simulated run as a 10 Hz tracker records it: every ``every``-th sample of a
    100 Hz run, white position [m] and heading [rad] noise, and ``pre_roll`` [s] of the
    robot at rest before it moves (a video started early: the clock is ``pre_roll`` s
    late, time offset ``-pre_roll``)."""
    from rollerblader.tracking import Experiment

    e = Experiment.from_trajectory(traj)
    rng = np.random.default_rng(seed)
    k = np.arange(0, len(e.t), every)
    h = e.t[k[1]] - e.t[k[0]]
    rest = np.arange(1, int(round(pre_roll / h)) + 1)[::-1]
    t = np.concatenate([-h * rest, e.t[k]]) + pre_roll
    first = np.zeros(rest.size, dtype=int)
    idx = np.concatenate([first, k])
    return Experiment(t, e.x[idx] + rng.normal(0, sigma, idx.size),
                      e.y[idx] + rng.normal(0, sigma, idx.size),
                      e.theta[idx] + rng.normal(0, sigma_theta, idx.size))
