"""Fitting the blades' friction ``mu`` and rolling resistance ``rolling``.

1. End to end through the command line, as the issue names it: a run of ``gait2`` on
   blades that slip (mu = 0.3, rolling = 0.01) through servos with a lag and a weak left
   leg is simulated, rendered as H.264 video, tracked, and fitted with
   ``--params mu,rolling,lag,leg_gain``: every value within 3 standard uncertainties of
   the truth (with the floors of test_fit_end_to_end.py for the tracker's correlated
   errors).
2. Blades that never slip (mu = inf): the data cannot determine mu, only bound it from
   below. The fit says so, and the friction the fitted run needs is checked against the
   slip plant itself: with a little more no holding blade slides, with a little less one
   does (gait2's landing blades slide briefly at any finite mu: those slides are not
   what the bound is about).

The truth is what the runs were simulated with; nothing here is a value the fit produced.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from fitting_data import noisy_experiment

from rollerblader import Robot, get_gait
from rollerblader.cli.main import main
from rollerblader.fitting import fit
from rollerblader.simulation import simulate

GAIT = "gait2"               # a Type II gait that slips at mu = 0.3 (docs/slip.md)
TRUTH = {"mu": 0.3, "rolling": 0.01, "lag": 0.05, "leg_gain.left": 0.9,
         "leg_gain.right": 1.0, "time_offset": -0.5}
# floors under 3 sigma for H.264's frame-to-frame correlated tracking errors (as in
# test_fit_end_to_end.py), and 1 % of mu and a tenth of the rolling resistance
FLOOR = {"mu": 0.003, "rolling": 0.001, "lag": 0.001, "leg_gain.left": 0.002,
         "leg_gain.right": 0.002, "time_offset": 0.001}


@pytest.fixture(scope="module")
def slipping_run(tmp_path_factory):
    pytest.importorskip("cv2")
    tmp = tmp_path_factory.mktemp("fit-mu")
    truth = tmp / "truth.toml"
    truth.write_text(f"[robot]\nmu = {TRUTH['mu']}\nrolling = {TRUTH['rolling']}\n"
                     f"[servos]\ntau = {TRUTH['lag']}\n"
                     f"gain = {{ left = {TRUTH['leg_gain.left']}, "
                     f"right = {TRUTH['leg_gain.right']} }}\n")
    sim = tmp / "sim.csv"
    assert main(["simulate", GAIT, "--robot", str(truth), "--servo-model", str(truth),
                 "--cycles", "3", "--out", str(sim), "--quiet"]) == 0
    video = tmp / "run.mp4"
    assert main(["render", str(sim), "--out", str(video), "--pre-roll",
                 str(-TRUTH["time_offset"]), "--place", "0.3,-0.2,40", "--tilt", "10",
                 "--noise", "4", "--blur", "0.7", "--no-progress"]) == 0
    run = tmp / "run.csv"
    assert main(["track", str(video), "--calibration", str(tmp / "run.calibration.json"),
                 "--out", str(run), "--no-progress"]) == 0
    out = tmp / "fit.json"
    assert main(["fit", str(run), "--gait", GAIT, "--params", "mu,rolling,lag,leg_gain",
                 "--json", str(out), "--out", str(tmp / "fitted.toml"),
                 "--no-progress"]) == 0
    return json.loads(out.read_text())


def test_a_slipping_run_rendered_and_tracked_gives_back_mu_rolling_lag_and_gains(
        slipping_run):
    par = slipping_run["parameters"]
    for name, value in TRUTH.items():
        p = par[name]
        assert p["determined"] and p["uncertainty"] is not None, name
        assert abs(p["value"] - value) <= max(3 * p["uncertainty"], FLOOR[name]), \
            (name, p, value)
    assert par["mu"]["uncertainty"] < 0.01       # mu to a few per cent
    assert slipping_run["undetermined"] == [] and slipping_run["lower_bounds"] == {}
    assert slipping_run["mu_needed"] is None          # the fitted run slips
    assert slipping_run["rms_position_before_m"] > 0.03
    assert slipping_run["rms_position_after_m"] < 0.002
    # the optimiser's re-splined servo response is well below the tracking error
    assert slipping_run["representation_gap_m"] < 0.1 * slipping_run["residual_sigma_m"]


@pytest.fixture(scope="module")
def no_slip():
    """gait2 on blades that never slip (mu = inf) with rolling resistance 0.01, ideal
    servos, tracked with white noise."""
    res = simulate(Robot(rolling=0.01), get_gait(GAIT), cycles=3, rate=100)
    return fit(noisy_experiment(res.trajectory, seed=3), GAIT, params="mu,rolling")


def test_without_slip_mu_is_undetermined_and_only_bounded_from_below(no_slip):
    r = no_slip
    k = r.names.index("mu")
    assert not r.determined[k] and r.uncertainty[k] is None
    assert any(text.startswith("mu") for text in r.undetermined)
    assert r.determined[r.names.index("rolling")]
    assert abs(r.value("rolling") - 0.01) <= 3 * r.uncertainty[r.names.index("rolling")]
    bound, need = r.lower_bounds["mu"], r.mu_needed
    assert 0 < bound <= need <= r.value("mu")
    text = r.report()
    assert "undetermined by the data" in text and f"mu >= {bound:.3g}" in text
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["lower_bounds"] == {"mu": bound} and d["mu_needed"] == need


def test_the_friction_the_fitted_run_needs_is_where_holding_blades_start_to_slip(
        no_slip):
    # checked on the slip plant itself, with the fitted robot: 3 % above the need no
    # holding blade slides, 3 % below one does
    r = no_slip

    def holding_slips(mu):
        res = simulate(replace(r.robot, mu=mu), get_gait(GAIT), cycles=3, rate=100)
        landings = {(e.t, e.blade) for e in res.event_log if e.kind == "touchdown"}
        assert landings                          # gait2 lands a blade every half cycle
        return [e.t for e in res.event_log
                if e.kind == "slip" and (e.t, e.blade) not in landings]

    assert holding_slips(1.03 * r.mu_needed) == []
    assert holding_slips(0.97 * r.mu_needed) != []


def _gentle():
    """``asymmetric`` slowed to a 2.5 s period: no touchdowns, and on ideal blades it
    needs a friction coefficient of only about 0.71, so at the registry's start of
    mu = 1 no blade slides and the path does not depend on mu at all."""
    from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg

    T = 2.5
    return Gait("gentle",
                SinusoidalLeg(Sinusoid(0.35, 0.25, T), Sinusoid(0.345, 0.075, T, 1.5 * np.pi)),
                SinusoidalLeg(Sinusoid(-0.35, 0.15, T, np.pi / 3),
                              Sinusoid(0.345, 0.05, T, np.pi)), T, "slow asymmetric")


@pytest.fixture(scope="module")
def gentle_run():
    gait = _gentle()
    res = simulate(Robot(mu=0.5, rolling=0.01), gait, cycles=2, rate=100)
    assert res.event_log.count("slip") > 0 and not gait.contact_events(0.0, 5.0)
    return gait, noisy_experiment(res.trajectory, seed=8)


@pytest.mark.parametrize("start", [None, {"mu": 1.0}])
def test_mu_is_found_from_a_start_where_no_blade_slides(gentle_run, start):
    # None: mu starts at 0.9 of the friction the start plant needs (inside the slipping
    # range); mu = 1: the optimiser sees no gradient in mu and stops, the fit notices
    # that no blade slides, tries mu below the need and starts again where the data fit
    gait, exp = gentle_run
    r = fit(exp, gait, params="mu,rolling", start=start)
    k = r.names.index("mu")
    if start is None:  # (0.9 of about 0.65: the start slides, no impulse across a blade)
        assert 0.55 < r.start[k] < 0.71
    assert r.determined[k] and abs(r.value("mu") - 0.5) <= 3 * r.uncertainty[k]
    assert abs(r.value("rolling") - 0.01) <= 3 * r.uncertainty[r.names.index("rolling")]
    assert r.lower_bounds == {} and r.mu_needed is None
    assert r.rms_after[0] < 0.001


def test_the_resplined_servo_response_stays_within_its_tolerance():
    # checked at 4096 points per cycle, not at the 8 per original piece the choice uses
    from rollerblader.fitting.fit import COARSE_TOL, _coarse
    from rollerblader.hardware.servo_model import ServoDynamics, follow

    for name in ("gait2", "asymmetric", "gait1"):
        fine = follow(get_gait(name), ServoDynamics(tau=0.05, gain=(0.9, 1.0)), tol=1e-7,
                      max_knots=1024).gait
        coarse, err = _coarse(fine)
        t = np.linspace(0.0, 2 * fine.period, 8193)
        gap = np.abs(coarse.path(t).r - fine.path(t).r).max()
        assert gap <= 1.01 * COARSE_TOL and err <= COARSE_TOL, name
        pieces = [len(s) for s in coarse.path.segments]
        assert max(pieces) <= 128 < min(len(s) for s in fine.path.segments), name
        assert coarse.contact_events(0.0, 2 * fine.period) == \
            fine.contact_events(0.0, 2 * fine.period)
