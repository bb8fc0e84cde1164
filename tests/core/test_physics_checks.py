"""Checks a broken model could not pass: the energy against a closed form written here
from the geometry, a singular crossing with momentum in both formulations, a touchdown
while the landing leg moves, and the periodicity report against the samples."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg
from rollerblader.model.kernels import world_terms
from rollerblader.simulation import simulate

ROBOT = Robot(M=3.2, Ic=0.05, Ip=0.004, m=0.3, b=0.13)


def closed_form_energy(robot: Robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The Lagrangian of docs/conventions.md (Lagrangian), written out from the positions:
    B_i = O + R(theta) c_i + d_i w_i, w1 = (-sin(theta+g1), cos(theta+g1)),
    w2 = (sin(theta+g2), -cos(theta+g2)), c1 = (0, b), c2 = (0, -b)."""
    x, y, th, g1, d1, g2, d2 = q.T
    xd, yd, thd, g1d, d1d, g2d, d2d = qd.T
    b = robot.b
    T = 0.5 * robot.M * (xd**2 + yd**2) + 0.5 * robot.Ic * thd**2
    T += 0.5 * robot.Ip * ((thd + g1d) ** 2 + (thd + g2d) ** 2)
    for side, g, d, gd, dd in ((+1, g1, d1, g1d, d1d), (-1, g2, d2, g2d, d2d)):
        a = th + g
        w = side * np.stack([-np.sin(a), np.cos(a)])
        dw = side * np.stack([-np.cos(a), -np.sin(a)]) * (thd + gd)
        # d/dt of R(theta) c with c = (0, side b): side b (-cos th, -sin th) thetadot
        dRc = side * b * np.stack([-np.cos(th), -np.sin(th)]) * thd
        v = np.stack([xd, yd]) + dRc + dd * w + d * dw
        T += 0.5 * robot.m * (v[0] ** 2 + v[1] ** 2)
    return T


@pytest.mark.parametrize("name", ["asymmetric", "gait2"])
@pytest.mark.parametrize("form", ["reduced", "full"])
def test_energy_is_the_closed_form_kinetic_energy(name, form):
    res = simulate(ROBOT, get_gait(name), cycles=2, formulation=form)
    expected = closed_form_energy(ROBOT, res.q, res.qdot)
    assert float(expected.max()) > 0.1
    np.testing.assert_allclose(res.energy, expected, rtol=1e-10, atol=1e-12)
    # the start event's energy is the closed form at the first sample too
    assert res.start.energy_after == pytest.approx(float(expected[0]), rel=1e-10, abs=1e-12)


def test_a_consistent_start_keeps_its_energy():
    """Starting on the constraints with the gait's own velocity is no impulse: the
    energy just after the start equals the closed form of the given state."""
    gait = get_gait("asymmetric")
    first = simulate(ROBOT, gait, cycles=1)
    xi = first.body_velocity[50]  # a velocity the blades accept at t = 0.5 s ...
    shifted = Gait("shifted", *_shift_legs(gait, 0.5), gait.period)
    res = simulate(ROBOT, shifted, cycles=0.5, initial_velocity=xi)
    q0 = np.concatenate([[0.0, 0.0, 0.0], shifted.shape(0.0).r])
    qd0 = np.concatenate([xi[:2], [xi[2]], shifted.shape(0.0).rdot])
    e0 = float(closed_form_energy(ROBOT, q0[None], qd0[None])[0])
    assert not res.start.impulsive
    assert res.start.energy_before == pytest.approx(e0, rel=1e-9)
    assert res.start.energy_after == pytest.approx(e0, rel=1e-7)


def _shift_legs(gait, dt):
    """The legs of a sinusoidal gait started ``dt`` seconds later in its cycle."""
    out = []
    for leg in (gait.left, gait.right):
        def shifted(s):
            return Sinusoid(s.offset, s.amplitude, s.period,
                            s.phase + 2 * math.pi * dt / s.period)
        out.append(SinusoidalLeg(shifted(leg.gamma), shifted(leg.d)))
    return out


