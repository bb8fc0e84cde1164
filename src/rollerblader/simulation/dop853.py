"""Dormand and Prince's explicit Runge-Kutta method of order 8(5,3), DOP853, with its
7th-order continuous extension: the tableau, and one adaptive integration loop.

The coefficients are those of Hairer's ``dop853.f`` (Hairer, Norsett and Wanner,
*Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993, section II.10),
written out here as the nearest double-precision numbers. The step-size control (error
norm mixing the 5th- and 3rd-order estimates, safety factor 0.9, factors limited to
[0.2, 10], no growth right after a rejection) and the choice of the first step are the
standard ones, so that on the same problem this loop takes the same steps as
``scipy.integrate.solve_ivp(method="DOP853")`` (a test checks it on a textbook ODE).

The loop knows nothing of the robot: it calls :func:`rollerblader.simulation.rhs.evaluate`
with a :class:`~rollerblader.simulation.rhs.Problem`, which says what to evaluate.

Events. :func:`integrate_events` also watches terminal event functions, each a functional
of the observation vector that ``evaluate`` writes (:class:`Events`), as SciPy's
``solve_ivp(events=...)`` does: after every accepted step the functions are evaluated at
the step's end (from that step's last right-hand side evaluation, no extra one), and where
one changes sign in its allowed direction its root is located on the step's dense output
by Brent's method (``brentq``'s algorithm, to 4 eps relative in t, as SciPy). The run stops
at the earliest root, with the outputs filled up to it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .rhs import Problem, evaluate

# NumPy's error model: a division by zero gives inf or nan (as in SciPy), not an exception.
_jit = njit(cache=True, nogil=True, error_model="numpy")

# Stage coefficients a[i][j] (nonzero entries), i = stage 1..15 (0-based), j < i.
_A = {
    1: {0: 0.05260015195876773},
    2: {0: 0.0197250569845379, 1: 0.0591751709536137},
    3: {0: 0.02958758547680685, 2: 0.08876275643042054},
    4: {0: 0.2413651341592667, 2: -0.8845494793282861, 3: 0.924834003261792},
    5: {0: 0.037037037037037035, 3: 0.17082860872947386, 4: 0.12546768756682242},
    6: {0: 0.037109375, 3: 0.17025221101954405, 4: 0.06021653898045596, 5: -0.017578125},
    7: {0: 0.03709200011850479, 3: 0.17038392571223998, 4: 0.10726203044637328, 5: -0.015319437748624402, 6: 0.008273789163814023},
    8: {0: 0.6241109587160757, 3: -3.3608926294469414, 4: -0.868219346841726, 5: 27.59209969944671, 6: 20.154067550477894, 7: -43.48988418106996},
    9: {0: 0.47766253643826434, 3: -2.4881146199716677, 4: -0.590290826836843, 5: 21.230051448181193, 6: 15.279233632882423, 7: -33.28821096898486, 8: -0.020331201708508627},
    10: {0: -0.9371424300859873, 3: 5.186372428844064, 4: 1.0914373489967295, 5: -8.149787010746927, 6: -18.52006565999696, 7: 22.739487099350505, 8: 2.4936055526796523, 9: -3.0467644718982196},
    11: {0: 2.273310147516538, 3: -10.53449546673725, 4: -2.0008720582248625, 5: -17.9589318631188, 6: 27.94888452941996, 7: -2.8589982771350235, 8: -8.87285693353063, 9: 12.360567175794303, 10: 0.6433927460157636},
    12: {0: 0.054293734116568765, 5: 4.450312892752409, 6: 1.8915178993145003, 7: -5.801203960010585, 8: 0.3111643669578199, 9: -0.1521609496625161, 10: 0.20136540080403034, 11: 0.04471061572777259},
    13: {0: 0.056167502283047954, 6: 0.25350021021662483, 7: -0.2462390374708025, 8: -0.12419142326381637, 9: 0.15329179827876568, 10: 0.00820105229563469, 11: 0.007567897660545699, 12: -0.008298},
    14: {0: 0.03183464816350214, 5: 0.028300909672366776, 6: 0.053541988307438566, 7: -0.05492374857139099, 10: -0.00010834732869724932, 11: 0.0003825710908356584, 12: -0.00034046500868740456, 13: 0.1413124436746325},
    15: {0: -0.42889630158379194, 5: -4.697621415361164, 6: 7.683421196062599, 7: 4.06898981839711, 8: 0.3567271874552811, 12: -0.0013990241651590145, 13: 2.9475147891527724, 14: -9.15095847217987},
}
_C = (0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726, 0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571, 1.0, 1.0, 0.1, 0.2, 0.7777777777777778)
_B = (0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259)
_E3 = (-0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0)
_E5 = (0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864, -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0)
_D = {
    0: {0: -8.428938276109013, 5: 0.5667149535193777, 6: -3.0689499459498917, 7: 2.38466765651207, 8: 2.117034582445028, 9: -0.871391583777973, 10: 2.2404374302607883, 11: 0.6315787787694688, 12: -0.08899033645133331, 13: 18.148505520854727, 14: -9.194632392478356, 15: -4.436036387594894},
    1: {0: 10.427508642579134, 5: 242.28349177525817, 6: 165.20045171727028, 7: -374.5467547226902, 8: -22.113666853125306, 9: 7.733432668472264, 10: -30.674084731089398, 11: -9.332130526430229, 12: 15.697238121770845, 13: -31.139403219565178, 14: -9.35292435884448, 15: 35.81684148639408},
    2: {0: 19.985053242002433, 5: -387.0373087493518, 6: -189.17813819516758, 7: 527.8081592054236, 8: -11.57390253995963, 9: 6.8812326946963, 10: -1.0006050966910838, 11: 0.7777137798053443, 12: -2.778205752353508, 13: -60.19669523126412, 14: 84.32040550667716, 15: 11.99229113618279},
    3: {0: -25.69393346270375, 5: -154.18974869023643, 6: -231.5293791760455, 7: 357.6391179106141, 8: 93.40532418362432, 9: -37.45832313645163, 10: 104.0996495089623, 11: 29.8402934266605, 12: -43.53345659001114, 13: 96.32455395918828, 14: -39.17726167561544, 15: -149.72683625798564},
}


N_STAGES = 12  # stages of the 8th-order step (the 13th evaluation is f at the new point)
N_EXTRA = 3  # extra stages of the continuous extension


class Tableau(NamedTuple):
    """A Runge-Kutta tableau as arrays: ``A`` (N_STAGES, N_STAGES), weights ``B``, nodes
    ``C``, error weights ``E3``/``E5`` (N_STAGES + 1), dense-output matrix ``D``
    (4, 16), and the extra stages' ``A_extra`` (N_EXTRA, 16) and ``C_extra``.

    Attributes
    ----------
    A : numpy.ndarray, shape (N_STAGES, N_STAGES)
        Stage coefficients.
    B : numpy.ndarray, shape (N_STAGES,)
        Weights of the 8th-order solution.
    C : numpy.ndarray, shape (N_STAGES,)
        Nodes.
    E3, E5 : numpy.ndarray, shape (N_STAGES + 1,)
        Weights of the 3rd- and 5th-order error estimates.
    D : numpy.ndarray, shape (4, 16)
        Dense-output coefficients.
    A_extra : numpy.ndarray, shape (N_EXTRA, 16)
        Coefficients of the extra stages of the dense output.
    C_extra : numpy.ndarray, shape (N_EXTRA,)
        Their nodes.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    E3: np.ndarray
    E5: np.ndarray
    D: np.ndarray
    A_extra: np.ndarray
    C_extra: np.ndarray


