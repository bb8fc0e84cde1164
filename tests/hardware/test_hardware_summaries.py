"""One convention for the hardware results: ``summary()`` is a JSON-ready dict, ``report()``
(and ``str()``) the text for the terminal, made from the same figures; writers are
``to_csv``. The expected figures are derived from what was fed or planned, not read back
from the code's own printout."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from rollerblader.gaits import get_gait
from rollerblader.hardware import plan_playback
from rollerblader.hardware.emulator import Emulator
from rollerblader.hardware.minissc import BITS_PER_BYTE, frame
from rollerblader.hardware.servo_model import ServoDynamics, follow
from rollerblader.hardware.streamer import Stop, Streamer, VirtualClock


class ListLink:
    """A link that keeps the frames written (no time passes)."""

    def __init__(self) -> None:
        self.frames: list[bytes] = []

    def write(self, data: bytes) -> None:
        self.frames.append(data)

    def poll(self) -> None:
        pass

    def close(self, flush: bool = True) -> None:
        pass


def _json_round_trip(d: dict) -> dict:
    return json.loads(json.dumps(d))


# -- Emulator -----------------------------------------------------------------------------
def test_emulator_summary_counts_what_was_fed():
    em = Emulator(baud=9600)
    first, last = [127, 130, 140, 127, 120, 110], [128, 131, 141, 126, 121, 111]
    em.feed(frame(range(6), first), t=5.0)
    em.feed(frame(range(6), last), t=6.0)
    em.feed(bytes([7, 255, 9, 10]), t=7.0)  # a stray byte, then a packet for servo 9
    s = em.summary()
    assert _json_round_trip(s) == s
    assert s["packets"] == 12 and s["bytes"] == 18 + 18 + 4
    assert s["span_s"] == pytest.approx(1.0)  # first packet at 5 s, last kept at 6 s
    assert s["bad_bytes"] == 1 and s["broken_packets"] == 0 and s["other_board"] == 1
    assert s["connections"] == 0 and s["baud"] == 9600
    # one 18-byte frame on an idle 9600-baud line: 18 x 10 bits
    assert s["max_backlog_s"] == pytest.approx(18 * BITS_PER_BYTE / 9600)
    assert s["last_positions"] == {str(k): v for k, v in enumerate(last)}
    text = em.report()
    assert str(em) == text
    assert text.startswith("12 packets (40 bytes) in 1.00 s over 0 connection(s)")
    assert "1 bad bytes, 0 broken packets, 1 for another board" in text
    assert re.search(r"backlog at 9600 baud 18\.[78] ms", text)  # 18.75 ms, rounded
    assert text.endswith("last positions " + " ".join(f"{k}:{v}" for k, v in enumerate(last)))


def test_an_emulator_that_got_nothing_says_so():
    em = Emulator()
    s = em.summary()
    assert s["packets"] == 0 and s["span_s"] == 0.0 and s["last_positions"] == {}
    assert em.report().endswith("last positions -")


# -- Plan ---------------------------------------------------------------------------------
def test_plan_summary_accounts_for_every_frame(rig, quick):
    gait = get_gait("gait1")
    plan = plan_playback(gait, rig, quick)
    s = plan.summary()
    assert _json_round_trip(s) == s
    n = s["phase_frames"]
    assert s["frames"] == len(plan.counts) == sum(n.values())
    assert set(n) == {"settle", "ramp-in", "gait", "ramp-out", "hold"}
    assert s["rate_hz"] == quick.rate
    assert s["duration_s"] == pytest.approx((s["frames"] - 1) / quick.rate)
    assert s["cycles"] == quick.cycles and s["period_s"] == gait.period
    # the gait is sampled at k / rate after 0 up to cycles x period (its start is the
    # ramp's last frame)
    assert n["gait"] == round(quick.cycles * gait.period * quick.rate)
    # a ramp of duration D at the frame rate takes about D x rate frames
    assert n["ramp-in"] == pytest.approx(s["ramp_in_s"] * quick.rate, abs=1.0)
    assert n["ramp-out"] == pytest.approx(s["ramp_out_s"] * quick.rate, abs=1.0)
    text = plan.report()
    assert str(plan) == text
    assert text.startswith(f"{s['frames']} frames at 40 Hz ({s['duration_s']:.2f} s)")
    assert f"gait {n['gait']} ({quick.cycles} x 1 s)" in text


# -- StreamResult -------------------------------------------------------------------------
def test_stream_summary_gives_the_lateness_of_late_wake_ups():
    # every sleep wakes 2 ms late: frame 0 is sent on time, every later one 2 ms late
    clock = VirtualClock(overshoot=0.002)
    link = ListLink()
    n, rate = 20, 40.0
    res = Streamer(link, range(6), rate, clock=clock, sleep=clock.sleep).run(
        np.full((n, 6), 127, dtype=np.int64))
    s = res.summary()
    assert _json_round_trip(s) == s
    assert s["sent"] == s["plan_sent"] == s["planned"] == n == len(link.frames)
    assert s["skipped"] == 0 and s["abort_frames"] == 0 and s["completed"]
    assert s["stopped"] is None and s["error"] is None and not s["hard_stopped"]
    assert s["duration_s"] == pytest.approx((n - 1) / rate + 0.002)
    assert s["lateness_median_s"] == pytest.approx(0.002)
    assert s["lateness_max_s"] == pytest.approx(0.002)
    assert str(res) == res.report() == (
        f"20 frames sent in {(n - 1) / rate + 0.002:.2f} s, lateness median 2.00 ms, "
        "max 2.00 ms, 0 skipped")


def test_a_stream_stopped_before_its_first_frame_sent_nothing():
    stop = Stop()
    stop.request("SIGINT")
    clock = VirtualClock()
    res = Streamer(ListLink(), range(6), 40.0, stop=stop, clock=clock,
                   sleep=clock.sleep).run(np.full((5, 6), 127, dtype=np.int64))
    s = res.summary()
    assert s["sent"] == 0 and s["planned"] == 5 and not s["completed"]
    assert s["stopped"] == "SIGINT"
    assert s["lateness_median_s"] is None and s["lateness_max_s"] is None
    assert _json_round_trip(s) == s
    assert str(res) == "no frame sent"


# -- ServoResponse ------------------------------------------------------------------------
@pytest.mark.parametrize("servos, model, words", [
    (ServoDynamics(), "ideal", "ideal servos: the commanded gait"),
    (ServoDynamics(gain=(0.85, 1.0)), "gains", "leg gains only: exact"),
    (ServoDynamics(tau=0.1, space="shape"), "closed-form", "closed form"),
])
def test_servo_response_summary_names_how_an_exact_gait_was_made(servos, model, words):
    resp = follow(get_gait("symmetric"), servos)
    s = resp.summary()
    assert _json_round_trip(s) == s
    assert s["model"] == model and s["exact"] and s["knots"] == 0
    assert s["gait"] == "symmetric" and s["space"] == servos.space
    assert str(resp) == resp.report()
    assert resp.report() == f"servo response of gait 'symmetric': {words}" or (
        model == "closed-form" and words in resp.report())


def test_servo_response_summary_of_a_spline_gives_its_errors_in_units():
    resp = follow(get_gait("symmetric"), ServoDynamics(tau=0.05))
    s = resp.summary()
    assert _json_round_trip(s) == s
    assert s["model"] == "spline" and not s["exact"] and s["knots"] > 0 and s["cycles"] > 0
    # the per-leg errors of (gamma1, d1, gamma2, d2): the worse leg for each channel
    assert s["error_gamma_rad"] == max(resp.error[0], resp.error[2])
    assert s["error_d_m"] == max(resp.error[1], resp.error[3])
    assert len(s["ground_error_m"]) == 2 and all(v >= 0 for v in s["ground_error_m"])
    # the lag breaks the singular crossing (test_servo_model): the report says so
    assert s["singular_mismatch_m_per_s"] > 1e-7
    text = str(resp)
    assert text == resp.report()
    assert f"spline of {s['knots']} knots per cycle" in text
    assert f"{max(s['ground_error_m']) * 1e3:.3f} mm while down" in text
    assert "passes gamma1 = gamma2 = 0" in text
    assert math.isfinite(s["error_gamma_rad"]) and s["error_gamma_rad"] < 1e-3
