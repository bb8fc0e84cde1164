"""The singular-instant scan's pruning (simulation/singular.py): skipping the samples
of pieces where a gamma stays away from every multiple of pi finds exactly the instants
that sampling everything finds, and on a servo-followed gait it evaluates few samples.

(Here with the fitting tests because the pruning is what makes a fit's runs of a
servo-followed gait cheap: hundreds of short spline pieces per cycle.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.gaits import gait_names
from rollerblader.gaits.path import Segment, ShapePath
from rollerblader.hardware.servo_model import ServoDynamics, follow
from rollerblader.simulation import singular

P = Robot().params
WINDOW = 1e-3


def _same(a, b):
    return np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


# the fixed-blade gaits (a steered gait's singular configurations are its own matter:
# steer-sideways holds gamma = 0 throughout, every sample an instant)
FIXED_BLADE = [n for n in gait_names() if getattr(get_gait(n), "steering", None) is None]


@pytest.mark.parametrize("name", FIXED_BLADE)
def test_pruned_scan_finds_what_the_full_scan_finds_on_every_builtin_gait(name):
    gait = get_gait(name)
    plants = [gait, follow(gait, ServoDynamics(tau=0.05, gain=(0.9, 1.0)), tol=1e-7,
                           max_knots=1024).gait]
    for g in plants:
        for t0, t1 in ((0.0, g.period), (0.3 * g.period, 1.7 * g.period)):
            full = singular.scan(g.path, t0, t1, P, WINDOW, prune=False)
            assert _same(singular.scan(g.path, t0, t1, P, WINDOW), full), (g.name, t0, t1)


def _random_variable(rng, period, pieces, layers):
    """Random pieces (cubic plus sine, local time origin anywhere) covering [0, period),
    with optional layers over the whole period on top (as a Fourier series has)."""
    segs = []
    edges = np.sort(np.concatenate([[0.0, period], rng.uniform(0, period, pieces - 1)]))
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b - a > 1e-6:
            segs.append(_random_segment(rng, a, b))
    segs += [_random_segment(rng, 0.0, period) for _ in range(layers)]
    return tuple(segs)


def _random_segment(rng, a, b):
    tau0 = a if rng.random() < 0.7 else rng.uniform(-1.0, 1.0)
    poly = rng.normal(0.0, 0.5, 4) / np.array([1.0, 1.0, 2.0, 6.0])
    amp = float(rng.normal(0.0, 0.5)) if rng.random() < 0.5 else 0.0
    return Segment(float(a), float(b), float(tau0), tuple(float(c) for c in poly), amp,
                   float(rng.uniform(0, 20)), float(rng.uniform(0, 6)))


def _random_path(rng):
    period = float(rng.choice([1.0, 0.7, math.inf]))
    cover = period if math.isfinite(period) else 5.0
    pieces = int(rng.integers(1, 40))
    g1 = _random_variable(rng, cover, pieces, int(rng.integers(0, 2)))
    # often both gammas equal: then every zero of sin gamma1 is a singular instant
    g2 = g1 if rng.random() < 0.6 else _random_variable(rng, cover, pieces, 0)
    d = (Segment(0.0, cover),)
    return ShapePath((period,) * 4, (g1, d, g2, d)), cover


def test_pruned_scan_matches_the_full_scan_on_random_paths():
    rng = np.random.default_rng(12)
    compared = instants = 0
    for _ in range(120):
        path, cover = _random_path(rng)
        t0 = float(rng.uniform(0, 0.3))
        t1 = float(rng.uniform(0.5, 3.0)) if cover != 5.0 else 4.9
        try:
            full = singular.scan(path, t0, t1, P, WINDOW, prune=False)
        except (ValueError, FloatingPointError):   # a basis at a random shape can fail
            continue
        assert _same(singular.scan(path, t0, t1, P, WINDOW), full)
        compared += 1
        instants += len(full[0])
    assert compared > 100 and instants > 100   # the comparison saw many instants


def test_a_skipped_interval_keeps_its_gamma_away_from_every_multiple_of_pi():
    # the bound itself, checked by dense sampling: wherever _reach says a gamma cannot
    # come within REACH_MARGIN of k pi, it does not (so sin^2 > 1e-4 there)
    rng = np.random.default_rng(5)
    skipped = 0
    for _ in range(60):
        path, _ = _random_path(rng)
        for k in (0, 2):
            edges, reach, _period = singular._reach(path, k)
            for j in np.flatnonzero(~reach):
                t = np.linspace(edges[j], edges[j + 1], 200, endpoint=False)
                g = path(t).r[:, k]
                dist = np.abs(g - math.pi * np.round(g / math.pi))
                assert dist.min() > singular.REACH_MARGIN
                assert np.min(np.sin(g) ** 2) > 1e-4
                skipped += 1
    assert skipped > 200


def test_on_a_servo_followed_gait_few_samples_are_evaluated():
    g = follow(get_gait("asymmetric"), ServoDynamics(tau=0.05), tol=1e-7,
               max_knots=1024).gait
    t1 = 3 * g.period
    base = singular._time_scale(g.path)
    n = max(16, int(math.ceil(512 * t1 / base)) + 1)
    kept = singular._candidate_samples(g.path, 0.0, t1, n, t1 / (n - 1))
    assert n > 100_000 and kept.size < 0.01 * n
