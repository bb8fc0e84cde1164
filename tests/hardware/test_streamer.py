"""Fixed-rate streaming on absolute deadlines, with a fake clock: no drift over a long
run, skipping after a pause, stop and abort, a dropped link. Also the protocol bytes and
the link capacity."""

from __future__ import annotations

import numpy as np
import pytest

from rollerblader._validation import ParameterError
from rollerblader.hardware.minissc import (
    LinkError,
    SerialLink,
    check_baud,
    check_link,
    frame,
    frame_time,
    max_rate,
    packet,
    packet_time,
)
from rollerblader.hardware.streamer import Stop, Streamer, VirtualClock


class SlowLink:
    """A link whose writes take ``cost`` seconds of the virtual clock."""

    def __init__(self, clock: VirtualClock, cost: float = 0.0, fail_at: int | None = None):
        self.clock, self.cost, self.fail_at = clock, cost, fail_at
        self.frames: list[bytes] = []
        self.closed = None

    def write(self, data: bytes) -> None:
        if self.fail_at is not None and len(self.frames) == self.fail_at:
            raise LinkError("write to 'test://' failed: [Errno 32] Broken pipe")
        self.clock.tick(self.cost)
        self.frames.append(data)

    def poll(self) -> None:
        pass

    def close(self, flush: bool = True) -> None:
        self.closed = "flushed" if flush else "dropped"


def counts(n: int) -> np.ndarray:
    c = np.full((n, 6), 127, dtype=np.int64)
    c[:, 0] = np.arange(n) % 255 % 254
    return c


def test_packet_is_sync_servo_position():
    assert packet(3, 200) == bytes([255, 3, 200])
    assert frame((0, 1, 2), (10, 20, 30)) == bytes([255, 0, 10, 255, 1, 20, 255, 2, 30])
    for servo, pos in ((0, 255), (255, 0), (-1, 0), (0, -1), (0, 12.5), (True, 1)):
        with pytest.raises(ParameterError):
            packet(servo, pos)


def test_only_9600_and_2400_baud_are_accepted():
    assert check_baud(9600) == 9600 and check_baud(2400) == 2400
    for b in (4800, 19200, 115200, 0):
        with pytest.raises(ParameterError, match="baud: got .*9600 or 2400"):
            check_baud(b)


def test_a_packet_takes_3125_microseconds_at_9600_baud():
    assert packet_time(9600) == pytest.approx(3.125e-3)
    assert packet_time(2400) == pytest.approx(12.5e-3)
    assert frame_time(9600) == pytest.approx(18.75e-3)
    assert max_rate(9600, utilisation=1.0) == pytest.approx(1 / 18.75e-3)


def test_a_rate_beyond_the_links_capacity_is_refused_with_the_numbers():
    assert check_link(9600, 40.0) == pytest.approx(0.75)
    assert check_link(2400, 10.0) == pytest.approx(0.75)
    with pytest.raises(ParameterError) as err:
        check_link(2400, 40.0)
    msg = str(err.value)
    assert "rate: got 40.0, expected at most 12 Hz at 2400 baud" in msg
    assert "18 bytes = 75.000 ms on the line" in msg and "300.0% of it" in msg
    with pytest.raises(ParameterError, match="at most 48 Hz at 9600 baud"):
        check_link(9600, 50.0)


def test_absolute_deadlines_do_not_drift_over_ten_minutes_with_slow_writes_and_late_sleeps():
    """Every write costs 4 ms and every sleep overshoots by 1.5 ms: a scheduler that sleeps
    one period after each send would end 30000 * 5.5 ms = 165 s late."""
    clock = VirtualClock(start=1000.0, overshoot=1.5e-3)
    link = SlowLink(clock, cost=4e-3)
    n = 30_000  # 10 minutes at 50 Hz
    res = Streamer(link, range(6), 50.0, clock=clock, sleep=clock.sleep).run(counts(n))
    assert res.sent == n and res.skipped == 0 and res.completed
    late = res.lateness
    assert late.max() < 2e-3                       # never more than one overshoot late
    np.testing.assert_allclose(res.deadlines, 1000.0 + np.arange(n) / 50.0, atol=1e-9)
    slope = np.polyfit(np.arange(n), res.send_times, 1)[0]
    assert slope == pytest.approx(1 / 50.0, rel=1e-7)
    assert res.send_times[-1] - res.deadlines[-1] < 2e-3
    assert link.closed == "flushed"


