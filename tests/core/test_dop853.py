"""The integration loop, on textbook problems, against SciPy's DOP853 and closed forms."""


import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from rollerblader.simulation import dop853
from rollerblader.simulation.rhs import linear_problem

# A damped oscillator and a slow mode: y' = A y, y(t) = expm(A t) y0.
A = np.array([[0.0, 1.0, 0.0], [-25.0, -0.4, 0.0], [0.0, 0.0, -0.3]])
Y0 = np.array([1.0, 0.0, 2.0])


def _ours(rtol, atol, t_out=(), t_end=6.0):
    ctl = dop853.StepControl(rtol, atol, math.inf, 0.0)
    return dop853.solve(linear_problem(A, 0.0, t_end), Y0, np.array(t_out, dtype=float), ctl)


@pytest.mark.parametrize("rtol", [1e-4, 1e-7, 1e-10])
def test_same_steps_and_end_state_as_scipy_dop853(rtol):
    atol = rtol * 1e-3
    ref = solve_ivp(lambda t, y: A @ y, (0.0, 6.0), Y0, method="DOP853", rtol=rtol,
                    atol=atol)
    sol = _ours(rtol, atol)
    assert sol.status == dop853.STATUS_OK
    assert sol.nfev == ref.nfev
    assert sol.nsteps == len(ref.t) - 1
    np.testing.assert_allclose(sol.y, ref.y[:, -1], rtol=1e-10, atol=1e-13)


def test_end_state_converges_to_the_exact_solution():
    exact = expm(A * 6.0) @ Y0
    errs = [float(np.abs(_ours(tol, tol * 1e-3).y - exact).max()) for tol in (1e-5, 1e-8,
                                                                             1e-11)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-9


def test_dense_output_matches_scipy_and_closed_form():
    t_out = np.linspace(0.0, 6.0, 37)
    sol = _ours(1e-9, 1e-12, t_out)
    ref = solve_ivp(lambda t, y: A @ y, (0.0, 6.0), Y0, method="DOP853", rtol=1e-9,
                    atol=1e-12, dense_output=True)
    np.testing.assert_allclose(sol.y_out, ref.sol(t_out).T, rtol=1e-10, atol=1e-12)
    exact = np.array([expm(A * t) @ Y0 for t in t_out])
    np.testing.assert_allclose(sol.y_out, exact, atol=1e-7)


def test_tableau_order_conditions():
    tab = dop853.DOP853
    b, c, a = tab.B, tab.C, tab.A
    # row sums of A are the nodes
    np.testing.assert_allclose(a.sum(axis=1), c, atol=1e-14)
    # quadrature conditions up to order 8: sum b c^(k-1) = 1/k
    for k in range(1, 9):
        assert abs(float(b @ c ** (k - 1)) - 1.0 / k) < 1e-14
    # two conditions with the stage matrix: sum b A c = 1/6, sum b A c^2 = 1/12
    assert abs(float(b @ a @ c) - 1 / 6) < 1e-14
    assert abs(float(b @ a @ c**2) - 1 / 12) < 1e-14
    # the error estimators vanish on a constant right-hand side (weights sum to zero)
    assert abs(tab.E5.sum()) < 1e-14 and abs(tab.E3.sum()) < 1e-14


def test_tableau_is_hairers_as_scipy_prints_it():
    from scipy.integrate._ivp import dop853_coefficients as ref

    tab = dop853.DOP853
    np.testing.assert_array_equal(tab.A, ref.A[:12, :12])
    np.testing.assert_array_equal(tab.B, ref.B)
    np.testing.assert_array_equal(tab.C, ref.C[:12])
    np.testing.assert_array_equal(tab.E3, ref.E3)
    np.testing.assert_array_equal(tab.E5, ref.E5)
    np.testing.assert_array_equal(tab.D, ref.D)
    np.testing.assert_array_equal(tab.A_extra, ref.A[13:])
    np.testing.assert_array_equal(tab.C_extra, ref.C[13:])


def test_a_step_that_cannot_shrink_further_is_reported():
    # y' = 1e30 y blows up immediately: the loop stops with a status, not a hang
    ctl = dop853.StepControl(1e-10, 1e-12, math.inf, 0.0)
    sol = dop853.solve(linear_problem(np.array([[1e300]]), 0.0, 1.0), np.array([1.0]),
                       np.empty(0), ctl)
    assert sol.status != dop853.STATUS_OK
    assert sol.message != "ok"

