"""``rollerblader servo``: play gaits on the prototype, move it to named poses, check a
gait against the servos, follow a path closed through the camera, and emulate the
MiniSSC II controller (with ``--world``, also the robot and its camera: hardware in the
loop).

Exit codes: 0 done; 1 the link dropped (``play``, ``pose``, ``follow``), the marker was
lost (``follow``) or the gait is too fast for the servos (``check``); 2 bad input or a
refusal (reach, limits, speed, link capacity); 130 stopped by Ctrl-C or SIGTERM (after
ramping to the safe pose).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time

from .._io import Outputs
from .._validation import ParameterError, RollerbladerError, finite

HELP_PLAY = """Play a gait on the robot: hold the safe pose, ramp to the gait's start at the
safe speed, play the cycles, ramp back to the safe pose. Every frame is checked (reach,
joint and servo limits, servo speed, link capacity) before the first byte is sent.
Ctrl-C or SIGTERM ramps to the safe pose and closes the port; a second one stops at once."""

HELP_EMULATE = """Emulate a MiniSSC II: accept the byte stream on TCP (--listen) or on a
pseudo-terminal (--pty), check its framing, record every position with its arrival time,
and write it as CSV when stopped (Ctrl-C, --duration, or --once after the first client).
With --world it is also the robot and its camera (hardware in the loop): the positions
received drive a simulated robot, filmed by a simulated overhead camera served as MJPEG
at http://127.0.0.1:PORT/ (docs/control.md)."""

HELP_FOLLOW = """Follow a path with the prototype, the loop closed through the overhead
camera: ramp to the family's join shape, then at each cycle boundary track the marker,
choose the next cycle's gait (pure pursuit per cycle, as 'rollerblader follow') and stream
it to the servos; ramp back to the safe pose at the end. Ctrl-C or SIGTERM ramps to the
safe pose and writes nothing. Exit 1 if the link drops or the marker is lost for
--max-lost boundaries in a row (docs/control.md)."""


def _add_rig_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--calibration", metavar="FILE",
                   help="servo calibration TOML (default: the documented default, "
                        "data/calibration.toml)")
    p.add_argument("--leg", metavar="FILE",
                   help="leg geometry and poses TOML (default: data/leg.toml)")
    p.add_argument("--clearance", type=float, metavar="M",
                   help="blade lift while a blade is up [m] (default 0.025)")


def _add_link_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--baud", type=int, default=9600, metavar="{9600,2400}",
                   help="MiniSSC II line speed (default 9600)")
    p.add_argument("--rate", type=float, metavar="HZ",
                   help="frames per second (default: 75%% of the line, 40 at 9600 baud and 10 at "
                        "2400; 30 and 7.5 with two steering servos)")


