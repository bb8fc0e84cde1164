"""``rollerblader plan``, ``follow`` and ``teleop``: going somewhere with a gait family."""

from __future__ import annotations

import argparse
import json
import sys

from .._io import Outputs
from .._validation import ParameterError, user_names

CSV_EXT = (".csv",)
JSON_EXT = (".json",)
PLOT_EXT = (".png", ".svg", ".pdf")
TOML_EXT = (".toml",)


def _family_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--family", metavar="FAMILY/", help="a joined gait family from "
                   "synthesize-family (default: the shipped type2 family, dx 0..0.3 m and "
                   "dtheta -0.5..0.5 rad per cycle, robust to a weak leg)")


def _plant_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plant-robot", metavar="FILE", help="robot file of the simulated "
                   "robot, which may differ from the controller's model (the family's "
                   "robot) (default: the model)")
    p.add_argument("--leg-gain", metavar="LEFT,RIGHT", default="1,1",
                   help="scale each leg's stroke as a weak (below 1) motor would, each in "
                   "(0, 2]")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``plan``, ``follow`` and ``teleop`` to the ``rollerblader`` command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    p = sub.add_parser("plan", help="a gait sequence from rest to rest at a goal",
                       description="Plan a gait sequence that takes the robot from rest at "
                       "--from to rest at --to with a joined family's gaits (turn in place, "
                       "straight, turn), write it as a sequence file that simulate and "
                       "servo play read, simulate it and report the gap (docs/control.md).")
    p.add_argument("--to", required=True, metavar="X,Y,THETA", help="the goal [m, m, rad]")
    p.add_argument("--from", dest="start", default="0,0,0", metavar="X,Y,THETA",
                   help="where the robot stands at rest [m, m, rad]")
    _family_arg(p)
    p.add_argument("--out", required=True, metavar="PLAN.toml", help="the sequence file")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="the planned path with the robot "
                   "drawn per cycle (default: none)")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("follow", help="closed-loop path following in simulation",
                       description="Follow a path: at each cycle boundary measure the pose, "
                       "pick the next cycle's gait from a family (pure pursuit per cycle) "
                       "and run it on a simulated robot that may differ from the model "
                       "(docs/control.md).")
    p.add_argument("path", nargs="?", metavar="PATH.csv", help="waypoints, a CSV with "
                   "header x,y [m] (or --circle)")
    p.add_argument("--circle", type=float, metavar="R", help="follow a circle of radius R "
                   "[m] through the start, counter-clockwise (R < 0: clockwise)")
    _family_arg(p)
    _plant_args(p)
    p.add_argument("--from", dest="start", default="0,0,0", metavar="X,Y,THETA",
                   help="the robot's start, at rest [m, m, rad]")
    p.add_argument("--cycles", type=int, default=60, help="most cycles to run (an open "
                   "path stops at its end)")
    p.add_argument("--step", type=float, default=0.15, help="forward motion per cycle asked "
                   "for [m]")
    p.add_argument("--lookahead", type=float, default=0.4, help="how far along the path to "
                   "aim [m]")
    p.add_argument("--out", metavar="CSV", help="the trajectory (the usual columns) "
                   "(default: none)")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="path, robot and cross-track error "
                   "(default: none)")
    p.add_argument("--json", metavar="FILE", help="the summary as JSON (.json or -) "
                   "(default: none)")
    p.set_defaults(func=cmd_follow)

    p = sub.add_parser("teleop", help="drive the simulated robot with velocity commands",
                       description="Teleoperation: a command (forward speed v, turn rate "
                       "omega) mapped to a family's gaits at cycle boundaries; coast when "
                       "released, brake on request. --script reads t,v,omega[,key] from a "
                       "CSV; without it the keyboard drives (arrows: speed and turn, space: "
                       "brake, c: coast, q: quit; no key for 1.5 s: coast) with a live view.")
    p.add_argument("--script", metavar="COMMANDS.csv", help="commands t,v,omega[,key] "
                   "(key: drive, coast, brake) instead of the keyboard")
    _family_arg(p)
    _plant_args(p)
    p.add_argument("--duration", type=float, metavar="S", help="how long [s] (default: to "
                   "the script's last command plus 3 cycles; the keyboard: until q)")
    p.add_argument("--out", metavar="CSV", help="the trajectory (default: none)")
    p.add_argument("--json", metavar="FILE", help="per-cycle commands and achieved "
                   "velocities as JSON (.json or -) (default: none)")
    p.add_argument("--port", metavar="URL", help="also drive the servos (a MiniSSC II: "
                   "/dev/ttyUSB0, socket://HOST:PORT for the emulator), ramping from and to "
                   "the safe pose as servo play does: at the keyboard each cycle's gait is "
                   "streamed live as it is chosen; with --script the run's gaits are played "
                   "after the simulation (default: simulation only)")
    p.add_argument("--baud", type=int, default=9600, help="the link's speed (9600 or 2400)")
    p.set_defaults(func=cmd_teleop)