def _tableau() -> Tableau:
    a = np.zeros((16, 16))
    for i, row in _A.items():
        for j, v in row.items():
            a[i, j] = v
    d = np.zeros((4, 16))
    for i, row in _D.items():
        for j, v in row.items():
            d[i, j] = v
    c = np.array(_C)
    return Tableau(np.ascontiguousarray(a[:N_STAGES, :N_STAGES]), np.array(_B),
                   np.ascontiguousarray(c[:N_STAGES]), np.array(_E3), np.array(_E5), d,
                   np.ascontiguousarray(a[N_STAGES + 1:]),
                   np.ascontiguousarray(c[N_STAGES + 1:]))


DOP853 = _tableau()


class StepControl(NamedTuple):
    """Step-size control.

    Attributes
    ----------
    rtol, atol : float
        Relative and absolute tolerance: a component's local error is held below
        ``atol + rtol * max(|y|, |y_new|)``.
    max_step : float
        Largest step [s].
    first_step : float
        First step to try [s] (0: choose it as Hairer's code does).
    """

    rtol: float
    atol: float
    max_step: float
    first_step: float


# What the loop counts, by index into its ``stats`` array.
NFEV, NSTEPS, NREJECTED, T_STOP, LAST_STEP = range(5)
N_STATS = 5
STATUS_OK, STATUS_SMALL_STEP, STATUS_NOT_FINITE, STATUS_EVENT = 0, 1, 2, 3
STATUS_MESSAGES = {STATUS_OK: "ok",
                   STATUS_SMALL_STEP: "the step size fell below the resolution of t",
                   STATUS_NOT_FINITE: "the right-hand side is not finite there",
                   STATUS_EVENT: "a terminal event occurred"}