def test_singular_crossings_with_momentum_agree_in_both_formulations():
    """Unequal amplitudes through gamma1 = gamma2 = 0 twice a cycle: the basis of S_q
    must stay continuous (its sign flips) while the robot carries momentum."""
    d = Sinusoid(0.345, 0.075, 1.0, 1.5 * math.pi)
    gait = Gait("unequal", SinusoidalLeg(Sinusoid(0.0, 0.3), d),
                SinusoidalLeg(Sinusoid(0.0, -0.12), d), 1.0)
    red = simulate(ROBOT, gait, cycles=3, formulation="reduced")
    full = simulate(ROBOT, gait, cycles=3, formulation="full")
    # it moves and spins, so the crossings at t = 0.5, 1, 1.5 ... happen with momentum
    crossings = np.searchsorted(red.t, [0.5, 1.0, 1.5, 2.0, 2.5])
    assert abs(red.q[-1, 0]) > 0.2 and red.energy[crossings].min() > 0.05
    assert np.abs(red.q[:, :3] - full.q[:, :3]).max() < 1e-7
    assert np.abs(red.qdot[:, :3] - full.qdot[:, :3]).max() < 1e-6
    assert np.all(np.isfinite(red.qdot)) and red.extremes["residual_max"] < 1e-9


@dataclass(frozen=True)
class _SkatingLiftLeg(SinusoidalLeg):
    """A sinusoidal leg whose blade is up over part of the cycle (a test-only family):
    it touches down while gamma and d are still moving."""

    up: tuple[float, float] = (0.3, 0.55)

    def switches(self, period):
        return True, (self.up[0] * period, self.up[1] * period)


def test_touchdown_while_the_leg_moves_conserves_momentum_along_the_new_fibre():
    d = Sinusoid(0.345, 0.075, 1.0, 1.5 * math.pi)
    left = _SkatingLiftLeg(Sinusoid(0.35, 0.25), d)
    right = SinusoidalLeg(Sinusoid(-0.35, 0.15, 1.0, math.pi / 3),
                          Sinusoid(0.345, 0.05, 1.0, math.pi))
    gait = Gait("moving-touchdown", left, right, 1.0)
    for form in ("reduced", "full"):
        res = simulate(ROBOT, gait, cycles=2, formulation=form)
        touch = [e for e in res.events if e.kind == "touchdown"]
        assert len(touch) == 2
        for e in touch:
            rd = np.asarray(e.qdot_after[3:])
            assert np.abs(rd).max() > 0.1  # the leg is moving as it lands
            np.testing.assert_allclose(e.qdot_before[3:], e.qdot_after[3:], atol=1e-12)
            k = int(np.searchsorted(res.t, e.t - 1e-12))
            q = np.concatenate([res.q[k, :3], gait.shape(e.t).r])
            M, h, Om, Omd = np.empty((7, 7)), np.empty(7), np.empty((2, 7)), np.empty(2)
            world_terms(q, np.zeros(7), ROBOT.params, M, h, Om, Omd)
            _, _, vt = np.linalg.svd(Om[:, :3])
            fibre = vt[2:]  # both blades down after
            p_minus = (M @ np.asarray(e.qdot_before))[:3]
            p_plus = (M @ np.asarray(e.qdot_after))[:3]
            for xi in fibre:
                assert abs(p_minus @ xi - p_plus @ xi) < 1e-9
            assert np.abs(Om @ np.asarray(e.qdot_after)).max() < 1e-9
    a = simulate(ROBOT, gait, cycles=2, formulation="reduced")
    b = simulate(ROBOT, gait, cycles=2, formulation="full")
    assert np.abs(a.q[:, :3] - b.q[:, :3]).max() < 1e-8


def test_periodicity_reports_the_displacement_of_the_samples():
    res = simulate(ROBOT, get_gait("symmetric"), cycles=4)
    per = res.periodicity()
    assert per["settled"] and per["after_cycles"] == 0
    # from the samples at t = 1 s and t = 2 s, independently of the cycle record
    i1, i2 = np.searchsorted(res.t, [1.0, 2.0])
    assert per["displacement_per_cycle"]["x"] == pytest.approx(
        res.q[i2, 0] - res.q[i1, 0], abs=1e-9)
    assert per["displacement_per_cycle"]["x"] > 1.0
    assert abs(per["displacement_per_cycle"]["y"]) < 1e-9
    np.testing.assert_allclose(res.cycle_q[:, 0], res.q[np.searchsorted(res.t, [0, 1, 2, 3, 4]),
                                                          0], atol=1e-12)


def test_a_gait_that_is_still_spinning_up_is_not_settled():
    res = simulate(Robot(), get_gait("gait2"), cycles=4)
    per = res.periodicity()
    assert not per["settled"] and "differ" in per["reason"]
    spins = res.cycle_displacements()[:, 2]
    assert abs(spins[-1] - spins[0]) > 1e-3  # the reason: each cycle turns more