def _add_speed_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--voltage", type=float, default=4.8, metavar="V",
                   help="servo supply voltage, 4.8..6.0 V (default 4.8, the slowest)")
    p.add_argument("--speed-fraction", type=float, default=1.0, metavar="F",
                   help="fraction of the rated no-load speed a gait may use (default 1)")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``servo`` and its subcommands ``play``, ``pose``, ``emulate``, ``follow``,
    ``check``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    servo = subparsers.add_parser(
        "servo", help="drive the prototype's servos over a MiniSSC II (or an emulator)",
        description="Drive the ROLLERBLADER prototype's six HS-805BB servos over a "
                    "MiniSSC II serial servo controller.")
    sub = servo.add_subparsers(dest="servo_command", metavar="SUBCOMMAND")
    sub.required = True

    p = sub.add_parser("play", help="play a gait on the robot", description=HELP_PLAY)
    p.add_argument("gait", metavar="GAIT", help="a built-in gait name or a gait TOML file")
    p.add_argument("--port", metavar="URL",
                   help="pyserial URL: /dev/ttyUSB0, socket://host:port, loop://")
    p.add_argument("--cycles", type=float, default=1, metavar="N",
                   help="gait cycles, a whole number in 1..100000 (default 1)")
    p.add_argument("--dry-run", action="store_true",
                   help="send nothing; print every frame that would be sent")
    _add_rig_options(p)
    _add_link_options(p)
    _add_speed_options(p)
    p.add_argument("--safe-pose", default="safe", metavar="NAME",
                   help="pose to start and end at (default 'safe')")
    p.add_argument("--safe-speed", type=float, default=60.0, metavar="DEG_S",
                   help="fastest servo speed during ramps [deg/s] (default 60)")
    p.add_argument("--settle", type=float, default=1.0, metavar="S",
                   help="time the safe pose is held before ramping in [s] (default 1)")
    p.add_argument("--record", metavar="CSV",
                   help="write the frames actually sent, as they are sent, with their send "
                        "times (the abort ramp after Ctrl-C included; no file if nothing "
                        "was sent)")
    p.set_defaults(func=cmd_play)

    p = sub.add_parser("pose", help="show a named pose, or move the robot to it",
                       description="Show a named pose (joint and servo angles, positions, "
                                   "bytes), or send it. The controller cannot tell where "
                                   "the servos are, so sending needs --from POSE (ramp "
                                   "from there at the safe speed) or --jump.")
    p.add_argument("name", metavar="NAME", nargs="?", help="pose name (see --list)")
    p.add_argument("--list", action="store_true", help="list the poses")
    p.add_argument("--port", metavar="URL", help="send the pose to this pyserial URL")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--from", dest="from_pose", metavar="POSE",
                   help="the pose the robot is in now: ramp from it at the safe speed")
    g.add_argument("--jump", action="store_true",
                   help="send the pose at once (servos move at full speed)")
    p.add_argument("--hold", type=float, default=1.0, metavar="S",
                   help="keep sending the pose this long [s] (default 1)")
    p.add_argument("--safe-speed", type=float, default=60.0, metavar="DEG_S",
                   help="fastest servo speed of the ramp [deg/s] (default 60)")
    p.add_argument("--dry-run", action="store_true", help="print the frames, send nothing")
    _add_rig_options(p)
    _add_link_options(p)
    p.set_defaults(func=cmd_pose)

    p = sub.add_parser("emulate", help="emulate a MiniSSC II controller",
                       description=HELP_EMULATE)
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--listen", metavar="HOST:PORT",
                       help="TCP address to listen on, e.g. 127.0.0.1:5000 (port 0: any)")
    where.add_argument("--pty", action="store_true", help="serve a pseudo-terminal")
    p.add_argument("--csv", metavar="FILE", help="write what was received as CSV")
    p.add_argument("--plot", metavar="PNG", help="plot the received servo angles")
    p.add_argument("--calibration", metavar="FILE",
                   help="calibration to turn positions into angles in the CSV")
    p.add_argument("--baud", type=int, default=9600, metavar="{9600,2400}",
                   help="line speed to check the stream against (default 9600)")
    p.add_argument("--once", action="store_true", help="stop after the first client")
    p.add_argument("--duration", type=float, metavar="S", help="stop after this long")
    p.set_defaults(func=cmd_emulate)

    p.add_argument("--world", action="store_true",
                   help="hardware in the loop: simulate the robot from the positions "
                        "received and serve its camera (loopback TCP only)")
    w = p.add_argument_group("world (with --world)")
    w.add_argument("--camera-port", type=int, default=0, metavar="N",
                   help="TCP port of the MJPEG camera on 127.0.0.1 (default 0: any free one)")
    w.add_argument("--camera-calibration-out", metavar="FILE",
                   help="write the camera's calibration (.json or .toml) for 'servo follow "
                        "--calibration'")
    w.add_argument("--plant-robot", metavar="FILE", help="robot file of the simulated robot "
                   "(default: the reference robot)")
    w.add_argument("--leg-gain", default="1,1", metavar="LEFT,RIGHT",
                   help="scale each leg's stroke about the join shape, as a weak (below 1) "
                        "motor would, each in (0, 2]")
    w.add_argument("--start", default="0,0,0", metavar="X,Y,THETA",
                   help="the robot's pose on the floor at the start [m, m, rad]")
    w.add_argument("--fps", type=float, default=15.0, help="camera frames per second")
    w.add_argument("--size", default="320x240", metavar="WxH", help="camera image [px]")
    w.add_argument("--view-width", type=float, default=1.6, metavar="M",
                   help="floor width the camera sees [m]")
    w.add_argument("--centre", default="0.3,0", metavar="X,Y",
                   help="floor point at the image centre [m]")
    w.add_argument("--marker-side", type=float, default=0.08, metavar="M",
                   help="side of the marker on the plate [m]")
    w.add_argument("--truth", metavar="CSV", help="write the simulated robot's motion when "
                   "stopped (t,x,y,theta,gamma1,d1,gamma2,d2)")
    w.add_argument("--idle", type=float, metavar="S", help="stop this long after the servo "
                   "client has gone (default: with --once, 1 s)")

    p = sub.add_parser("follow", help="follow a path on the prototype, closed through the "
                       "camera", description=HELP_FOLLOW)
    p.add_argument("path", nargs="?", metavar="PATH.csv", help="waypoints, a CSV with header "
                   "x,y [m] on the floor (or --circle)")
    p.add_argument("--circle", type=float, metavar="R", help="a circle of radius R [m] "
                   "through the floor's origin, counter-clockwise (R < 0: clockwise)")
    p.add_argument("--port", required=True, metavar="URL",
                   help="the servo controller: /dev/ttyUSB0, socket://HOST:PORT")
    p.add_argument("--camera", required=True, metavar="INDEX|VIDEO|URL",
                   help="the overhead camera: an index (0), a video file, or an MJPEG "
                        "stream http://HOST:PORT/")
    p.add_argument("--calibration", required=True, metavar="FILE",
                   help="the camera's calibration (from 'rollerblader calibrate', or the "
                        "world's --camera-calibration-out)")
    p.add_argument("--servo-calibration", metavar="FILE",
                   help="servo calibration TOML (default: data/calibration.toml)")
    p.add_argument("--leg", metavar="FILE", help="leg geometry and poses TOML "
                   "(default: data/leg.toml)")
    p.add_argument("--clearance", type=float, metavar="M",
                   help="blade lift while a blade is up [m] (default 0.025)")
    p.add_argument("--family", metavar="FAMILY/", help="a joined gait family (default: "
                   "the shipped type2 family)")
    p.add_argument("--cycles", type=int, default=20, help="most cycles (an open path stops "
                   "at its end) (default 20)")
    p.add_argument("--step", type=float, default=0.15, help="forward motion per cycle asked "
                   "for [m] (default 0.15)")
    p.add_argument("--lookahead", type=float, default=0.4, help="how far along the path to "
                   "aim [m] (default 0.4)")
    p.add_argument("--goal-tolerance", type=float, default=0.05, metavar="M",
                   help="an open path is done this close to its end [m] (default 0.05)")
    p.add_argument("--max-turn", type=float, default=0.3, metavar="RAD",
                   help="largest turn per cycle commanded [rad] (default 0.3: the family's "
                        "sharpest turns swing the legs through parallel, where the servos' "
                        "steps are amplified)")
    p.add_argument("--turn-step", type=float, default=0.1, metavar="RAD",
                   help="turns are commanded on this grid [rad per cycle] (default 0.1; "
                        "forward motion on a 5 cm grid); the gaits of every turn at --step "
                        "are made before the robot moves, so that the controller decides "
                        "in real time (the robot rolls on meanwhile)")
    g = p.add_argument_group("camera and marker")
    g.add_argument("--marker-side", type=float, default=0.08, metavar="M",
                   help="side of the square marker [m] (default 0.08)")
    g.add_argument("--hue", default="10,45", metavar="LO,HI",
                   help="hue range of the marker [deg] (default 10,45: orange)")
    g.add_argument("--saturation-min", type=float, default=0.45, metavar="S",
                   help="lowest saturation [0-1] (default 0.45)")
    g.add_argument("--value-min", type=float, default=0.2, metavar="V",
                   help="lowest brightness [0-1] (default 0.2)")
    g.add_argument("--initial-heading", type=float, default=0.0, metavar="DEG",
                   help="rough heading at the start [deg]; picks the square's 90-degree "
                        "branch (default 0)")
    g.add_argument("--measure", type=float, default=0.4, metavar="S",
                   help="after a cycle, fit the poses tracked over this long [s] "
                        "(default 0.4)")
    g.add_argument("--camera-timeout", type=float, default=3.0, metavar="S",
                   help="longest wait for the camera after a cycle [s] (default 3)")
    g.add_argument("--max-lost", type=int, default=2, metavar="N",
                   help="stop after N cycle boundaries in a row without the marker "
                        "(default 2; each is dead-reckoned on the model)")
    g.add_argument("--latency", type=float, default=0.0, metavar="S",
                   help="camera delay for frames without a timestamp [s] (default 0)")
    g.add_argument("--brake-above", type=float, default=0.5, metavar="M",
                   help="brake for a cycle when the velocity measured at a boundary would "
                        "carry the robot further than this in a cycle [m] (default 0.5, "
                        "as 'follow')")
    g.add_argument("--no-velocity", action="store_true",
                   help="do not measure the velocity at the boundaries (no correction "
                        "for left-over momentum)")
    _add_link_options(p)
    _add_speed_options(p)
    p.add_argument("--safe-speed", type=float, default=60.0, metavar="DEG_S",
                   help="fastest servo speed during ramps [deg/s] (default 60)")
    p.add_argument("--settle", type=float, default=1.0, metavar="S",
                   help="time the safe pose is held before ramping in [s] (default 1)")
    p.add_argument("--out", metavar="CSV", help="the tracked trajectory (the usual columns, "
                   "the shape as commanded) (default: none)")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="path, robot and cross-track error "
                   "(default: none)")
    p.add_argument("--json", metavar="FILE", help="the summary as JSON (.json or -) "
                   "(default: none)")
    p.set_defaults(func=cmd_follow)

    p = sub.add_parser("check", help="reach and speed report of a gait on the prototype",
                       description="Check a gait on the prototype: every pose within "
                                   "reach and the joint and servo limits, and each servo's"
                                   " peak speed against the HS-805BB's rating. Exit 0 if "
                                   "it can be played, 1 if it is too fast.")
    p.add_argument("gait", metavar="GAIT", help="a built-in gait name or a gait TOML file")
    p.add_argument("--cycles", type=float, default=1, metavar="N",
                   help="gait cycles, a whole number in 1..100000 (default 1)")
    p.add_argument("--plot", metavar="PNG",
                   help="write a figure: 3D blade paths, servo angles and speeds")
    p.add_argument("--spring", action="append", default=[], metavar="SERVO:K:P",
                   help="a gravity-assist spring on a servo: stiffness K [N m/rad] and "
                        "preload P [N m] at the servo's zero, e.g. left2:1.1:0.64 "
                        "(repeatable); the torques are then shown with it")
    _add_rig_options(p)
    _add_link_options(p)
    _add_speed_options(p)
    p.set_defaults(func=cmd_check)


