"""The real driver against the MiniSSC II emulator over a real localhost socket and a
pseudo-terminal: decoding, stream rate and drift, a dropped connection, signals."""

from __future__ import annotations

import math
import os
import signal
import threading
import time

import numpy as np
import pytest

from rollerblader._validation import ParameterError
from rollerblader.gaits import get_gait
from rollerblader.hardware import SerialLink, Stop, Streamer, plan_playback, stop_on_signals
from rollerblader.hardware.emulator import (
    Emulator,
    MiniSSCParser,
    read_records,
    received_counts,
)
from rollerblader.hardware.minissc import frame
from rollerblader.hardware.playback import pose_servo, stream_plan

# s, bound on every wait for what a stream sent (it ends as soon as that has arrived; the
# streams themselves take about 2 s, longer on a loaded machine)
TIMEOUT = 60.0


@pytest.fixture
def emulator():
    with Emulator() as em:
        yield em


def url(em: Emulator) -> str:
    host, port = em.address
    return f"socket://{host}:{port}"


# -- framing --------------------------------------------------------------------------------
def test_parser_reads_packets_and_counts_bad_bytes_and_broken_packets():
    p = MiniSSCParser(range(8))
    data = bytes([7, 8, 255, 1, 100, 255, 2, 255, 3, 50, 255, 9, 10, 255, 0])
    recs = p.feed(data, 1.5)
    assert [(r.servo, r.position) for r in recs] == [(1, 100), (3, 50)]
    assert p.bad_bytes == 4          # 7, 8 before any sync, then "255 2" cut short
    assert p.broken == 1 and p.other_board == 1 and p.pending == 2
    recs = p.feed(bytes([254]), 2.0)  # the packet split across reads completes
    assert [(r.t, r.servo, r.position) for r in recs] == [(2.0, 0, 254)]


def test_emulator_backlog_shows_a_stream_faster_than_the_line():
    em = Emulator(baud=9600)
    f = frame(range(6), [127] * 6)
    for k in range(50):  # at 40 Hz the line keeps up
        em.feed(f, t=k / 40.0)
    assert em.max_backlog == pytest.approx(18.75e-3)
    burst = Emulator(baud=9600)
    burst.feed(f * 50, t=0.0)  # 50 frames at once need 0.94 s of line
    assert burst.max_backlog == pytest.approx(50 * 18.75e-3)


# -- the real driver over a real socket -----------------------------------------------------
def sent_frames(res):
    """Plan indices of the frames a stream sent: a frame whose deadline passed by more
    than a period (a loaded machine, a GC pause) is skipped, never sent late."""
    return res.sources[res.sources >= 0]


@pytest.mark.realtime
def test_a_gait_streamed_over_tcp_decodes_to_the_commanded_angles_within_one_count(
        emulator, rig, gait1, quick):
    emulator.listen_tcp("127.0.0.1", 0)
    plan = plan_playback(gait1, rig, quick)
    res = stream_plan(plan, SerialLink(url(emulator), 9600))
    assert res.completed, res.error
    sent = sent_frames(res)
    assert emulator.wait_for(6 * len(sent), TIMEOUT)
    recs = emulator.snapshot()
    got = received_counts(recs, plan.channels)
    assert got.shape == plan.counts[sent].shape
    assert (got == plan.counts[sent]).all()
    decoded = rig.calibration.to_angles(got)
    one_count = rig.calibration.angle_resolution()
    err = np.abs(decoded - plan.servo[sent]) / one_count
    assert err.max() <= 0.5 + 1e-9  # rounding only: well within one count
    p = emulator.parser
    assert p.bad_bytes == 0 and p.broken == 0 and p.other_board == 0
    assert emulator.max_backlog < 2 * 18.75e-3  # it would have fitted on a 9600-baud line


@pytest.mark.realtime
def test_stream_rate_is_the_commanded_rate_and_does_not_drift(emulator):
    """150 frames at 40 Hz (3.7 s); arrival times stamped by the emulator."""
    emulator.listen_tcp("127.0.0.1", 0)
    n, rate = 150, 40.0
    counts = np.full((n, 6), 127, dtype=np.int64)
    counts[:, 0] = np.arange(n)  # frame number in servo 0's position
    res = Streamer(SerialLink(url(emulator), 9600), range(6), rate).run(counts)
    assert res.completed
    assert emulator.wait_for(6 * res.sent, TIMEOUT)
    t, pos = emulator.series(0)
    assert list(pos) == list(sent_frames(res))  # in order; late frames skipped, not sent
    assert len(pos) >= 0.95 * n and pos[-1] == n - 1
    k = np.asarray(pos, dtype=float)
    slope, _ = np.polyfit(k, t, 1)
    assert 1 / slope == pytest.approx(rate, rel=0.005)  # rate within 0.5 %
    late = t - (res.t0 + k / rate)  # arrival after each frame's deadline
    assert late.min() >= 0.0
    drift = np.median(late[-20:]) - np.median(late[:20])
    assert abs(drift) < 0.010  # s, over the whole run
    assert np.percentile(late, 90) < 0.010


@pytest.mark.realtime
def test_a_connection_dropped_mid_stream_stops_it_with_one_line(rig, gait1, quick):
    with Emulator(close_after_bytes=18 * 30) as em:
        em.listen_tcp("127.0.0.1", 0)
        plan = plan_playback(gait1, rig, quick)
        res = stream_plan(plan, SerialLink(url(em), 9600))
    assert res.error is not None and "\n" not in res.error
    assert "socket://127.0.0.1:" in res.error
    # noticed within a few frames, and then nothing more is sent: counted in frames sent
    # (the streamer's own count), not in seconds, which a loaded machine stretches
    assert 30 <= res.sent <= 36 and res.plan_sent < len(plan)
    assert em.parser.packets == 6 * 30


