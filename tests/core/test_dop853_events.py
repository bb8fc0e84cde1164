"""Event location in the compiled DOP853 loop, against SciPy's ``solve_ivp(events=...)``
on textbook ODEs (the linear test system's observation is its state)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rollerblader.simulation import dop853
from rollerblader.simulation.rhs import linear_problem

# harmonic oscillator x'' = -x (period 2 pi), and a damped one with a slow mode
HARMONIC = np.array([[0.0, 1.0], [-1.0, 0.0]])
DAMPED = np.array([[0.0, 1.0, 0.0], [-25.0, -0.4, 0.0], [0.0, 0.0, -0.3]])
RTOL, ATOL = 1e-10, 1e-13
# Agreement with SciPy: the two loops take the same steps but sum the stages in another
# order, so their states part by round-off growing to ~1e-11 over these runs; the event
# times follow (the roots themselves are located to 4 eps, checked on g itself).
T_TOL, Y_TOL = 2e-11, 1e-10


def _ours(A, y0, t0, t1, events, t_out=()):
    ctl = dop853.StepControl(RTOL, ATOL, math.inf, 0.0)
    return dop853.solve(linear_problem(A, t0, t1), y0, np.array(t_out, dtype=float), ctl,
                        n_obs=len(y0), events=events)


def _scipy(A, y0, t0, t1, fns):
    for g in fns:
        g.terminal = True
    return solve_ivp(lambda t, y: A @ y, (t0, t1), y0, method="DOP853", rtol=RTOL,
                     atol=ATOL, events=fns, dense_output=True)


def _event(fn, direction):
    fn.direction = direction
    return fn


def _ref_event(ref):
    """(index, time, state) of the terminal event SciPy reports."""
    j = next(j for j, te in enumerate(ref.t_events) if len(te))
    return j, float(ref.t_events[j][0]), ref.y_events[j][0]


@pytest.mark.parametrize("direction, t_expected", [(-1.0, math.pi / 2),
                                                   (1.0, 3 * math.pi / 2),
                                                   (0.0, math.pi / 2)])
def test_zero_crossing_of_the_oscillator_in_each_direction(direction, t_expected):
    y0 = np.array([1.0, 0.0])
    sol = _ours(HARMONIC, y0, 0.0, 10.0, dop853.make_events([0], direction=[direction]))
    ref = _scipy(HARMONIC, y0, 0.0, 10.0, [_event(lambda t, y: y[0], direction)])
    assert sol.status == dop853.STATUS_EVENT and ref.status == 1
    _, t_ref, y_ref = _ref_event(ref)
    assert abs(sol.t - t_ref) < T_TOL
    assert abs(sol.t - t_expected) < 1e-9  # the closed form, to the integration's error
    assert abs(sol.y[0]) < 1e-15  # the root of g on the dense output, to round-off
    np.testing.assert_allclose(sol.y, y_ref, rtol=0, atol=Y_TOL)
    assert sol.fired.tolist() == [True]


def test_direction_filtering_skips_crossings_the_other_way():
    # x = cos t falls through 0 at pi/2 and rises at 3 pi/2; x - 0.5 falls at pi/3 and
    # rises at 5 pi/3: only rising crossings are asked for, the earliest is 3 pi/2
    y0 = np.array([1.0, 0.0])
    ev = dop853.make_events([0, 0], offset=[0.0, -0.5], direction=[1.0, 1.0])
    sol = _ours(HARMONIC, y0, 0.0, 10.0, ev)
    ref = _scipy(HARMONIC, y0, 0.0, 10.0, [_event(lambda t, y: y[0], 1.0),
                                           _event(lambda t, y: y[0] - 0.5, 1.0)])
    j, t_ref, y_ref = _ref_event(ref)
    assert j == 0 and sol.fired.tolist() == [True, False]
    assert abs(sol.t - t_ref) < T_TOL and abs(sol.t - 1.5 * math.pi) < 1e-9
    np.testing.assert_allclose(sol.y, y_ref, rtol=0, atol=Y_TOL)


def test_absolute_value_functional_with_scale_and_offset():
    # g = 2 |v| - 1 with v = -sin t: |v| reaches 1/2 rising at pi/6, falling at 5 pi/6
    y0 = np.array([1.0, 0.0])
    for direction, t_expected in ((1.0, math.pi / 6), (-1.0, 5 * math.pi / 6)):
        ev = dop853.make_events([1], scale=[2.0], offset=[-1.0], use_abs=[True],
                                direction=[direction])
        sol = _ours(HARMONIC, y0, 0.0, 10.0, ev)
        ref = _scipy(HARMONIC, y0, 0.0, 10.0,
                     [_event(lambda t, y: 2.0 * abs(y[1]) - 1.0, direction)])
        _, t_ref, y_ref = _ref_event(ref)
        assert abs(sol.t - t_ref) < T_TOL and abs(sol.t - t_expected) < 1e-9
        np.testing.assert_allclose(sol.y, y_ref, rtol=0, atol=Y_TOL)


def test_event_exactly_at_a_step_end():
    # the event's level is the state SciPy (and this loop: same steps) reaches at the end
    # of its 5th step, so g vanishes at a step end
    y0 = np.array([1.0, 0.0, 2.0])
    free = solve_ivp(lambda t, y: DAMPED @ y, (0.0, 6.0), y0, method="DOP853", rtol=RTOL,
                     atol=ATOL)
    k = 5
    level = float(free.y[0, k])
    direction = 1.0 if free.y[1, k] > 0 else -1.0
    ev = dop853.make_events([0], offset=[-level], direction=[direction])
    sol = _ours(DAMPED, y0, 0.0, 6.0, ev)
    ref = _scipy(DAMPED, y0, 0.0, 6.0, [_event(lambda t, y: y[0] - level, direction)])
    _, t_ref, y_ref = _ref_event(ref)
    assert sol.status == dop853.STATUS_EVENT
    assert abs(sol.t - free.t[k]) < T_TOL and abs(sol.t - t_ref) < T_TOL
    np.testing.assert_allclose(sol.y, y_ref, rtol=0, atol=Y_TOL)


def test_two_events_in_one_step_the_earliest_fires():
    # x = cos t passes 0.01 and -0.01 about 0.02 s apart, within one step (checked)
    y0 = np.array([1.0, 0.0])
    t1, t2 = math.acos(0.01), math.acos(-0.01)
    free = solve_ivp(lambda t, y: HARMONIC @ y, (0.0, 10.0), y0, method="DOP853",
                     rtol=RTOL, atol=ATOL)
    assert not np.any((free.t > t1) & (free.t < t2))  # no step ends between them
    # listed latest first, so that the order of the list is not what decides
    ev = dop853.make_events([0, 0], offset=[0.01, -0.01], direction=[-1.0, -1.0])
    sol = _ours(HARMONIC, y0, 0.0, 10.0, ev)
    ref = _scipy(HARMONIC, y0, 0.0, 10.0, [_event(lambda t, y: y[0] + 0.01, -1.0),
                                           _event(lambda t, y: y[0] - 0.01, -1.0)])
    j, t_ref, y_ref = _ref_event(ref)
    assert j == 1 and sol.fired.tolist() == [False, True]
    assert abs(sol.t - t_ref) < T_TOL and abs(sol.t - t1) < 1e-9
    np.testing.assert_allclose(sol.y, y_ref, rtol=0, atol=Y_TOL)


def test_simultaneous_events_are_all_reported():
    y0 = np.array([1.0, 0.0])
    ev = dop853.make_events([0, 0, 1], scale=[1.0, 3.0, 1.0], offset=[0.0, 0.0, 5.0])
    sol = _ours(HARMONIC, y0, 0.0, 10.0, ev)
    assert sol.fired.tolist() == [True, True, False]
    assert abs(sol.t - math.pi / 2) < 1e-9


def test_outputs_are_filled_up_to_the_event_and_match_scipys_dense_output():
    y0 = np.array([1.0, 0.0, 2.0])
    t_out = np.linspace(0.0, 6.0, 61)
    sol = _ours(DAMPED, y0, 0.0, 6.0, dop853.make_events([2], offset=[-1.0],
                                                         direction=[-1.0]), t_out)
    ref = _scipy(DAMPED, y0, 0.0, 6.0, [_event(lambda t, y: y[2] - 1.0, -1.0)])
    _, t_ref, _ = _ref_event(ref)
    assert abs(sol.t - t_ref) < T_TOL and abs(sol.t - math.log(2.0) / 0.3) < 1e-9
    n = int(np.sum(t_out < sol.t))
    assert sol.n_out == n
    np.testing.assert_allclose(sol.y_out[:n], ref.sol(t_out[:n]).T, rtol=0, atol=Y_TOL)
    np.testing.assert_array_equal(sol.obs_out[:n], sol.y_out[:n])  # obs = y here
    assert not np.any(sol.y_out[n:])  # nothing written past the event


def test_a_restarted_sequence_of_events_follows_scipys():
    # the damped oscillator's zero crossings, alternating falling and rising, each run
    # restarted at the previous event, as the slip plant does
    y0 = np.array([1.0, 0.0, 2.0])
    t, y, ours = 0.0, y0.copy(), []
    for k in range(6):
        d = -1.0 if k % 2 == 0 else 1.0
        sol = _ours(DAMPED, y, t, 6.0, dop853.make_events([0], direction=[d]))
        t, y = sol.t, sol.y
        ours.append(t)
    t, y, theirs = 0.0, y0.copy(), []
    for k in range(6):
        d = -1.0 if k % 2 == 0 else 1.0
        ref = _scipy(DAMPED, y, t, 6.0, [_event(lambda t, y: y[0], d)])
        _, t, y = _ref_event(ref)
        theirs.append(t)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=T_TOL)
    # zero crossings of exp(-0.2 t) cos(w t + phi) are pi / w apart
    w = math.sqrt(25.0 - 0.04)
    np.testing.assert_allclose(np.diff(ours), math.pi / w, atol=1e-9)


@pytest.mark.parametrize("events", [None, dop853.NO_EVENTS,
                                    dop853.make_events([0], offset=[10.0])])
def test_without_events_firing_the_steps_are_scipys(events):
    y0 = np.array([1.0, 0.0, 2.0])
    ref = solve_ivp(lambda t, y: DAMPED @ y, (0.0, 6.0), y0, method="DOP853", rtol=RTOL,
                    atol=ATOL)
    sol = _ours(DAMPED, y0, 0.0, 6.0, events, t_out=np.linspace(0.0, 6.0, 13))
    assert sol.status == dop853.STATUS_OK and sol.n_out == 13
    assert sol.nsteps == len(ref.t) - 1
    np.testing.assert_allclose(sol.y, ref.y[:, -1], rtol=1e-10, atol=1e-13)


def test_bad_events_are_refused_naming_the_field():
    with pytest.raises(ValueError, match="events.direction"):
        dop853.make_events([0], direction=[2.0])
    with pytest.raises(ValueError, match="events.index"):
        dop853.make_events([-1])
    with pytest.raises(ValueError, match="events.scale"):
        dop853.make_events([0, 1], scale=[1.0])
    with pytest.raises(ValueError, match="events.n_obs"):
        dop853.make_events([0, 3], n_obs=3)
    with pytest.raises(ValueError, match="events.n_obs"):  # past the observation's length
        _ours(HARMONIC, np.array([1.0, 0.0]), 0.0, 1.0, dop853.make_events([2]))