# -- helpers --------------------------------------------------------------------------------
def _rig(args: argparse.Namespace):
    from ..hardware.lift import LiftProfile
    from ..hardware.playback import Rig

    lift = LiftProfile() if args.clearance is None else LiftProfile(clearance=args.clearance)
    return Rig.load(args.leg, args.calibration, lift)


def _rate(args: argparse.Namespace, servos: int = 6) -> tuple[int, float, float]:
    from ..hardware.minissc import check_baud, check_link, default_rate

    baud = check_baud(args.baud)
    rate = default_rate(baud, servos) if args.rate is None else args.rate
    use = check_link(baud, rate, servos)
    return baud, rate, use


def _whole_cycles(v: float) -> int:
    """--cycles as simulate reads it (a number), which playback needs whole: the robot
    ends each cycle where it began."""
    if not (math.isfinite(v) and v == int(v) and 1 <= v <= 100_000):
        raise ParameterError("--cycles", v, "a whole number of cycles in 1..100000 "
                             "(playback ends each cycle where it began)")
    return int(v)


def _quiet_stdout() -> None:
    """After a broken pipe on stdout, point it at /dev/null so the exit does not fail."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def _err(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# -- play -----------------------------------------------------------------------------------
def cmd_play(args: argparse.Namespace) -> int:
    """Run ``rollerblader servo play``: stream a gait to the servos.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    if not args.dry_run and not args.port:
        raise RollerbladerError("servo play needs --port URL (or --dry-run)")
    if args.record and args.dry_run:
        raise ParameterError("--record", args.record, "no --dry-run with it: a dry run sends "
                             "nothing, so there is nothing to record (it prints every frame)")
    args.cycles = _whole_cycles(args.cycles)
    outs = Outputs()
    record = outs.add("--record", args.record, (".csv",))  # checked before any work
    try:
        return _play(args, record)
    finally:
        if record is not None and record.stat().st_size > 0:
            outs.commit()
            print(f"wrote {args.record} (the frames as sent)", flush=True)
        else:
            outs.discard()


