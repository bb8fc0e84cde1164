"""Rehearse a gait on the ROLLERBLADER prototype without hardware.

Runs headless in a few seconds:

1. checks the Type II ``symmetric`` gait on the default leg and calibration (reach,
   joint and servo limits, peak servo speeds against the HS-805BB's rating at 4.8 V);
2. writes the figure of that check (3D blade paths relative to the body, servo angles
   and speeds with the rated limits) to ``servo_dry_run.png``;
3. plans the playback (safe pose, ramp in, two cycles, ramp out) and dry-runs it,
   printing the first frames that would go to the MiniSSC II;
4. streams the same plan in real time to the built-in MiniSSC II emulator over a
   localhost socket and checks that every position arrived as commanded.

Usage: ``python examples/servo_dry_run.py [OUTPUT_DIR]``
"""

from __future__ import annotations

import io
import math
import sys
from pathlib import Path

import numpy as np

from rollerblader.gaits import get_gait
from rollerblader.hardware import (
    PlaybackOptions,
    Rig,
    SerialLink,
    VirtualClock,
    check_gait,
    plan_playback,
    stream_plan,
)
from rollerblader.hardware.emulator import Emulator, received_counts
from rollerblader.hardware.minissc import DryRunLink, describe_link
from rollerblader.hardware.plots import check_figure, save_figure


def main(out_dir: Path) -> int:
    rig = Rig.load()                      # data/leg.toml and data/calibration.toml
    gait = get_gait("symmetric")

    check = check_gait(gait, rig, cycles=1, voltage=4.8)
    print(check.reach_table())
    print(check.speeds.table())
    png = save_figure(check_figure(check), out_dir / "servo_dry_run.png")
    print(f"wrote {png}")

    options = PlaybackOptions(rate=40.0, cycles=2, voltage=4.8, settle=0.2, hold=0.2,
                              safe_speed=math.radians(120.0))
    plan = plan_playback(gait, rig, options)
    print(plan.report())
    print("link:", describe_link(9600, plan.rate))

    # dry run: nothing sent, every frame printed (here: the first few)
    buf = io.StringIO()
    clock = VirtualClock()
    stream_plan(plan, DryRunLink(buf, plan.rate, list(plan.phase)), clock=clock,
                sleep=clock.sleep)
    print("\n".join(buf.getvalue().splitlines()[:5]), "\n  ...")

    # rehearsal against the emulator over a real localhost socket, in real time
    with Emulator() as emulator:
        host, port = emulator.listen_tcp("127.0.0.1", 0)
        result = stream_plan(plan, SerialLink(f"socket://{host}:{port}", 9600))
        emulator.wait_for(6 * result.sent, timeout=5.0)
        got = received_counts(emulator.snapshot(), plan.channels)
        print("emulator:", emulator.report())
    print("stream:", result.report())
    # frames whose deadline passed (a loaded machine) are skipped, never sent late:
    # compare what arrived with the plan frames that were sent
    sent = plan.counts[result.sources[result.sources >= 0]]
    ok = result.completed and got.shape == sent.shape and bool(np.all(got == sent))
    print("every position arrived as commanded" if ok else "MISMATCH")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")))