@pytest.mark.realtime
def test_emulator_disconnect_is_noticed_on_the_next_frames(emulator, rig, quick):
    emulator.listen_tcp("127.0.0.1", 0)
    plan = plan_playback(get_gait("symmetric"), rig, quick)

    def on_frame(n, src):
        if n == 20:
            emulator.disconnect()

    res = stream_plan(plan, SerialLink(url(emulator), 9600), on_frame=on_frame)
    assert res.error is not None
    assert 20 <= res.sent <= 25


@pytest.mark.realtime
def test_sigterm_mid_gait_ramps_to_the_safe_pose_and_closes_the_port(emulator, rig, gait1,
                                                                     quick):
    emulator.listen_tcp("127.0.0.1", 0)
    plan = plan_playback(gait1, rig, quick)
    first_gait = int(np.flatnonzero(plan.phase == "gait")[0])
    _, _, safe = pose_servo(rig, rig.pose("safe"))

    def kill_when_in_gait():
        if emulator.wait_for(6 * (first_gait + 10), TIMEOUT):
            os.kill(os.getpid(), signal.SIGTERM)

    killer = threading.Thread(target=kill_when_in_gait)
    before = signal.getsignal(signal.SIGTERM)
    stop = Stop()
    killer.start()
    with stop_on_signals(stop):
        res = stream_plan(plan, SerialLink(url(emulator), 9600), stop)
    killer.join(TIMEOUT)
    assert signal.getsignal(signal.SIGTERM) is before  # handler restored
    assert res.stopped == "SIGTERM" and res.error is None
    assert res.abort_frames > 0
    last_plan = int(res.sources[res.sources >= 0][-1])
    assert plan.phase[last_plan] == "gait"          # it was stopped mid-gait
    assert emulator.wait_disconnect(TIMEOUT)        # the port was closed
    assert emulator.wait_for(6 * res.sent, TIMEOUT)
    got = received_counts(emulator.snapshot(), plan.channels)
    assert (got[-1] == safe).all()                  # it ended at the safe pose
    # and went there at the safe speed
    ang = rig.calibration.to_angles(got[-res.abort_frames - 1:])
    step = np.abs(np.diff(ang, axis=0)).max() * plan.rate
    assert step <= quick.safe_speed + 2 * plan.rate * rig.calibration.angle_resolution().max()


@pytest.mark.realtime
def test_sigint_is_handled_like_sigterm(emulator, rig, quick):
    emulator.listen_tcp("127.0.0.1", 0)
    plan = plan_playback(get_gait("antisymmetric"), rig, quick)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    stop = Stop()
    timer.start()
    with stop_on_signals(stop):
        res = stream_plan(plan, SerialLink(url(emulator), 9600), stop)
    timer.join()
    assert res.stopped == "SIGINT" and res.abort_frames > 0
    assert res.plan_sent < len(plan)


@pytest.mark.realtime
def test_a_gait_streamed_to_a_pseudo_terminal_arrives_intact(rig, quick):
    with Emulator() as em:
        path = em.open_pty()
        assert path.startswith("/dev/")
        plan = plan_playback(get_gait("asymmetric"), rig, quick)
        res = stream_plan(plan, SerialLink(path, 9600))
        assert res.completed, res.error
        sent = sent_frames(res)
        assert em.wait_for(6 * len(sent), TIMEOUT)
        got = received_counts(em.snapshot(), plan.channels)
        assert (got == plan.counts[sent]).all()


def test_a_link_too_slow_for_the_plans_rate_is_refused_before_sending(emulator, rig, quick):
    emulator.listen_tcp("127.0.0.1", 0)
    plan = plan_playback(get_gait("symmetric"), rig, quick)  # 40 Hz
    with pytest.raises(ParameterError, match="at most 12 Hz at 2400 baud"):
        stream_plan(plan, SerialLink(url(emulator), 2400))
    time.sleep(0.2)
    assert emulator.parser.bytes == 0


def test_emulator_csv_round_trips_and_names_servos(emulator, rig, tmp_path):
    emulator.feed(frame(range(6), [127, 130, 140, 127, 120, 110]), t=5.0)
    emulator.feed(frame(range(6), [128, 131, 141, 126, 121, 111]), t=5.025)
    p = emulator.to_csv(tmp_path / "rx.csv", rig.calibration)
    lines = p.read_text().splitlines()
    assert lines[0] == "t_s,servo,position,name,angle_deg"
    assert lines[1].startswith("0.000000,0,127,left1,0.0000")
    assert lines[-1].startswith("0.025000,5,111,right3,11.33")
    back = read_records(p)
    assert [(r.servo, r.position) for r in back] == [(r.servo, r.position)
                                                     for r in emulator.snapshot()]
    assert back[-1].t == pytest.approx(0.025)


def test_emulator_refuses_an_address_in_use():
    with Emulator() as a:
        host, port = a.listen_tcp("127.0.0.1", 0)
        with Emulator() as b, pytest.raises(Exception, match=f"cannot listen on .*:{port}"):
            b.listen_tcp(host, port)


@pytest.mark.realtime
def test_emulator_serves_clients_one_after_the_other(emulator):
    emulator.listen_tcp("127.0.0.1", 0)
    for k in range(2):
        link = SerialLink(url(emulator), 9600)
        link.write(frame(range(6), [100 + k] * 6))
        link.close()
        assert emulator.wait_for(6 * (k + 1), TIMEOUT)
    assert emulator.positions()[0] == 101
    deadline = time.monotonic() + TIMEOUT
    while emulator.connections < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert emulator.connections == 2
    assert math.isfinite(emulator.max_backlog)