def _play(args: argparse.Namespace, record) -> int:
    from ..gaits import load_gait
    from ..hardware.minissc import DryRunLink, SerialLink, describe_link
    from ..hardware.playback import PlaybackOptions, plan_playback, stream_plan
    from ..hardware.record import SentLog
    from ..hardware.streamer import Stop, VirtualClock, stop_on_signals

    rig = _rig(args)
    servos = len(rig.calibration.all_servos)  # the six, and any steering servos
    baud, rate, _ = _rate(args, servos)
    gait = load_gait(args.gait)
    options = PlaybackOptions(rate=rate, cycles=args.cycles, voltage=args.voltage,
                              speed_fraction=args.speed_fraction,
                              safe_speed=math.radians(finite("--safe-speed", args.safe_speed,
                                                             low=5.0, high=300.0)),
                              safe_pose=args.safe_pose, settle=args.settle)
    plan = plan_playback(gait, rig, options)  # refuses before anything is sent
    w = plan.check.speeds.worst
    print(f"gait {gait.name!r}: {plan.report()}")
    print(f"link: {describe_link(baud, rate, servos)}; peak servo speed {w.servo} "
          f"{math.degrees(w.speed):.0f} deg/s = {100 * w.ratio:.0f}% of the "
          f"{plan.check.speeds.model.name}'s {math.degrees(w.allowed):.0f} deg/s at "
          f"{args.voltage:g} V")
    if args.dry_run:
        try:
            print(f"dry run: nothing is sent; these {len(plan)} frames "
                  f"({len(plan) * 18} bytes) would go to {args.port or '(no port given)'}")
            print(f"{'frame':>6} {'t [s]':>9}  {'phase':<9} positions of servos "
                  f"{' '.join(str(c) for c in plan.channels)}   bytes")
            clock = VirtualClock()
            res = stream_plan(plan, DryRunLink(sys.stdout, rate, list(plan.phase)),
                              clock=clock, sleep=clock.sleep)
            print(f"dry run: {res.sent} frames, {res.sent * 18} bytes, {plan.duration:.2f} s")
        except BrokenPipeError:  # the reader (head, less) has gone: that is fine
            _quiet_stdout()
        return 0
    stop = Stop()
    with stop_on_signals(stop), SentLog(record, plan) if record else _no_log() as log:
        link = SerialLink(args.port, baud)
        print(f"streaming to {args.port}; Ctrl-C ramps to pose {args.safe_pose!r} and "
              f"stops", flush=True)
        res = stream_plan(plan, link, stop, record=log)
    if res.error is not None:
        k = int(res.sources[res.sources >= 0][-1]) if (res.sources >= 0).any() else 0
        _err(f"rollerblader servo play: connection lost after {res.sent} frames, at "
             f"{plan.frame_label(k)}: {res.error}; stream stopped")
        return 1
    if res.stopped is not None:
        k = int(res.sources[res.sources >= 0][-1]) if (res.sources >= 0).any() else 0
        how = ("stopped at once by a second signal, servos hold their last position"
               if res.hard_stopped else
               f"ramped to pose {args.safe_pose!r} in {res.abort_frames} frames "
               f"({res.abort_frames / rate:.2f} s)")
        _err(f"rollerblader servo play: {res.stopped} at {plan.frame_label(k)}; {how}; "
             f"port closed")
        return 130
    print(f"done: {res.report()}")
    return 0


@contextlib.contextmanager
def _no_log():
    yield None