def _triple(text: str, flag: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 3:
        raise ParameterError(flag, text, "three numbers X,Y,THETA [m, m, rad]")
    return v


def _pair(text: str, flag: str) -> tuple[float, float]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 2:
        raise ParameterError(flag, text, "two numbers LEFT,RIGHT")
    return v


def load_family(path: str | None):
    """The family at ``path``, or the shipped one.

    Parameters
    ----------
    path : str or None
        A synthesize-family folder.
    """
    from ..control.defaults import default_family
    from ..synthesis.gait_family import GaitFamily

    return default_family() if path is None else GaitFamily.load(path)


def _plant(args, start=None):
    import numpy as np

    from ..control import PlantState, SimulatedPlant
    from ..model.robot import Robot

    robot = Robot.from_toml(args.plant_robot) if args.plant_robot else None
    gains = _pair(args.leg_gain, "--leg-gain")
    state = None if start is None else PlantState(0.0, np.array(start), np.zeros(3))
    return SimulatedPlant(robot=robot or Robot(), leg_gain=gains, start=state)


def cmd_plan(args) -> int:
    """Run ``rollerblader plan``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    import numpy as np

    from ..control.plan import plan_motion, relative
    from ..simulation import simulate

    with Outputs() as outs:
        out = outs.add("--out", args.out, TOML_EXT)
        plot = outs.add("--plot", args.plot, PLOT_EXT)
        fam = load_family(args.family)
        goal, start = _triple(args.to, "--to"), _triple(args.start, "--from")
        # the solve has no steps to count (and can take minutes the first time): say so
        # before it, and how long it took after
        import time

        print(f"plan: solving a sequence of the family's gaits to ({goal[0]:g} m, "
              f"{goal[1]:g} m, {goal[2]:g} rad)...", file=sys.stderr, flush=True)
        wall = time.monotonic()
        plan = plan_motion(goal, fam, start)
        gait = plan.sequence()
        run = simulate(fam.robot, gait, cycles=1, rate=50.0)
        print(f"plan: solved and simulated in {time.monotonic() - wall:.1f} s",
              file=sys.stderr, flush=True)
        want = relative(np.array(start), np.array(goal))
        gap = run.q[-1, :3] - want
        plan.save(out)
        if plot:
            from ..control.plots import plot_plan

            plot_plan(plan, run, plot)
    speed = float(np.abs(run.cycle_xi[-1]).max())
    print(f"{plan.description}: {plan.cycles} cycles, {gait.period:g} s")
    print(f"simulated from rest: ends at ({run.q[-1, 0]:+.6f} m, {run.q[-1, 1]:+.6f} m, "
          f"{run.q[-1, 2]:+.6f} rad) relative to the start; gap ({gap[0]:+.2e} m, "
          f"{gap[1]:+.2e} m, {gap[2]:+.2e} rad); at rest (largest body velocity "
          f"{speed:.1e})")
    print(outs.report({"--out": "plan", "--plot": "figure"}))
    return 0


def cmd_follow(args) -> int:
    """Run ``rollerblader follow``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    import numpy as np

    from ..control import Circle, GaitChooser, Polyline, PurePursuit, follow_path

    if (args.path is None) == (args.circle is None):
        raise ParameterError("path", args.path, "either PATH.csv or --circle R")
    with Outputs() as outs:
        inputs = [p for p in (args.path, args.plant_robot) if p]
        out = outs.add("--out", args.out, CSV_EXT, stdout=True, inputs=inputs)
        plot = outs.add("--plot", args.plot, PLOT_EXT, inputs=inputs)
        jsn = outs.add("--json", args.json, JSON_EXT, stdout=True, inputs=inputs)
        path = Circle(args.circle) if args.circle is not None else Polyline.from_csv(args.path)
        fam = load_family(args.family)
        start = _triple(args.start, "--from")
        with user_names({"step": "--step", "lookahead": "--lookahead", "cycles": "--cycles"}):
            law = PurePursuit(step=args.step, lookahead=args.lookahead)
            plant = _plant(args, np.array(start))
            res = follow_path(path, GaitChooser(fam), plant, cycles=args.cycles, law=law,
                              progress=None)
        if out:
            res.to_csv(out)
        if plot:
            res.plot(plot, plant.robot)
        if jsn:
            with open(jsn, "w") as f:
                json.dump(res.summary(), f, indent=1)
    s = res.summary()
    msg = sys.stderr if outs.uses_stdout else sys.stdout
    print(f"followed {'the circle' if args.circle is not None else args.path} for "
          f"{s['cycles']} cycles ({s['brakes']} braking): cross-track RMS "
          f"{100 * s['cross_track_rms']:.2f} cm, max {100 * s['cross_track_max']:.2f} cm, "
          f"last {100 * s['cross_track_last']:.2f} cm"
          + ("" if args.circle is not None else
             f"; {'reached the end' if s['reached'] else 'did not reach the end'}"),
          file=msg)
    report = outs.report({"--out": "trajectory", "--plot": "figure", "--json": "summary"})
    if report:
        print(report, file=msg)
    return 0


def _play_on_servos(res, port: str, baud: int, msg) -> int:
    """Stream the teleoperated run's gaits to the servos (``servo play``'s plan and
    streamer: checked before anything is sent, ramps from and to the safe pose)."""
    from ..hardware.minissc import SerialLink, check_baud, check_link, default_rate
    from ..hardware.playback import PlaybackOptions, Rig, plan_playback, stream_plan
    from ..hardware.streamer import Stop, stop_on_signals

    baud = check_baud(baud)
    rate = default_rate(baud)
    check_link(baud, rate)
    plan = plan_playback(res.sequence(), Rig(), PlaybackOptions(rate=rate, cycles=1))
    print(f"servos: {plan.report()}", file=msg, flush=True)
    stop = Stop()
    with stop_on_signals(stop):
        out = stream_plan(plan, SerialLink(port, baud), stop)
    if out.error is not None:
        print(f"rollerblader teleop: connection to {port} lost after {out.sent} frames: "
              f"{out.error}", file=sys.stderr)
        return 1
    if out.stopped is not None:
        print(f"rollerblader teleop: {out.stopped}; servos ramped to the safe pose",
              file=sys.stderr)
        return 130
    print(f"servos: {out.report()}", file=msg)
    return 0


def _keyboard_live(chooser, plant, fam, args):
    """The keyboard drives the simulation and, cycle by cycle as each gait is chosen, the
    servos; returns the run and the streamer's own counts of the frames it sent and
    skipped (late on a loaded machine), ramps included (raises Stopped or LinkError after
    ramping out)."""
    from ..control.prototype import MirroredPlant, ServoStream
    from ..hardware.minissc import SerialLink, check_baud, check_link, default_rate
    from ..hardware.playback import Rig
    from ..hardware.streamer import Stop, stop_on_signals
    from .keyboard import drive_with_keyboard

    baud = check_baud(args.baud)
    rate = default_rate(baud)
    check_link(baud, rate)
    stop = Stop()
    with stop_on_signals(stop):
        servos = ServoStream(SerialLink(args.port, baud), Rig(), rate, stop)
        mirrored = MirroredPlant(plant, servos, fam.join.shape)
        try:
            res = drive_with_keyboard(chooser, mirrored, args.duration)
        finally:
            mirrored.close()
    return res, {"frames_sent": servos.frames_sent(), "frames_skipped": servos.skipped}


def cmd_teleop(args) -> int:
    """Run ``rollerblader teleop``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..control.prototype import Stopped
    from ..hardware.minissc import LinkError

    try:
        return _teleop(args)
    except Stopped as exc:
        print(f"rollerblader teleop: {exc}; port closed; nothing written", file=sys.stderr)
        return 130
    except LinkError as exc:
        print(f"rollerblader teleop: {exc}; nothing written", file=sys.stderr)
        return 1


def _teleop(args) -> int:
    from ..control import GaitChooser
    from ..control.teleop import read_script, teleoperate

    with Outputs() as outs:
        inputs = [p for p in (args.script, args.plant_robot) if p]
        out = outs.add("--out", args.out, CSV_EXT, stdout=True, inputs=inputs)
        jsn = outs.add("--json", args.json, JSON_EXT, stdout=True, inputs=inputs)
        if not args.script:  # the keyboard drives: refused at once without a terminal
            from .keyboard import require_terminal

            require_terminal()
        fam = load_family(args.family)
        chooser = GaitChooser(fam)
        plant = _plant(args)
        streamed = None  # the servos' frame counts, when the keyboard drove them live
        if args.script:
            script = read_script(args.script)
            duration = args.duration if args.duration is not None else \
                script[-1].t + 3 * chooser.period
            import math

            from .._progress import progress_bar

            total = max(1, math.ceil(duration / chooser.period - 1e-9))
            with user_names({"duration": "--duration"}), \
                    progress_bar(total, "teleop", "cycle", show=None) as bar:
                res = teleoperate(script, chooser, plant, duration=duration,
                                  on_cycle=lambda *_: bar.update(1))
        elif args.port:
            res, streamed = _keyboard_live(chooser, plant, fam, args)
        else:
            from .keyboard import drive_with_keyboard

            res = drive_with_keyboard(chooser, plant, args.duration)
        if out:
            res.trajectory.to_csv(out)
        summary = res.summary()
        if streamed is not None:
            summary["servos"] = streamed
        if jsn:
            with open(jsn, "w") as f:
                json.dump(summary, f, indent=1)
    msg = sys.stderr if outs.uses_stdout else sys.stdout
    s = summary
    fp = s["final_pose"]
    print(f"teleop: {s['cycles']} cycles, ends at ({fp['x']:+.3f} m, {fp['y']:+.3f} m, "
          f"{fp['theta']:+.3f} rad)", file=msg)
    if args.port and args.script and res.gaits:
        code = _play_on_servos(res, args.port, args.baud, msg)
        if code:
            return code
    report = outs.report({"--out": "trajectory", "--json": "summary"})
    if report:
        print(report, file=msg)
    return 0