# Brent's tolerances on an event's time, relative and absolute [s] (SciPy's: 4 eps).
EVENT_RTOL = EVENT_XTOL = 4.0 * np.finfo(float).eps
# Most iterations of Brent's method per event (SciPy's default).
EVENT_MAXITER = 100


class Events(NamedTuple):
    """Terminal event functions as functionals of the observation vector ``obs`` that
    :func:`~rollerblader.simulation.rhs.evaluate` writes:
    ``g_j(t, y) = scale[j] * (|obs[index[j]]| if use_abs[j] else obs[index[j]]) +
    offset[j]``. An event fires where ``g_j`` crosses zero in its direction.

    Attributes
    ----------
    index : numpy.ndarray of int64, shape (k,)
        Which observation each function reads.
    scale, offset : numpy.ndarray, shape (k,)
        Its scale and offset (in the observation's units).
    use_abs : numpy.ndarray of bool, shape (k,)
        Whether it reads the observation's absolute value.
    direction : numpy.ndarray, shape (k,)
        +1: only rising crossings (g from <= 0 to >= 0) fire, -1: only falling ones,
        0: both.
    n_obs : int
        Length of the observation the functions read: ``evaluate`` is asked for this
        leading part of the output observation at every step's end (a problem may
        observe less there than at an output time).
    """

    index: np.ndarray
    scale: np.ndarray
    offset: np.ndarray
    use_abs: np.ndarray
    direction: np.ndarray
    n_obs: int


def make_events(index=(), scale=None, offset=None, use_abs=None, direction=None,
                n_obs: int | None = None) -> Events:
    """An :class:`Events` from sequences, checked (defaults: scale 1, offset 0, no abs,
    both directions, the observation read up to the largest index).

    Parameters
    ----------
    index : sequence of int
        Observation index of each function (>= 0).
    scale, offset : sequence of float, optional
        Scales and offsets (finite).
    use_abs : sequence of bool, optional
        Whether each function reads an absolute value.
    direction : sequence of float, optional
        -1, 0 or +1 per function.
    n_obs : int, optional
        Length of the observation the functions read (> every index).
    """
    idx = np.ascontiguousarray(index, dtype=np.int64).reshape(-1)
    k = idx.shape[0]

    def vec(v, default, name):
        a = np.full(k, default, dtype=float) if v is None else \
            np.ascontiguousarray(v, dtype=float).reshape(-1)
        if a.shape[0] != k:
            raise ValueError(f"events.{name}: {a.shape[0]} entries for {k} functions "
                             f"(allowed: one per function)")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"events.{name}: {a.tolist()} (allowed: finite numbers)")
        return a
    if np.any(idx < 0):
        raise ValueError(f"events.index: {idx.tolist()} (allowed: integers >= 0)")
    d = vec(direction, 0.0, "direction")
    if not np.all(np.isin(d, (-1.0, 0.0, 1.0))):
        raise ValueError(f"events.direction: {d.tolist()} (allowed: -1, 0 or +1)")
    ab = np.zeros(k, dtype=np.bool_) if use_abs is None else \
        np.ascontiguousarray(use_abs, dtype=np.bool_).reshape(-1)
    if ab.shape[0] != k:
        raise ValueError(f"events.use_abs: {ab.shape[0]} entries for {k} functions "
                         f"(allowed: one per function)")
    need = int(idx.max()) + 1 if k else 0
    n = need if n_obs is None else n_obs
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < need:
        raise ValueError(f"events.n_obs: {n!r} (allowed: an integer >= {need}, past every "
                         f"index)")
    return Events(idx, vec(scale, 1.0, "scale"), vec(offset, 0.0, "offset"), ab, d, int(n))