# -- pose -----------------------------------------------------------------------------------
def cmd_pose(args: argparse.Namespace) -> int:
    """Run ``rollerblader servo pose``: move the servos to a named pose.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    import numpy as np

    from ..hardware.legs import LEGS
    from ..hardware.minissc import DryRunLink, SerialLink, frame
    from ..hardware.playback import pose_servo, ramp
    from ..hardware.streamer import Stop, Streamer, VirtualClock, stop_on_signals

    rig = _rig(args)
    if args.list or not args.name:
        if not args.list:
            raise ParameterError("pose", None, f"a pose name, one of {sorted(rig.poses)}")
        for name, pose in sorted(rig.poses.items()):
            print(f"{name:<10} {pose.description}")
        return 0
    pose = rig.pose(args.name)
    joints, servo, counts = pose_servo(rig, pose)
    print(f"pose {pose.name!r}: {pose.description}")
    for i, side in enumerate(LEGS):
        g, d, h = pose.task[i]
        j = np.degrees(joints[i])
        print(f"  {side:<6} gamma {math.degrees(g):+7.2f} deg  d {d:.4f} m  height {h:.4f} m"
              f"  -> alpha1 {j[0]:+7.2f}  alpha2 {j[1]:+7.2f}  alpha3 {j[2]:+7.2f} deg")
    cal = rig.calibration
    for k, s in enumerate(cal.servos):
        print(f"  servo {s.name:<7} channel {s.channel}: angle {math.degrees(servo[k]):+7.2f}"
              f" deg -> position {counts[k]:3d}")
    print(f"  bytes: {frame(cal.channels, counts).hex(' ')}")
    if not args.port and not args.dry_run:
        return 0
    if not args.from_pose and not args.jump:
        raise RollerbladerError(
            "the MiniSSC II cannot tell where the servos are: give --from POSE (the pose "
            "the robot is in now, to ramp from at the safe speed) or --jump (send it at "
            "once; the servos move at full speed)")
    baud, rate, _ = _rate(args)
    hold = finite("--hold", args.hold, low=0.0, high=600.0)
    frames = [counts[None]] * max(1, round(hold * rate))
    if args.from_pose:
        start = rig.pose(args.from_pose)
        pose_servo(rig, start)
        r = ramp(rig.leg, start.task, pose.task,
                 math.radians(finite("--safe-speed", args.safe_speed, low=5.0, high=300.0)),
                 rig.lift.clearance, f"ramp from pose {start.name!r} to {pose.name!r}")
        _, servo_frames = r.frames(rig.leg, rate)
        first = pose_servo(rig, start)[2][None]
        frames = [first, cal.to_counts(servo_frames, when="ramp")] + frames
        print(f"ramp from {start.name!r}: {r.duration:.2f} s, then hold {hold:g} s at {rate:g} Hz")
    allc = np.concatenate(frames)
    if args.dry_run:
        clock = VirtualClock()
        try:
            Streamer(DryRunLink(sys.stdout, rate), cal.channels, rate, clock=clock,
                     sleep=clock.sleep).run(allc)
            print(f"dry run: {len(allc)} frames would be sent; nothing sent")
        except BrokenPipeError:
            _quiet_stdout()
        return 0
    stop = Stop()
    with stop_on_signals(stop):
        res = Streamer(SerialLink(args.port, baud), cal.channels, rate, stop).run(allc)
    if res.error is not None:
        _err(f"rollerblader servo pose: connection lost after {res.sent} frames: {res.error}")
        return 1
    if res.stopped is not None:
        _err(f"rollerblader servo pose: {res.stopped}: stopped after {res.sent} frames; the "
             f"servos hold their last position; port closed")
        return 130
    print(f"sent pose {pose.name!r}: {res.report()}")
    return 0


# -- emulate --------------------------------------------------------------------------------
def _host_port(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ParameterError("--listen", text, "HOST:PORT with a port in 0..65535")
    return host, int(port)


def cmd_emulate(args: argparse.Namespace) -> int:
    """Run ``rollerblader servo emulate``: a MiniSSC II emulator until Ctrl-C.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    outs = Outputs()  # checked before listening; written when stopped
    csv_out = outs.add("--csv", args.csv, (".csv",), inputs=[args.calibration])
    plot_out = outs.add("--plot", args.plot, (".png", ".svg", ".pdf"))
    try:
        return _emulate(args, outs, csv_out, plot_out)
    except BaseException:
        outs.discard()
        raise


def _emulate(args: argparse.Namespace, outs, csv_out, plot_out) -> int:
    from ..hardware.calibration import Calibration
    from ..hardware.emulator import Emulator
    from ..hardware.streamer import Stop, stop_on_signals

    if args.world:
        return _world(args, outs, csv_out, plot_out)
    cal = Calibration.from_toml(args.calibration)  # names and angles in the CSV and plot
    duration = None if args.duration is None else finite("--duration", args.duration,
                                                         low=0.0, low_open=True)
    emu = Emulator(baud=args.baud)
    stop = Stop()
    with emu, stop_on_signals(stop):
        if args.listen:
            host, port = emu.listen_tcp(*_host_port(args.listen), once=args.once)
            print(f"MiniSSC II emulator listening on {host}:{port} (connect with --port "
                  f"socket://{host}:{port}); Ctrl-C to stop", flush=True)
        else:
            path = emu.open_pty()
            print(f"MiniSSC II emulator on pseudo-terminal {path} (connect with --port "
                  f"{path}); Ctrl-C to stop", flush=True)
        start = time.monotonic()
        while not stop.is_set():
            if duration is not None and time.monotonic() - start >= duration:
                break
            if args.once and emu.disconnected.is_set():
                break
            stop.event.wait(0.05)
    print(emu.report())
    if csv_out:
        emu.to_csv(csv_out, cal)
        outs.later(f"wrote {args.csv}")
    if plot_out:
        _plot_received(emu, cal, plot_out)
        outs.later(f"wrote {args.plot}")
    outs.finish()  # rename into place, then say so
    if stop.is_set():  # stopped by Ctrl-C or SIGTERM: what was received is written
        _err(f"rollerblader servo emulate: stopped by {stop.reason}")
        return 130
    return 0


