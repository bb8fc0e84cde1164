"""The search finds what is reachable: targets made from what scaled built-in gaits really
do (so each is reachable by construction, within the limits) are reached within 1 %.
The full grid is benchmarks/bench_synthesis.py --grid."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg, get_gait
from rollerblader.model.robot import Robot
from rollerblader.simulation import simulate
from rollerblader.synthesis import Limits, Target, synthesize
from rollerblader.synthesis.limits import measure
from rollerblader.synthesis.target import compose, size

ROBOT = Robot()


def _scaled_type2(name: str, scale: float, turn: tuple[float, float]) -> Gait:
    """A built-in sinusoidal gait with amplitudes times ``scale`` and the leg angles'
    offsets moved by ``turn`` [rad]."""
    g = get_gait(name)

    def leg(lg, dg):
        return SinusoidalLeg(Sinusoid(lg.gamma.offset + dg, scale * lg.gamma.amplitude,
                                      lg.gamma.period, lg.gamma.phase),
                             Sinusoid(lg.d.offset, scale * lg.d.amplitude, lg.d.period,
                                      lg.d.phase))
    return Gait(f"{name}-x{scale:g}", leg(g.left, turn[0]), leg(g.right, turn[1]), g.period,
                family="type2")


def _scaled_type1(name: str, scale: float) -> Gait:
    """A built-in Type I gait with both strokes (d_end - d_start) times ``scale``."""
    g = get_gait(name)

    def leg(lg):
        return replace(lg, d_end=lg.d_start + scale * (lg.d_end - lg.d_start))
    return Gait(f"{name}-x{scale:g}", leg(g.left), leg(g.right), g.period, family="type1")


def _per_cycle_from_rest(gait: Gait, n: int):
    """The motion g per cycle with g^n the pose after n cycles from rest (the same
    rotation each cycle), checked by composing it n times."""
    run = simulate(ROBOT, gait, cycles=n)
    pose = run.cycle_q[n] - run.cycle_q[0]
    th = pose[2] / n
    s = sum(np.exp(1j * k * th) for k in range(n))
    z = complex(pose[0], pose[1]) / s
    g = np.array([z.real, z.imag, th])
    out = np.zeros(3)
    for _ in range(n):
        out = compose(out, g)
    assert np.allclose(out, pose, atol=1e-9)
    return g


def _steady(gait: Gait):
    run = simulate(ROBOT, gait, cycles=80)
    per = run.periodicity()
    assert per["settled"], f"{gait.name} does not settle"
    d = per["displacement_per_cycle"]
    return [d["x"], d["y"], d["theta"]]


CASES = [
    # (family, gait maker, from_rest)
    ("type2", lambda: _scaled_type2("symmetric", 0.6, (0.1, 0.1)), None),
    ("type2", lambda: _scaled_type2("asymmetric", 0.6, (0.0, 0.0)), 3),
    ("type1", lambda: _scaled_type1("gait1", 0.6), 3),
    pytest.param("type1", lambda: _scaled_type1("gait2", 0.8), None,
                 marks=pytest.mark.xfail(reason=(
                     "known miss: GAIT 2 x0.8 settles only after 55 cycles (its multiplier "
                     "is near 1, so the orbit equations xi(T) = xi0 are nearly singular); "
                     "the search stops 0.2 % off with the orbit not closed"), strict=True)),
    ("type1", lambda: _scaled_type1("gait1", 0.6), 10),
]


@pytest.mark.parametrize("fam, make, from_rest", CASES,
                         ids=["type2-steady", "type2-from-rest", "type1-from-rest",
                              "type1-steady", "type1-from-rest-10"])
def test_a_target_a_scaled_built_in_gait_achieves_is_reached(fam, make, from_rest):
    gait = make()
    assert measure(gait, Limits(), fam == "type2").margins.min() >= 0.0  # within limits
    vec = _steady(gait) if from_rest is None else _per_cycle_from_rest(gait, from_rest)
    target = Target(*vec, from_rest=from_rest)
    res = synthesize(target, fam, choose=False)
    assert res.relative_error <= 0.01
    # independent of the search: the result's gait simulated at the default tolerance
    if from_rest is None and fam == "type1":
        run = simulate(ROBOT, res.gait, cycles=2, initial_velocity=res.initial_velocity)
        got = run.cycle_displacements()[-1]
    elif from_rest is None:
        got = simulate(ROBOT, res.gait, cycles=2).cycle_displacements()[-1]
    else:
        got = _per_cycle_from_rest(res.gait, from_rest)
    assert size(got - target.vector) / target.size <= 0.01
