"""The slip plant's stick/slip switching on the compiled DOP853 against an independent
event location: SciPy's ``solve_ivp(method="DOP853", events=...)`` with Python event
functions on the same right-hand side, driving the same blade-state logic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rollerblader import Robot, get_gait
from rollerblader.dynamics import slip as sp
from rollerblader.simulation import singular
from rollerblader.simulation.simulate import SolverOptions
from rollerblader.simulation.slipping import STOP_OFFSET, _SlipRun

OPTS = SolverOptions()


def _run_after_start(mu: float, gait: str, tb: float) -> _SlipRun:
    run = _SlipRun(Robot(mu=mu), get_gait(gait), OPTS, 1.0, 100.0, None)
    run.sing_all, _ = singular.scan(run.path, 0.0, run.t_end, run.P, OPTS.window)
    run.start(tb)
    return run


def _scipy_piece(run: _SlipRun, ta: float, tb: float) -> list[tuple[float, str, int]]:
    """Advance ``run`` over [ta, tb] with SciPy's event location; the blade-state
    changes (t, kind, blade) it made on the way."""
    run.piece = (ta, tb)
    run.set_singular(ta, tb)
    out, t = [], ta
    while True:
        fns, kinds = [], []
        for i in range(2):
            lim = run.limit(i)
            if run.st[i] == sp.STICK and not math.isinf(lim):
                def g(tt, y, i=i, lim=lim):
                    return abs(run.evaluate(tt, y)[1][i]) - lim
                g.direction = 1.0
                kinds.append((i, "slip"))
            elif run.st[i] == sp.SLIP:
                def g(tt, y, i=i, s=float(run.sgn[i])):
                    return s * run.evaluate(tt, y)[1][2 + i] + STOP_OFFSET
                g.direction = -1.0
                kinds.append((i, "stop"))
            else:
                continue
            g.terminal = True
            fns.append(g)
        sol = solve_ivp(lambda tt, y: run.evaluate(tt, y)[0], (t, tb), run.y,
                        method="DOP853", rtol=OPTS.rtol, atol=OPTS.atol,
                        max_step=OPTS.max_step, events=fns or None)
        assert sol.status >= 0
        run.y = sol.y[:, -1].copy()
        if sol.status == 0:
            return out
        t = float(sol.t[-1])
        run.commit_velocity(t)
        _, _, aux = run.snapshot(t)
        fired = [len(te) > 0 for te in sol.t_events]
        rising = [i for (i, kind), f in zip(kinds, fired, strict=True) if kind == "slip"
                  and (f or abs(aux[i]) - run.limit(i) >= -1e-9 * run.limit(i))]
        stopped = [i for (i, kind), f in zip(kinds, fired, strict=True)
                   if kind == "stop" and f]
        out += [(t, kind, blade) for blade, kind in run.settle(t, rising, stopped)]


@pytest.mark.parametrize("mu, gait, tb", [(0.5, "gait2", 0.5), (0.3, "gait1", 0.25),
                                          (1.0, "asymmetric", 0.5)])
def test_compiled_events_agree_with_scipys_event_location(mu, gait, tb):
    ours = _run_after_start(mu, gait, tb)
    n0 = len(ours.log)
    samples = []
    t_out = np.linspace(0.0, tb, 26)
    ours.integrate_piece(0.0, tb, t_out, lambda t, Y, O: samples.append((t, Y)))
    mine = [(e.t, e.kind, e.blade) for e in list(ours.log)[n0:]]
    ref = _run_after_start(mu, gait, tb)
    theirs = _scipy_piece(ref, 0.0, tb)
    assert len(theirs) >= 2  # the piece has stick and slip events to locate
    assert [(k, b) for _, k, b in mine] == [(k, b) for _, k, b in theirs]
    np.testing.assert_allclose([t for t, _, _ in mine], [t for t, _, _ in theirs],
                               rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.y, ref.y, rtol=0, atol=1e-9)
    # every sample delivered once, in order, up to the piece's end
    t_all = np.concatenate([t for t, _ in samples])
    np.testing.assert_array_equal(t_all, t_out)