def test_after_a_pause_frames_whose_time_has_passed_are_skipped_not_burst():
    clock = VirtualClock()
    sent_at = []

    def on_frame(n, src):
        sent_at.append(clock())
        if n == 100:
            clock.tick(0.5)  # the machine stalls for half a second

    link = SlowLink(clock)
    res = Streamer(link, range(6), 40.0, clock=clock, sleep=clock.sleep,
                   on_frame=on_frame).run(counts(400))
    # frame 100 was due at 2.5 s; at 2.975 s frames 100..118 are past, 119 is due now
    assert res.skipped == 19
    assert res.sent == 381
    assert res.sources[100] == 119          # back on the gait's clock
    assert res.lateness.max() < 1e-9
    assert res.sources[-1] == 399           # the last frame is always sent
    assert np.diff(sent_at).min() >= 1 / 40 - 1e-12  # never two frames in a burst


def test_a_stop_request_streams_the_abort_ramp_from_the_last_frame_and_closes():
    clock = VirtualClock()
    stop = Stop()
    asked = []

    def abort(k):
        asked.append(k)
        return np.full((30, 6), 100, dtype=np.int64)

    def on_frame(n, src):
        if n == 50:
            stop.request("SIGTERM")

    link = SlowLink(clock)
    res = Streamer(link, range(6), 40.0, stop=stop, clock=clock, sleep=clock.sleep,
                   on_frame=on_frame).run(counts(400), abort)
    assert asked == [49]
    assert res.stopped == "SIGTERM" and res.plan_sent == 50 and res.abort_frames == 30
    assert (res.sources[50:] == -1).all()
    assert link.frames[-1] == frame(range(6), [100] * 6)
    assert link.closed == "flushed"
    # the abort ramp continues on the same schedule
    np.testing.assert_allclose(np.diff(res.deadlines), 1 / 40.0)


def test_a_second_stop_request_cuts_the_abort_ramp_short():
    clock = VirtualClock()
    stop = Stop()

    def on_frame(n, src):
        if n in (10, 15):
            stop.request("SIGINT")

    link = SlowLink(clock)
    res = Streamer(link, range(6), 40.0, stop=stop, clock=clock, sleep=clock.sleep,
                   on_frame=on_frame).run(counts(100), lambda k: counts(50))
    assert res.hard_stopped and res.abort_frames == 5
    assert link.closed == "dropped"


def test_a_dropped_link_stops_the_stream_with_a_one_line_reason():
    clock = VirtualClock()
    link = SlowLink(clock, fail_at=30)
    res = Streamer(link, range(6), 40.0, clock=clock, sleep=clock.sleep).run(counts(100))
    assert res.sent == 30 and not res.completed
    assert res.error == "write to 'test://' failed: [Errno 32] Broken pipe"
    assert "\n" not in res.error
    assert len(res.send_times) == 30
    assert link.closed == "dropped"


def test_loop_url_carries_frames_through_pyserial():
    link = SerialLink("loop://", 9600)
    link.write(frame(range(6), [1, 2, 3, 4, 5, 6]))
    link.poll()  # reads back the echo and discards it
    assert link.bytes_written == 18
    link.close()


def test_a_port_that_cannot_be_opened_is_a_one_line_error():
    with pytest.raises(LinkError, match=r"cannot open port '/dev/does-not-exist'"):
        SerialLink("/dev/does-not-exist", 9600)
    with pytest.raises(LinkError, match="cannot open port 'socket://127.0.0.1:1'"):
        SerialLink("socket://127.0.0.1:1", 9600)
    with pytest.raises(ParameterError, match="baud"):
        SerialLink("loop://", 115200)