NO_EVENTS = make_events()


@_jit
def _rms(v):
    s = 0.0
    for x in v:
        s += x * x
    return math.sqrt(s / v.shape[0])


@_jit
def _initial_step(pb, t, y, f, ctl, stats):
    """First step size (Hairer, Norsett and Wanner, II.4)."""
    n = y.shape[0]
    no_obs = np.empty(0)
    scale = ctl.atol + np.abs(y) * ctl.rtol
    d0 = _rms(y / scale)
    d1 = _rms(f / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, pb.tb - pb.ta)
    y1 = y + h0 * f
    f1 = np.empty(n)
    evaluate(pb, t + h0, y1, f1, no_obs)
    stats[NFEV] += 1
    d2 = _rms((f1 - f) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h = min(100 * h0, h1, ctl.max_step, pb.tb - pb.ta)
    if not math.isfinite(h) or h <= 0.0:
        h = min(1e-4, pb.tb - pb.ta)
    return h


@_jit
def _dense_coefficients(pb, t, y, y_new, f_new, hh, K, tab, ys, F, stats):
    """The extra stages and the coefficients F (7, n) of the continuous extension."""
    n = y.shape[0]
    no_obs = np.empty(0)
    for s in range(N_EXTRA):
        st = N_STAGES + 1 + s
        for i in range(n):
            acc = 0.0
            for j in range(st):
                acc += tab.A_extra[s, j] * K[j, i]
            ys[i] = y[i] + hh * acc
        evaluate(pb, t + tab.C_extra[s] * hh, ys, K[st], no_obs)
        stats[NFEV] += 1
    for i in range(n):
        dlt = y_new[i] - y[i]
        F[0, i] = dlt
        F[1, i] = hh * K[0, i] - dlt
        F[2, i] = 2.0 * dlt - hh * (f_new[i] + K[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(16):
                acc += tab.D[r, j] * K[j, i]
            F[3 + r, i] = hh * acc


@_jit
def _dense_at(t, t0, hh, y, F, out):
    """The continuous extension of the step from (t0, y) of size hh, at t (as SciPy's)."""
    x = (t - t0) / hh
    for i in range(y.shape[0]):
        acc = 0.0
        for r in range(7):
            acc += F[6 - r, i]
            acc *= x if r % 2 == 0 else (1.0 - x)
        out[i] = y[i] + acc


@_jit
def _event_value(ev, j, obs):
    v = obs[ev.index[j]]
    if ev.use_abs[j]:
        v = abs(v)
    return ev.scale[j] * v + ev.offset[j]


@_jit
def _g_dense(pb, ev, j, t, t0, hh, y, F, yi, dy, obs, stats):
    """Event function j on the dense output of the step at time t."""
    _dense_at(t, t0, hh, y, F, yi)
    evaluate(pb, t, yi, dy, obs)
    stats[NFEV] += 1
    return _event_value(ev, j, obs)


@_jit
def _event_root(pb, ev, j, t0, t1, g0, g1, hh, y, F, yi, dy, obs, stats):
    """Root of event j in [t0, t1] on the step's dense output, by Brent's method
    (bisection safeguarding inverse quadratic interpolation, as ``scipy.optimize.brentq``),
    from its values g0, g1 at the step's ends (the dense output passes through both
    ends: at t0 exactly, at t1 to round-off)."""
    xpre, xcur = t0, t1
    fpre, fcur = g0, g1
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if (fpre < 0.0) == (fcur < 0.0):  # not reached: the caller saw a sign change
        return t1
    xblk = fblk = spre = scur = 0.0
    for _ in range(EVENT_MAXITER):
        if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = 0.5 * (EVENT_XTOL + EVENT_RTOL * abs(xcur))
        sbis = 0.5 * (xblk - xcur)
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        bisect = True
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # secant
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # inverse quadratic
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry
                bisect = False
        if bisect:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        fcur = _g_dense(pb, ev, j, xcur, t0, hh, y, F, yi, dy, obs, stats)
    return xcur


@_jit
def _run(pb, y0, t_out, ctl, tab, ev, out_y, out_obs, stats, fired):
    """The loop behind :func:`integrate` and :func:`integrate_events`: returns
    ``(status, t, y, n_out)``, n_out the number of output rows filled."""
    ta, tb = pb.ta, pb.tb
    n = y0.shape[0]
    nev = ev.index.shape[0]
    K = np.empty((16, n))
    y = y0.copy()
    t = ta
    f = np.empty(n)
    obs = np.empty(out_obs.shape[1])
    no_obs = np.empty(0)
    # the observation at each step's end, for the event functions (none without events)
    obs_end = np.empty(ev.n_obs) if nev > 0 else no_obs
    g_old = np.empty(nev)
    g_new = np.empty(nev)
    roots = np.empty(nev)
    evaluate(pb, t, y, f, obs)
    stats[NFEV] += 1
    for j in range(nev):
        g_old[j] = _event_value(ev, j, obs)
        fired[j] = False
    iout = 0
    nout = t_out.shape[0]
    while iout < nout and t_out[iout] <= ta:
        out_y[iout] = y
        out_obs[iout] = obs
        iout += 1
    for i in range(n):
        if not math.isfinite(f[i]):
            stats[T_STOP] = t
            return STATUS_NOT_FINITE, t, y, iout
    if tb <= ta:
        return STATUS_OK, t, y, iout
    if ctl.first_step > 0.0:
        h = min(ctl.first_step, ctl.max_step, tb - ta)
    else:
        h = _initial_step(pb, t, y, f, ctl, stats)
    ys = np.empty(n)
    y_new = np.empty(n)
    f_new = np.empty(n)
    F = np.empty((7, n))
    yi = np.empty(n)
    dg = np.empty(n)
    obs_g = np.empty(ev.n_obs)
    A, B, C, E3, E5 = tab.A, tab.B, tab.C, tab.E3, tab.E5
    while t < tb:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        rejected = False
        while True:
            if h < min_step:
                stats[T_STOP] = t
                return STATUS_SMALL_STEP, t, y, iout
            t_new = t + h
            if t_new >= tb or tb - t_new < min_step:
                t_new = tb
            hh = t_new - t
            K[0] = f
            for s in range(1, N_STAGES):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, i]
                    ys[i] = y[i] + hh * acc
                evaluate(pb, t + C[s] * hh, ys, K[s], no_obs)
            for i in range(n):
                acc = 0.0
                for j in range(N_STAGES):
                    acc += B[j] * K[j, i]
                y_new[i] = y[i] + hh * acc
            evaluate(pb, t_new, y_new, f_new, obs_end)
            K[N_STAGES] = f_new
            stats[NFEV] += N_STAGES
            e5 = 0.0
            e3 = 0.0
            finite = True
            for i in range(n):
                sc = ctl.atol + max(abs(y[i]), abs(y_new[i])) * ctl.rtol
                a5 = 0.0
                a3 = 0.0
                for j in range(N_STAGES + 1):
                    a5 += E5[j] * K[j, i]
                    a3 += E3[j] * K[j, i]
                a5 /= sc
                a3 /= sc
                e5 += a5 * a5
                e3 += a3 * a3
                if not math.isfinite(y_new[i]):
                    finite = False
            if not finite:
                err = np.inf
            elif e5 == 0.0 and e3 == 0.0:
                err = 0.0
            else:
                err = abs(hh) * e5 / math.sqrt((e5 + 0.01 * e3) * n)
            if err < 1.0:
                factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
                if rejected:
                    factor = min(1.0, factor)
                h = min(hh * factor, ctl.max_step)
                break
            if not math.isfinite(err):
                factor = 0.2
            else:
                factor = max(0.2, 0.9 * err ** (-1.0 / 8.0))
            h = hh * factor
            rejected = True
            stats[NREJECTED] += 1
        stats[NSTEPS] += 1
        have_dense = False
        # events: sign changes over the step, in each function's direction (SciPy's rule)
        t_ev = math.inf
        for j in range(nev):
            g_new[j] = _event_value(ev, j, obs_end)
            up = g_old[j] <= 0.0 and g_new[j] >= 0.0
            down = g_old[j] >= 0.0 and g_new[j] <= 0.0
            d = ev.direction[j]
            roots[j] = math.inf
            if (up and d > 0.0) or (down and d < 0.0) or ((up or down) and d == 0.0):
                if not have_dense:
                    _dense_coefficients(pb, t, y, y_new, f_new, hh, K, tab, ys, F, stats)
                    have_dense = True
                roots[j] = _event_root(pb, ev, j, t, t_new, g_old[j], g_new[j], hh, y, F,
                                       yi, dg, obs_g, stats)
                t_ev = min(t_ev, roots[j])
            g_old[j] = g_new[j]
        t_fill = t_new if t_ev == math.inf else t_ev
        if iout < nout and t_out[iout] <= t_fill:
            if not have_dense:
                _dense_coefficients(pb, t, y, y_new, f_new, hh, K, tab, ys, F, stats)
                have_dense = True
            while iout < nout and (t_out[iout] < t_fill or
                                   (t_out[iout] == t_fill and t_ev == math.inf)):
                if t_out[iout] == t_new:
                    yi[:] = y_new
                else:
                    _dense_at(t_out[iout], t, hh, y, F, yi)
                out_y[iout] = yi
                evaluate(pb, t_out[iout], yi, ys, obs)
                out_obs[iout] = obs
                iout += 1
        if t_ev < math.inf:
            tol = 2.0 * (EVENT_XTOL + EVENT_RTOL * abs(t_ev))
            for j in range(nev):
                fired[j] = roots[j] - t_ev <= tol
            _dense_at(t_ev, t, hh, y, F, yi)
            stats[LAST_STEP] = hh
            return STATUS_EVENT, t_ev, yi.copy(), iout
        t = t_new
        y[:] = y_new
        f[:] = f_new
        if t_new < tb:
            stats[LAST_STEP] = hh
    return STATUS_OK, t, y, iout


@_jit
def integrate(pb, y0, t_out, ctl, tab, out_y, out_obs, stats):
    """Integrate dy/dt = f(t, y) (as ``evaluate(pb, ...)`` defines it) from ``pb.ta`` to
    ``pb.tb``, writing the state and the observation at each time of ``t_out`` (sorted,
    within [ta, tb]) into the rows of ``out_y`` and ``out_obs``.

    Returns ``(status, t, y)``: the status code, and the time and state reached.
    ``stats`` (N_STATS,) accumulates NFEV, NSTEPS and NREJECTED, and receives T_STOP (the
    time where a failure happened) and LAST_STEP (the last full step, which the next piece
    may start with).

    Parameters
    ----------
    pb : Problem
        The piece to integrate (see :class:`~rollerblader.simulation.rhs.Problem`).
    y0 : numpy.ndarray, shape (n,)
        State at ``pb.ta``.
    t_out : numpy.ndarray, shape (m,)
        Output times [s], sorted, within [ta, tb].
    ctl : StepControl
        Tolerances and step limits.
    tab : Tableau
        The Runge-Kutta tableau (DOP853).
    out_y : numpy.ndarray, shape (m, n)
        Filled with the states at ``t_out``.
    out_obs : numpy.ndarray, shape (m, n_obs)
        Filled with the observations at ``t_out``.
    stats : numpy.ndarray, shape (N_STATS,)
        Counters, accumulated (see above).
    """
    ev = Events(np.empty(0, dtype=np.int64), np.empty(0), np.empty(0),
                np.empty(0, dtype=np.bool_), np.empty(0), 0)
    status, t, y, _ = _run(pb, y0, t_out, ctl, tab, ev, out_y, out_obs, stats,
                           np.empty(0, dtype=np.bool_))
    return status, t, y


@_jit
def integrate_events(pb, y0, t_out, ctl, tab, ev, out_y, out_obs, stats, fired):
    """:func:`integrate` with the terminal events ``ev``: the run stops at the earliest
    root of an event function that changes sign in its direction over an accepted step.

    Returns ``(status, t, y, n_out)``: STATUS_EVENT with the event's time and the state
    there (from the step's dense output) when an event fired, else as :func:`integrate`;
    n_out is the number of output rows filled (the times of ``t_out`` before the event,
    all of them when none fired). ``fired`` (k,) says which events fired: the earliest,
    and any other whose root is within Brent's tolerance of it.

    Parameters
    ----------
    pb : Problem
        The piece to integrate.
    y0 : numpy.ndarray, shape (n,)
        State at ``pb.ta``.
    t_out : numpy.ndarray, shape (m,)
        Output times [s], sorted, within [ta, tb].
    ctl : StepControl
        Tolerances and step limits.
    tab : Tableau
        The Runge-Kutta tableau (DOP853).
    ev : Events
        The event functions (``ev.n_obs`` at most the output observation's length).
    out_y : numpy.ndarray, shape (m, n)
        Filled with the states at ``t_out``.
    out_obs : numpy.ndarray, shape (m, n_obs)
        Filled with the observations at ``t_out``; the event functions read its first
        ``ev.n_obs`` entries.
    stats : numpy.ndarray, shape (N_STATS,)
        Counters, accumulated.
    fired : numpy.ndarray of bool, shape (k,)
        Filled with which events fired.
    """
    return _run(pb, y0, t_out, ctl, tab, ev, out_y, out_obs, stats, fired)


class Solution(NamedTuple):
    """What :func:`solve` returns: status code and message, the time and state reached,
    the states (and observations) at the requested times, and the counters.

    Attributes
    ----------
    status : int
        Status code (0 success; see the module's codes).
    message : str
        What the status means.
    t : float
        Time reached [s].
    y : numpy.ndarray
        State reached.
    y_out : numpy.ndarray, shape (len(t_out), n)
        States at the requested times.
    obs_out : numpy.ndarray, shape (len(t_out), n_obs)
        Observations at the requested times.
    nfev, nsteps, nrejected : int
        Right-hand side evaluations, steps taken, steps rejected.
    last_step : float
        The last full step [s], which the next piece may start with.
    fired : numpy.ndarray of bool, shape (k,)
        Which events fired (status STATUS_EVENT; see :func:`integrate_events`).
    n_out : int
        How many rows of ``y_out`` and ``obs_out`` were filled (all of them unless an
        event or a failure stopped the run early).
    """

    status: int
    message: str
    t: float
    y: np.ndarray
    y_out: np.ndarray
    obs_out: np.ndarray
    nfev: int
    nsteps: int
    nrejected: int
    last_step: float
    fired: np.ndarray = np.zeros(0, dtype=bool)
    n_out: int = 0


def solve(pb: Problem, y0, t_out, control: StepControl, n_obs: int = 0,
          events: Events | None = None) -> Solution:
    """Run :func:`integrate_events` (:func:`integrate` when there are no events) from
    Python: allocate the outputs, name the counters.

    Parameters
    ----------
    pb : Problem
        What to integrate, over ``[pb.ta, pb.tb]`` [s].
    y0 : array_like (n,)
        State at ``pb.ta``.
    t_out : array_like (m,)
        Sorted output times within [ta, tb] [s].
    control : StepControl
        Tolerances and step limits.
    n_obs : int
        Length of the observation the problem writes per output time (0 for none); the
        event functions read its leading ``events.n_obs`` entries.
    events : Events, optional
        Terminal events (see :class:`Events`); None or empty: none.
    """
    y0 = np.ascontiguousarray(y0, dtype=np.float64)
    t_out = np.ascontiguousarray(t_out, dtype=np.float64)
    out_y = np.zeros((len(t_out), len(y0)))
    out_obs = np.zeros((len(t_out), n_obs))
    stats = np.zeros(N_STATS)
    events = NO_EVENTS if events is None else events
    if events.n_obs > n_obs:
        raise ValueError(f"events.n_obs: {events.n_obs} (allowed: at most n_obs = {n_obs}, "
                         f"the observation's length; indices {events.index.tolist()})")
    fired = np.zeros(len(events.index), dtype=np.bool_)
    status, t, y, n_out = integrate_events(pb, y0, t_out, control, DOP853, events, out_y,
                                           out_obs, stats, fired)
    return Solution(int(status), STATUS_MESSAGES.get(int(status), f"status {status}"), float(t),
                    y, out_y, out_obs, int(stats[NFEV]), int(stats[NSTEPS]),
                    int(stats[NREJECTED]), float(stats[LAST_STEP]), fired, int(n_out))
