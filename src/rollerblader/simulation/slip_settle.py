"""The slip run's choice of blade states at an event, compiled: every combination of the
free blades' states is evaluated and weighed in one call (see
:meth:`rollerblader.simulation.slipping._SlipRun.settle` for the rule)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..dynamics.slip import SLIP, STICK
from .rhs import SLIP_N_OBS, slip_at

_jit = njit(cache=True, nogil=True)


@_jit
def best_states(pb, t, y, cur_st, cur_sgn, free, allow_stick, lim, both_ok, out_st,
                out_sgn):
    """The consistent blade states at (t, y) with the most sticking blades, then the
    fewest changes (else the least inconsistent), into ``out_st``/``out_sgn``.

    The free blades each take STICK (where allowed), SLIP +1 or SLIP -1, in that order,
    the first free blade varying slowest (``itertools.product``'s order; the first of
    equal choices wins). A sticking blade is inconsistent by how far its force exceeds
    mu N_i (relative to max(1, mu N_i)), a sliding one by how far it accelerates against
    its slide; 1e-9 of either is tolerated.

    Parameters
    ----------
    pb : Problem
        A SLIP problem of the current piece (its ``st`` and ``sgn`` are not read).
    t : float
        Time [s].
    y : numpy.ndarray, shape (10,)
        The plant's state.
    cur_st : numpy.ndarray of int64, shape (2,)
        The current blade states.
    cur_sgn : numpy.ndarray, shape (2,)
        The current slip directions.
    free : numpy.ndarray of int64, shape (k,)
        The blades whose state is chosen (k = 1 or 2), in order.
    allow_stick : numpy.ndarray of bool, shape (k,)
        Whether each free blade may stick.
    lim : numpy.ndarray, shape (2,)
        mu N_i [N] of each blade (inf for the ideal blade).
    both_ok : bool
        Whether both blades may stick at once (no impulse needed at t).
    out_st : numpy.ndarray of int64, shape (2,)
        Filled with the chosen states.
    out_sgn : numpy.ndarray, shape (2,)
        Filled with the chosen directions.
    """
    nf = free.shape[0]
    n_opt = np.empty(nf, dtype=np.int64)
    total = 1
    for k in range(nf):
        n_opt[k] = 3 if allow_stick[k] else 2
        total *= n_opt[k]
    st = cur_st.copy()
    sgn = cur_sgn.copy()
    obs = np.empty(SLIP_N_OBS)
    dy = np.empty(y.shape[0])
    have = False
    b_flag, b_viol, b_stick, b_change = False, 0.0, 0, 0
    for c in range(total):
        rem = c
        for k in range(nf - 1, -1, -1):  # the last free blade varies fastest
            o = rem % n_opt[k]
            rem //= n_opt[k]
            if not allow_stick[k]:
                o += 1
            i = free[k]
            if o == 0:
                st[i], sgn[i] = STICK, 1.0
            else:
                st[i], sgn[i] = SLIP, 1.0 if o == 1 else -1.0
        slip_at(pb, st, sgn, t, y, dy, obs)
        viol = 0.0
        n_stick = 0
        n_change = 0
        for k in range(nf):
            i = free[k]
            if st[i] == STICK:
                n_stick += 1
                if not math.isinf(lim[i]):
                    viol = max(viol, (abs(obs[i]) - lim[i]) / max(1.0, lim[i]))
            else:
                viol = max(viol, -sgn[i] * obs[11 + i])
            if st[i] != cur_st[i] or (st[i] == SLIP and sgn[i] != cur_sgn[i]):
                n_change += 1
        if st[0] == STICK and st[1] == STICK and not both_ok:
            viol = math.inf  # both stuck would need an impulse at a singular instant
        flag = viol > 1e-9
        v = viol if flag else 0.0
        better = not have
        if have:  # lexicographic (flag, v, -n_stick, n_change), strictly smaller wins
            if flag != b_flag:
                better = not flag
            elif v != b_viol:
                better = v < b_viol
            elif n_stick != b_stick:
                better = n_stick > b_stick
            else:
                better = n_change < b_change
        if better:
            have = True
            b_flag, b_viol, b_stick, b_change = flag, v, n_stick, n_change
            out_st[:] = st
            out_sgn[:] = sgn
