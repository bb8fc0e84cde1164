"""Exact at every join (docs/conventions.md, Contact transitions): where the prescribed shape rate jumps while blades
land or lift, both formulations follow the one law (impulses along the constraints of the
blades down just after the instant and the shape directions, applied once per instant),
and agree with an independent computation; the energy logged at every event is the
energy of the states on either side of it.

The independent computation is written here: SciPy's DOP853 on the NumPy full formulation
of the steerable model (:mod:`rollerblader.dynamics.steered`, its own code, with the
steering held at zero and Ib = 0, where it is the fixed-blade model), cut at every contact
change and every jump of the shape rate, with that module's impulse at each cut. It shares
with the simulator only the derivation of the mass matrix and the constraints.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rollerblader import Robot
from rollerblader.dynamics import steered as D
from rollerblader.frames import world_from_body
from rollerblader.gaits import load_gait
from rollerblader.modes import mode_index
from rollerblader.simulation import simulate

ROBOT = Robot()
P6 = D.steer_params(ROBOT)


def _sequence(tmp_path, name, segments):
    text = f'name = "{name}"\n' + "".join(
        f'[[segment]]\ngait = "{g}"\ncycles = {n}\n' for g, n in segments)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return load_gait(path)


def _r6(sample):
    z = np.zeros(2)
    return (np.concatenate([sample.r, z]), np.concatenate([sample.rdot, z]),
            np.concatenate([sample.rddot, z]))


def _cuts(gait, t_end):
    """Contact changes and the instants where the shape rate jumps, in (0, t_end]."""
    cand = {e.t for e in gait.contact_events(0.0, t_end)}
    rows, _, _ = gait.path.table()
    cand |= {float(t) for t in rows[:, 0] if 0.0 < t < t_end}
    cand |= {float(t) for t in rows[:, 1] if 0.0 < t < t_end}
    out = []
    for t in sorted(cand):
        jump = np.abs(gait.path(t).rdot - gait.path.before(t).rdot).max() > 1e-12
        if jump or any(abs(e.t - t) < 1e-12 for e in gait.contact_events(0.0, t_end)):
            out.append(t)
    return out


def independent_run(gait, t_end, xi0=None):
    """Final pose and the (t, E-, E+) of every cut, by the independent computation."""
    contacts = gait.contacts(0.0)
    mode = mode_index(contacts)
    r, rd, _ = _r6(gait.path(0.0))
    if xi0 is None:  # from rest: a touchdown from a state at rest (docs/conventions.md, Contact transitions)
        gd = D.full_impulse(mode, np.concatenate([np.zeros(3), r]), np.zeros(3),
                            np.zeros(6), rd, P6)
    else:
        gd = world_from_body(0.0, np.asarray(xi0, float))
    y = np.concatenate([np.zeros(3), gd])
    t = 0.0
    jumps = []
    for tc in [*_cuts(gait, t_end), t_end]:
        if tc > t:
            def f(s, y, mode=mode, tc=tc):
                smp = gait.path(s) if s < tc else gait.path.before(tc)
                r, rd, rdd = _r6(smp)
                return D.full_rhs(mode, np.concatenate([y[:3], r]),
                                  np.concatenate([y[3:], rd]), rdd, P6)[0]
            sol = solve_ivp(f, (t, tc), y, method="DOP853", rtol=1e-12, atol=1e-13)
            y = sol.y[:, -1]
            t = tc
        if tc >= t_end:
            break
        r, rd_m, _ = _r6(gait.path.before(tc))
        _, rd_p, _ = _r6(gait.path(tc))
        q = np.concatenate([y[:3], r])
        gd_m = D.project(mode, q, np.concatenate([y[3:], rd_m]), P6)
        e_m = D.kinetic_energy(P6, r, _body(y[2], gd_m), rd_m)
        for e in gait.contact_events(tc - 1e-12, tc + 1e-12):
            c = list(contacts)
            c[e.blade] = e.kind == "touchdown"
            contacts = tuple(c)
        mode = mode_index(contacts)
        gd_p = D.full_impulse(mode, q, gd_m, rd_m, rd_p, P6)
        e_p = D.kinetic_energy(P6, r, _body(y[2], gd_p), rd_p)
        jumps.append((tc, e_m, e_p))
        y = np.concatenate([y[:3], gd_p])
    return y[:3], jumps


def _body(theta, gd):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([c * gd[0] + s * gd[1], -s * gd[0] + c * gd[1], gd[2]])


CASES = [
    # the two: a coast at speed then asymmetric (the shape rate jumps where the
    # right blade lands); asymmetric x3 then the brake
    ("coast-asymmetric", [("coast", 1), ("asymmetric", 1)], (0.3, 0.1, 0.5)),
    ("asymmetric-brake", [("asymmetric", 3), ("brake", 1)], None),
    # one blade: gait2's strokes (one blade lands as the other lifts) after a coast
    ("coast-gait2", [("coast", 1), ("gait2", 2)], (0.2, 0.0, 0.3)),
]


@pytest.mark.parametrize("name,segments,xi0", CASES, ids=[c[0] for c in CASES])
def test_both_formulations_and_an_independent_computation_agree_across_joins(
        tmp_path, name, segments, xi0):
    gait = _sequence(tmp_path, name, segments)
    runs = {f: simulate(ROBOT, gait, cycles=1, formulation=f, initial_velocity=xi0,
                        rtol=1e-12, atol=1e-13) for f in ("reduced", "full")}
    red, full = runs["reduced"], runs["full"]
    np.testing.assert_allclose(red.q[-1, :3], full.q[-1, :3], atol=1e-8, rtol=0)
    pose, jumps = independent_run(gait, gait.period, xi0)
    np.testing.assert_allclose(full.q[-1, :3], pose, atol=1e-7, rtol=0)
    # every cut of the independent computation is an instant of the run's log, with the
    # same energies on either side
    for tc, e_m, e_p in jumps:
        at = [e for e in full.event_log if abs(e.t - tc) < 1e-9 and e.kind != "start"]
        assert at, f"{name}: nothing logged at t = {tc}"
        assert at[0].energy_before == pytest.approx(e_m, rel=1e-7, abs=1e-9)
        assert at[-1].energy_after == pytest.approx(e_p, rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("name,segments,xi0", CASES[:2], ids=[c[0] for c in CASES[:2]])
def test_logged_energy_is_that_of_the_states_either_side(tmp_path, name, segments, xi0):
    """The energy before each event equals the state's energy just before it (a run that
    stops 1e-7 s short), and the logged velocities before it (with the shape rate before
    it) carry that energy."""
    gait = _sequence(tmp_path, name, segments)
    res = simulate(ROBOT, gait, cycles=1, initial_velocity=xi0)
    T = gait.period
    for e in res.event_log:
        if e.kind == "start" or e.t >= T - 1e-9:
            continue
        short = simulate(ROBOT, gait, cycles=(e.t - 1e-7) / T, initial_velocity=xi0)
        assert e.energy_before == pytest.approx(float(short.energy[-1]), rel=1e-5, abs=1e-7)
        # and the logged velocities are the energies' own
        xi_b = _body(float(short.q[-1, 2]), np.array(e.qdot_before[:3]))
        r, rd_b, _ = _r6(gait.path.before(e.t))
        np.testing.assert_allclose(e.qdot_before[3:], gait.path.before(e.t).rdot, atol=1e-12)
        assert D.kinetic_energy(P6, r, xi_b, rd_b) == pytest.approx(e.energy_before,
                                                                   rel=1e-6, abs=1e-9)