def _pair(text: str, flag: str, names: str = "LEFT,RIGHT") -> tuple[float, float]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 2 or not all(math.isfinite(x) for x in v):
        raise ParameterError(flag, text, f"two numbers {names}")
    return v


def _triple(text: str, flag: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise ParameterError(flag, text, "three numbers X,Y,THETA [m, m, rad]")
    return v


def _world(args: argparse.Namespace, outs, csv_out, plot_out) -> int:
    """``servo emulate --world``: the emulator, a simulated robot and its camera."""
    from ..hardware.streamer import Stop, stop_on_signals
    from ..hardware.world import HilWorld, WorldOptions, check_loopback
    from ..model.robot import Robot
    from .tracking import CALIBRATION_EXT, _size, _write_calibration

    if args.listen:
        host, port = _host_port(args.listen)
        check_loopback(host, "--listen")
    if not 0 <= args.camera_port <= 65535:
        raise ParameterError("--camera-port", args.camera_port, "a port in 0..65535")
    truth = outs.add("--truth", args.truth, (".csv",))
    cam_out = args.camera_calibration_out
    if cam_out is not None:
        # checked with the others, but written by the command itself as soon as the camera
        # exists (servo follow reads it while the world runs) and left alone at the end
        outs.add("--camera-calibration-out", cam_out, CALIBRATION_EXT, direct=True)
    robot = Robot.from_toml(args.plant_robot) if args.plant_robot else Robot()
    options = WorldOptions(robot=robot, leg_gain=_pair(args.leg_gain, "--leg-gain"),
                           start=_triple(args.start, "--start"), fps=args.fps,
                           image_size=_size(args.size), view_width=args.view_width,
                           centre=_pair(args.centre, "--centre", "X,Y"),
                           marker_side=args.marker_side)
    duration = 600.0 if args.duration is None else finite("--duration", args.duration,
                                                          low=0.0, low_open=True,
                                                          high=86400.0)
    idle = args.idle if args.idle is not None else (1.0 if args.once else None)
    if idle is not None:
        idle = finite("--idle", idle, low=0.0, high=3600.0)
    from ..hardware.playback import Rig

    world = HilWorld(options, Rig.load(None, args.calibration), baud=args.baud)
    stop = Stop()
    with stop_on_signals(stop):
        try:
            if args.listen:
                (h, p), (ch, cp) = world.start(port, args.camera_port, host)
                print(f"MiniSSC II emulator listening on {h}:{p} (connect with --port "
                      f"socket://{h}:{p})", flush=True)
            else:
                (ch, cp) = world.start(pty=True, camera_port=args.camera_port)[1]
                print(f"MiniSSC II emulator on pseudo-terminal {world.emulator.pty_path} "
                      f"(connect with --port {world.emulator.pty_path})", flush=True)
            if cam_out is not None:
                _write_calibration(world.calibration, cam_out)
            w_, h_ = options.image_size
            print(f"camera: http://{ch}:{cp}/ (MJPEG, {options.fps:g} fps, {w_}x{h_}, "
                  f"floor {options.view_width:g} m wide centred at ({options.centre[0]:g}, "
                  f"{options.centre[1]:g}))"
                  + (f"; its calibration is in {cam_out}" if cam_out else ""), flush=True)
            print(f"world: robot at ({options.start[0]:g}, {options.start[1]:g}, "
                  f"{options.start[2]:g}), leg gains {options.leg_gain[0]:g}, "
                  f"{options.leg_gain[1]:g}; stops after {duration:g} s"
                  + (f" or {idle:g} s after the servo client has gone" if idle is not None
                     else "") + "; Ctrl-C to stop", flush=True)
            why = world.wait(duration, idle, stop.event)
        finally:
            world.close()
    print(world.emulator.report())
    print(world.report())
    cal = world.rig.calibration
    if csv_out:
        world.emulator.to_csv(csv_out, cal)
        outs.later(f"wrote {args.csv}")
    if plot_out:
        _plot_received(world.emulator, cal, plot_out)
        outs.later(f"wrote {args.plot}")
    if truth:
        world.truth_to_csv(truth)
        outs.later(f"wrote {args.truth} (the simulated robot's motion)")
    outs.finish()
    if world.error is not None:
        _err(f"rollerblader servo emulate: the world failed: {world.error}")
        return 1
    if why == "stopped":
        _err(f"rollerblader servo emulate: stopped by {stop.reason}")
        return 130
    return 0


# -- follow ---------------------------------------------------------------------------------
def cmd_follow(args: argparse.Namespace) -> int:
    """Run ``rollerblader servo follow``: follow a path on the prototype, the loop closed
    through the camera's tracker.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..control.prototype import CameraLost, Stopped
    from ..hardware.minissc import LinkError

    if (args.path is None) == (args.circle is None):
        raise ParameterError("path", args.path, "either PATH.csv or --circle R")
    code = 0
    try:
        with Outputs() as outs:
            code = _follow(args, outs)
    except Stopped as exc:
        _err(f"rollerblader servo follow: {exc}; port closed; nothing written")
        return 130
    except (CameraLost, LinkError) as exc:
        _err(f"rollerblader servo follow: {exc}; servos ramped to the safe pose; nothing "
             "written")
        return 1
    report = outs.report({"--out": "trajectory", "--plot": "figure", "--json": "summary"})
    if report:
        print(report, file=sys.stderr if outs.uses_stdout else sys.stdout)
    return code


def _follow(args: argparse.Namespace, outs) -> int:
    import json

    from .._validation import user_names
    from ..control import Circle, GaitChooser, Polyline, PurePursuit
    from ..control.prototype import CameraFeed, PrototypePlant, ServoStream, camera_source
    from ..hardware.lift import LiftProfile
    from ..hardware.minissc import SerialLink
    from ..hardware.playback import Rig
    from ..hardware.streamer import Stop, stop_on_signals
    from ..tracking.marker import DetectorOptions
    from ..tracking.tracker import TrackerOptions
    from .control import load_family
    from .tracking import _marker_from_args, _read_calibration

    inputs = [p for p in (args.path, args.calibration, args.servo_calibration, args.leg) if p]
    msg = sys.stderr if args.out == "-" or args.json == "-" else sys.stdout
    out = outs.add("--out", args.out, (".csv",), stdout=True, inputs=inputs)
    plot = outs.add("--plot", args.plot, (".png", ".svg", ".pdf"), inputs=inputs)
    jsn = outs.add("--json", args.json, (".json",), stdout=True, inputs=inputs)
    path = Circle(args.circle) if args.circle is not None else Polyline.from_csv(args.path)
    camera_source(args.camera)
    camera_cal = _read_calibration(args.calibration)
    baud, rate, _ = _rate(args)
    lift = LiftProfile() if args.clearance is None else LiftProfile(clearance=args.clearance)
    rig = Rig.load(args.leg, args.servo_calibration, lift)
    fam = load_family(args.family)
    with user_names({"step": "--step", "lookahead": "--lookahead", "cycles": "--cycles",
                     "goal_tolerance": "--goal-tolerance"}):
        law = PurePursuit(step=args.step, lookahead=args.lookahead,
                          goal_tolerance=args.goal_tolerance)
        if isinstance(args.cycles, bool) or not 1 <= args.cycles <= 10_000:
            raise ParameterError("--cycles", args.cycles, "a whole number 1..10000")
    chooser = GaitChooser(fam, max_turn=args.max_turn, grid=(0.05, args.turn_step))
    detector = DetectorOptions()
    options = TrackerOptions(marker=_marker_from_args(args), detector=detector,
                             initial_heading=math.radians(args.initial_heading))
    safe_speed = math.radians(finite("--safe-speed", args.safe_speed, low=5.0, high=300.0))
    rig.model.rated_speed(args.voltage)  # a bad voltage, before anything moves
    finite("--speed-fraction", args.speed_fraction, low=0.0, low_open=True, high=1.0)
    brake_above = finite("--brake-above", args.brake_above, low=0.0, low_open=True)
    stop = Stop()
    with stop_on_signals(stop):
        camera = CameraFeed(args.camera, camera_cal, options, args.latency)
        try:
            link = SerialLink(args.port, baud)
        except BaseException:
            camera.close()
            raise
        try:
            servos = ServoStream(link, rig, rate, stop, args.voltage, args.speed_fraction,
                                 safe_speed, args.settle)
            plant = PrototypePlant(servos, camera, fam.join.shape, model=fam.robot,
                                   measure=args.measure, timeout=args.camera_timeout,
                                   max_lost=args.max_lost, velocity=not args.no_velocity,
                                   on_lost=lambda m: print(f"warning: {m}",
                                                           file=sys.stderr, flush=True))
        except BaseException:
            link.close(flush=False)
            camera.close()
            raise
        try:
            res = _run_follow(args, chooser, plant, path, law, brake_above, msg)
        finally:
            plant.close()
    s = res.summary()
    s["prototype"] = plant.summary()
    if out:
        res.to_csv(out)
    if plot:
        res.plot(plot, fam.robot, "servo follow (measured by the camera)")
    if jsn:
        with open(jsn, "w") as f:
            json.dump(s, f, indent=1)
    print(f"followed {'the circle' if args.circle is not None else args.path} for "
          f"{s['cycles']} cycles ({s['brakes']} braking, {plant.lost_cycles} dead-reckoned):"
          f" cross-track RMS {100 * s['cross_track_rms']:.2f} cm, max "
          f"{100 * s['cross_track_max']:.2f} cm, last {100 * s['cross_track_last']:.2f} cm"
          + ("" if args.circle is not None else
             f"; {'reached the end' if s['reached'] else 'did not reach the end'}"),
          file=msg)
    print(f"servos: {plant.servos.frames_sent()} frames sent; ramped to the safe pose",
          file=msg)
    return 0


def _run_follow(args, chooser, plant, path, law, brake_above, msg):
    """Warm the family's gaits, ramp in, follow."""
    from .._progress import progress_bar
    from ..control import follow_path

    bars = []  # made at the first gait, when their number is known

    def made(i: int, k: int) -> None:
        if not bars:
            bars.append(progress_bar(k, f"making the family's gaits for forward "
                                        f"{law.step:g} m", "gait", show=None, delay=0.0))
        bars[0].update(1)

    try:
        n = chooser.warm(chooser.clip(law.step, 0.0)[0], made)
    finally:
        for bar in bars:
            bar.close()
    print(f"made {n} gaits (turns every {args.turn_step:g} rad up to {args.max_turn:g}) "
          "before the robot moves", file=sys.stderr, flush=True)
    print(f"streaming to {args.port} at {plant.servos.rate:g} Hz, camera {args.camera}; "
          "ramping "
          f"to the join shape; Ctrl-C ramps to the safe pose and stops",
          file=msg, flush=True)
    st = plant.open()
    print(f"start: marker at ({st.pose[0]:+.3f} m, {st.pose[1]:+.3f} m, "
          f"{st.pose[2]:+.3f} rad)", file=msg, flush=True)

    def on_cycle(k, pose, dx, dth):
        what = "brake" if math.isnan(dx) else f"dx {dx:+.2f} m, dtheta {dth:+.2f} rad"
        v = plant.state.velocity
        vel = ("velocity not measured" if v is None else
               f"velocity ({v[0]:+.3f} m/s, {v[1]:+.3f} m/s, {v[2]:+.3f} rad/s)")
        print(f"cycle {k + 1}: {what}; measured ({pose[0]:+.3f} m, {pose[1]:+.3f} m, "
              f"{pose[2]:+.3f} rad), {vel}, cross-track "
              f"{100 * path.project(pose[0], pose[1]).cross_track:+.1f} cm",
              file=msg, flush=True)

    return follow_path(path, chooser, plant, cycles=args.cycles, law=law,
                       on_cycle=on_cycle, brake_above=brake_above)


def _plot_received(emu, cal, path: str) -> None:
    from ..hardware.plots import received_figure, save_figure

    recs = emu.snapshot()
    t0 = recs[0].t if recs else 0.0
    ts, angles, names = [], [], []
    for s in cal.servos:
        t, pos = emu.series(s.channel)
        ts.append(t - t0)
        angles.append(s.angle(pos))
        names.append(f"{s.name} (ch {s.channel})")
    save_figure(received_figure(ts, angles, tuple(names)), path)


# -- check ----------------------------------------------------------------------------------
def cmd_check(args: argparse.Namespace) -> int:
    """Run ``rollerblader servo check``: the gait's reach, servo speeds and loads on the prototype.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    with Outputs() as outs:  # the plot checked before the work; not left on an error
        return _check(args, outs, outs.add("--plot", args.plot, (".png", ".svg", ".pdf"),
                                           inputs=[args.gait, args.leg, args.calibration]))


def _check(args: argparse.Namespace, outs, plot) -> int:
    from ..gaits import load_gait
    from ..hardware.loads import gait_loads, parse_spring, spring_advice
    from ..hardware.minissc import describe_link
    from ..hardware.playback import check_gait

    args.cycles = _whole_cycles(args.cycles)
    springs = [parse_spring(text) for text in args.spring]
    baud, rate, _ = _rate(args)
    rig = _rig(args)
    gait = load_gait(args.gait)
    check = check_gait(gait, rig, args.cycles, args.voltage, args.speed_fraction)
    print(f"gait {gait.name!r}: period {gait.period:g} s, duty factors "
          f"{gait.duty_factors[0]:.2f} / {gait.duty_factors[1]:.2f}, lift "
          f"{rig.lift.clearance:g} m; leg from {args.leg or 'the default leg file'}, "
          f"calibration {rig.calibration.source}")
    print("reach: every pose within the links, joint limits and servo limits")
    print(check.reach_table())
    print(check.speeds.table())
    bare = loads = gait_loads(check.series, rig.leg)
    print(loads.report(args.voltage, what=f"gait {gait.name!r}").table())
    if springs:
        loads = loads.with_springs(*springs)
        print(loads.report(args.voltage, what=f"gait {gait.name!r}").table())
    print("gravity-assist springs alone (minimax fit, stiffness >= 0; docs/servo-model.md):")
    print("\n".join(spring_advice(bare)))
    print(f"link: {describe_link(baud, rate)}")
    if plot:
        from ..hardware.plots import check_figure, save_figure

        save_figure(check_figure(check, loads=loads), plot)
        outs.later(f"wrote {args.plot}")
    refusal = check.speeds.refusal()
    if refusal:
        print(f"REFUSED: {refusal}")
        return 1
    w = check.speeds.worst
    print(f"OK: playable; the fastest servo ({w.servo}) needs {100 * w.ratio:.0f}% of its "
          f"allowed speed")
    return 0
