"""Contact transitions and Type I gaits (docs/conventions.md, Contact transitions; paper Eqs. 16-17)."""

import numpy as np
import pytest

from rollerblader import ParameterError, Robot, get_gait
from rollerblader.dynamics.connection import ReducedDynamics
from rollerblader.gaits import Gait, Phase, Sinusoid, SinusoidalLeg, StrokeLeg
from rollerblader.model.kernels import world_terms
from rollerblader.simulation import simulate

ROBOT = Robot()


@pytest.fixture(scope="module")
def runs():
    return {(n, f): simulate(ROBOT, get_gait(n), cycles=5, formulation=f)
            for n in ("gait1", "gait2", "skate-and-stride") for f in ("reduced", "full")}


def _dLdqdot(q, qd):
    M, h, Om, Omd = np.empty((7, 7)), np.empty(7), np.empty((2, 7)), np.empty(2)
    world_terms(np.asarray(q, float), np.asarray(qd, float), ROBOT.params, M, h, Om, Omd)
    return M @ np.asarray(qd, float)


@pytest.mark.parametrize("name", ["gait1", "gait2", "skate-and-stride"])
def test_reduced_and_full_agree_over_five_cycles(runs, name):
    a, b = runs[name, "reduced"], runs[name, "full"]
    assert np.abs(a.q[:, :3] - b.q[:, :3]).max() <= 1e-8
    ea = [(e.t, e.kind, e.blade) for e in a.events]
    assert ea == [(e.t, e.kind, e.blade) for e in b.events]


def test_every_scheduled_contact_change_is_an_event(runs):
    res = runs["gait1", "reduced"]
    kinds = [(e.t, e.blade, e.kind) for e in res.events[1:]]
    # leg 2 lifts at 0.25 and lands at 0.5, leg 1 lifts at 0.75 and lands at 1.0, ...
    assert kinds[:4] == [(0.25, 1, "liftoff"), (0.5, 1, "touchdown"), (0.75, 0, "liftoff"),
                         (1.0, 0, "touchdown")]
    assert len(kinds) == 4 * 5


def test_liftoff_before_touchdown_at_the_same_instant(runs):
    ev = runs["gait2", "reduced"].events
    same = [(a, b) for a, b in zip(ev, ev[1:], strict=False) if a.t == b.t]
    assert same and all(a.kind == "liftoff" and b.kind == "touchdown" for a, b in same)
    assert all(a.mode_after == "none" and b.mode_before == "none" for a, b in same)


@pytest.mark.parametrize("name", ["gait1", "gait2"])
@pytest.mark.parametrize("form", ["reduced", "full"])
def test_touchdown_with_shape_at_rest_does_not_increase_energy(runs, name, form):
    touch = [e for e in runs[name, form].events if e.kind == "touchdown"]
    assert touch
    for e in touch:
        assert np.allclose(e.qdot_before[3:], 0.0, atol=1e-7)  # the reference strokes
        assert e.energy_after <= e.energy_before + 1e-12
    assert sum(e.energy_before - e.energy_after for e in touch) > 0  # some energy is lost


@pytest.mark.parametrize("form", ["reduced", "full"])
def test_liftoff_leaves_the_velocities_unchanged(runs, form):
    for e in runs["gait1", form].events:
        if e.kind == "liftoff":
            assert np.abs(np.subtract(e.qdot_after, e.qdot_before)).max() < 1e-12


@pytest.mark.parametrize("name", ["gait1", "gait2", "skate-and-stride"])
@pytest.mark.parametrize("form", ["reduced", "full"])
def test_touchdown_conserves_momentum_along_the_new_fibre(runs, name, form):
    """(dL/dqdot)- . xi_Q = (dL/dqdot)+ . xi_Q for every xi_Q in the new S_q, computed
    here from the world-frame mass matrix and an independent null space of the new
    constraints' group part."""
    res = runs[name, form]
    for e in res.events:
        if e.kind != "touchdown":
            continue
        k = int(np.searchsorted(res.t, e.t - 1e-12))
        q = np.concatenate([res.q[k, :3], res.q[k, 3:]])
        M, h, Om, Omd = np.empty((7, 7)), np.empty(7), np.empty((2, 7)), np.empty(2)
        world_terms(q, np.zeros(7), ROBOT.params, M, h, Om, Omd)
        rows = [i for i, d in enumerate({"both": (1, 1), "left": (1, 0), "right": (0, 1)}
                                       [e.mode_after]) if d]
        _, _, vt = np.linalg.svd(Om[rows, :3])
        fibre = vt[len(rows):]  # world-frame directions the new constraints allow
        p_minus = _dLdqdot(q, e.qdot_before)[:3]
        p_plus = _dLdqdot(q, e.qdot_after)[:3]
        for xi in fibre:
            assert abs(p_minus @ xi - p_plus @ xi) < 1e-9
        # and the new constraints hold just after
        assert np.abs(Om[rows] @ np.asarray(e.qdot_after)).max() < 1e-9


