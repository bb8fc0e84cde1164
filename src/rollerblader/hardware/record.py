"""A record of what a stream actually sent, written as it is sent.

:class:`SentLog` is given to :func:`~rollerblader.hardware.playback.stream_plan` (or a
:class:`~rollerblader.hardware.streamer.Streamer`) as its ``record`` callback: each frame
is appended to a CSV the moment it has been written to the link, and the file is flushed
after every line, so a run that is cut short (Ctrl-C, SIGTERM, a dropped link, even a
killed process) leaves a valid CSV of every frame sent up to then. Frames the streamer
skipped are not in it; the abort ramp after a stop request is (phase ``abort``).

The file is created only when the first frame is sent. ``servo play --record`` writes it
to a temporary name beside the destination and renames it into place when the stream
ends (normally or not); when nothing was sent (the port could not be opened) nothing is
left behind.

Columns: ``frame`` (1, 2, ... in the order sent), ``t_s`` (when the frame was due, from
the stream's start [s]), ``sent_s`` (when its write began [s]), ``phase`` (``settle``,
``ramp-in``, ``gait``, ``ramp-out``, ``hold`` or ``abort``), ``plan_frame`` (its index in
the plan, 1-based; empty for abort frames), ``gait_time_s`` (gait frames only), then per
servo its position count as sent and the angle it commands [deg] by the calibration.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import IO

import numpy as np

from .playback import Plan


class SentLog:
    """Appends each frame of a plan's stream to a CSV as it is sent (see the module).

    Parameters
    ----------
    path : str or Path
        The CSV to write; created when the first frame is sent.
    plan : Plan
        The plan being streamed (phases, gait times, servo names, calibration).
    """

    def __init__(self, path: str | Path, plan: Plan):
        self.path = Path(path)
        self.plan = plan
        self.sent = 0
        self._fh: IO[str] | None = None
        self._writer = None
        self._t0 = 0.0

    def __call__(self, send_time: float, deadline: float, source: int,
                 counts: np.ndarray) -> None:
        """Record one frame just sent: clock times [s], plan index (-1: abort ramp), counts."""
        plan = self.plan
        if self._fh is None:
            # frame k of the plan is due at t0 + k / rate (skips advance both together)
            self._t0 = deadline - max(source, 0) / plan.rate
            self._fh = open(self.path, "w", newline="")  # noqa: SIM115 - kept open
            self._writer = csv.writer(self._fh)
            names = [s.name for s in plan.servos]
            self._writer.writerow(["frame", "t_s", "sent_s", "phase", "plan_frame",
                                   "gait_time_s"] + [f"{n}_count" for n in names]
                                  + [f"{n}_deg" for n in names])
        self.sent += 1
        counts = np.asarray(counts, dtype=np.int64)
        angles = plan.rig.calibration.to_angles(counts)[0]
        if source >= 0:
            phase, k = str(plan.phase[source]), str(source + 1)
            g = plan.gait_time[source]
            gait = "" if math.isnan(g) else f"{g:.6f}"
        else:
            phase, k, gait = "abort", "", ""
        self._writer.writerow([self.sent, f"{deadline - self._t0:.6f}",
                               f"{send_time - self._t0:.6f}", phase, k, gait]
                              + [int(c) for c in counts]
                              + [f"{math.degrees(a):.4f}" for a in angles])
        self._fh.flush()

    def close(self) -> None:
        """Close the file (if a frame was sent)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> SentLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