def test_frozen_shape_on_one_blade_is_a_chaplygin_sleigh():
    left = SinusoidalLeg(Sinusoid(0.3), Sinusoid(0.35), down=True)
    right = SinusoidalLeg(Sinusoid(-0.3), Sinusoid(0.35), down=False)
    gait = Gait("sleigh", left, right, period=1.0)
    dyn = ReducedDynamics(ROBOT, "left")
    Z = dyn.basis([0.3, 0.35, -0.3, 0.35])
    xi0 = 0.4 * Z[:, 0] + 0.8 * Z[:, 1]  # rolling plus a spin about the contact point
    res = simulate(ROBOT, gait, cycles=40, initial_velocity=xi0, rate=20)
    w = res.qdot[:, 2]
    assert abs(w[0]) > 0.5
    assert abs(w[-1]) < 1e-3 * abs(w[0])  # the spin decays
    assert np.abs(res.energy - res.energy[0]).max() < 1e-8 * res.energy[0]
    # the path of O tends to a straight line: heading and velocity direction settle
    vel = res.qdot[-40:, :2]
    dirs = np.arctan2(vel[:, 1], vel[:, 0])
    assert np.ptp(dirs) < 1e-3


class _HeldDown(StrokeLeg):
    """A stroke leg whose blade is never lifted (its RETURN drags on the ground)."""

    def switches(self, period):
        return True, ()


def test_a_schedule_that_never_lifts_a_leg_matches_the_type2_run():
    """The Type I stroke shape path with a schedule that keeps both blades down runs
    exactly as the same path given as Type II (sinusoidal) legs."""
    push = (Phase("PUSH", 0.5), Phase("RETURN", 0.5))
    d = Sinusoid(0.345, 0.075, 1.0, 1.5 * np.pi)  # = 0.345 - 0.075 cos(2 pi t)
    held = Gait("held", _HeldDown(0.4, push, 0.27, 0.42),
                _HeldDown(-0.2, push, 0.27, 0.42, offset=0.5))
    smooth = Gait("smooth", SinusoidalLeg(Sinusoid(0.4), d),
                  SinusoidalLeg(Sinusoid(-0.2), Sinusoid(0.345, 0.075, 1.0, 0.5 * np.pi)))
    assert held.schedule.always
    a = simulate(ROBOT, held, cycles=3)
    b = simulate(ROBOT, smooth, cycles=3)
    assert len(a.events) == 1
    assert np.abs(a.q - b.q).max() <= 1e-9
    assert abs(a.q[-1, 0]) > 1e-3  # it does move


def test_type1_leg_held_down_equals_a_type2_leg_with_the_same_path():
    push = (Phase("PUSH", 0.5), Phase("RETURN", 0.5))
    stroke = StrokeLeg(0.4, push, 0.27, 0.42)
    # the same d path as a smooth Type II leg: 0.345 - 0.075 cos(2 pi t)
    smooth = SinusoidalLeg(Sinusoid(0.4), Sinusoid(0.345, 0.075, 1.0, 1.5 * np.pi))
    right = SinusoidalLeg(Sinusoid(-0.4), Sinusoid(0.345, 0.075, 1.0, 1.5 * np.pi))
    assert np.allclose(Gait("a", stroke, right).shape(np.linspace(0, 1, 11)).r,
                       Gait("b", smooth, right).shape(np.linspace(0, 1, 11)).r, atol=1e-15)


@pytest.mark.parametrize("name", ["gait1", "gait2", "skate-and-stride"])
def test_a_gait_and_its_mirror_image_give_mirror_image_paths(name):
    g = get_gait(name)
    a = simulate(ROBOT, g, cycles=3)
    b = simulate(ROBOT, g.mirrored(), cycles=3)
    assert np.abs(a.q[:, 0] - b.q[:, 0]).max() < 1e-9
    assert np.abs(a.q[:, 1] + b.q[:, 1]).max() < 1e-9
    assert np.abs(a.q[:, 2] + b.q[:, 2]).max() < 1e-9


def test_duty_factors_are_computed_from_the_phases():
    assert np.allclose(get_gait("gait1").duty_factors, (0.75, 0.75), atol=1e-4)
    assert np.allclose(get_gait("gait2").duty_factors, (0.5, 0.5), atol=1e-4)


@pytest.mark.parametrize("phases, match", [
    ((Phase("PUSH", 0.5), Phase("RETURN", 0.4)), "add up to 1"),
    ((Phase("PUSH", 0.5), Phase("PUSH", 0.5)), "RETURN between"),
    ((Phase("SKATE", 0.5), Phase("RETURN", 0.5)), "kind"),
    ((Phase("COAST", 1.0),), "at least one PUSH"),
])
def test_bad_type1_legs_are_refused(phases, match):
    with pytest.raises(ParameterError, match=match):
        Gait("bad", StrokeLeg(0.4, phases), StrokeLeg(-0.4, (Phase("PUSH", 0.5),
                                                              Phase("RETURN", 0.5))))


def test_stroke_outside_the_reach_is_refused():
    with pytest.raises(ParameterError, match=r"d_end.*<= 0.6"):
        StrokeLeg(0.4, (Phase("PUSH", 0.5), Phase("RETURN", 0.5)), 0.27, 0.9).check("leg", 1.0)


def test_summary_reports_touchdown_losses_and_periodicity(runs):
    s = runs["gait2", "reduced"].summary()
    assert s["energy"]["touchdown_loss_per_cycle"] > 0
    assert "settled" in s["periodic"]
    assert len(s["events"]) == len(runs["gait2", "reduced"].events)


def test_shape_rates_just_before_a_switch_are_the_left_limit():
    g = get_gait("gait1")
    # leg 2 lands at t = 0.5 at the end of its RETURN: d2 at rest, from the left
    left = g.path.before(0.5)
    assert abs(left.rdot[3]) < 1e-12 and abs(left.r[3] - 0.27) < 1e-12
    # at t = 0.25 leg 1 goes from PUSH (d1'' < 0 at its end) to COAST (d1'' = 0)
    assert g.path.before(0.25).rddot[1] < -1.0 and g.shape(0.25).rddot[1] == 0.0
