"""``rollerblader synthesize`` and ``synthesize-family``: ask for a motion, get a gait."""

from __future__ import annotations

import argparse
import json
import sys

from .._io import Outputs, dumps_toml
from .._validation import ParameterError, user_names

GAIT_EXT = (".toml",)
JSON_EXT = (".json",)
PLOT_EXT = (".png", ".svg", ".pdf")
FAMILY_NAMES = ("type2", "type1", "mixed")
COST_NAMES = ("energy", "servo-speed", "path-length", "robust")
# The API's field names -> the flags that set them
FLAGS = {"target": "--target", "target.dx": "--target (DX)", "target.dy": "--target (DY)",
         "target.dtheta": "--target (DTHETA)", "target.from_rest": "--from-rest",
         "order": "--order", "period": "--period", "tolerance": "--tolerance",
         "family": "--family", "cost": "--cost", "join": "--join",
         **{f"join.{n}": "--join" for n in ("gamma1", "d1", "gamma2", "d2")}}


def _common(p: argparse.ArgumentParser, workers: int | None, order: int = 1) -> None:
    p.add_argument("--family", choices=FAMILY_NAMES, default="type2",
                   help="type2: both blades down, gamma and d Fourier series (K = --order); "
                   "type1: PUSH/COAST/RETURN legs; mixed: a skating left leg and a Type I "
                   "right leg")
    p.add_argument("--order", type=int, default=order, metavar="K",
                   help="Fourier order of a type2 gait, 1..6 (1: the paper's Eq. 18)")
    p.add_argument("--period", type=float, default=1.0, metavar="T",
                   help="the gait's period [s], 0.05..60")
    p.add_argument("--from-rest", type=int, metavar="N",
                   help="the first N cycles from rest must move the robot by the target "
                   "repeated N times (default: the periodic regime must move it by the "
                   "target every cycle)")
    p.add_argument("--cost", choices=COST_NAMES, default="energy",
                   help="what to minimise among the gaits that reach the target: the shape "
                   "actuators' work per cycle, the peak servo speed, the servos' travel, or "
                   "(robust) how much a leg 10%% weak changes the motion")
    p.add_argument("--seed", type=int, default=0, help="seed of the extra random starting "
                   "points (same seed, same gait)")
    p.add_argument("--tolerance", type=float, default=1e-3,
                   help="largest accepted relative error of the displacement")
    p.add_argument("--robot", metavar="FILE", help="robot parameters (TOML) (default: the "
                   "reference robot)")
    p.add_argument("--voltage", type=float, default=4.8,
                   help="servo supply [V] at which the rated speed limits the gait, 4.8..6.0")
    p.add_argument("--budget", default="1500", metavar="N",
                   help="simulations each search may run, cost stage included, 50..1000000 "
                   "(a count, not seconds: the same command and --seed give the same gait on "
                   "any machine and load)")
    p.add_argument("--workers", type=int, default=workers, metavar="N",
                   help="worker processes (1: this process)"
                   + (" (default: one per core)" if workers is None else ""))


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``synthesize`` and ``synthesize-family`` to the ``rollerblader`` command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    p = sub.add_parser(
        "synthesize", help="find a gait that moves the robot by a target per cycle",
        description="Search a gait family for a gait that moves the robot by DX forward, "
                    "DY left [m] and DTHETA [rad] per cycle (body frame at the cycle's "
                    "start, as the summary's 'periodic' reports it), within the prototype's "
                    "reach and servo speed, with the exact simulator in the loop "
                    "(docs/synthesis.md). Writes the gait file and prints a report.")
    p.add_argument("--target", required=True, metavar="DX,DY,DTHETA",
                   help="displacement per cycle [m, m, rad], e.g. 0.3,0,0")
    _common(p, 1)
    p.add_argument("--join", metavar="G1,D1,G2,D2",
                   help="make every cycle begin and end at this shape [rad, m, rad, m] with "
                   "the legs momentarily still, so that gaits with the same join can follow "
                   "one another (type2; use --order 2 or more) (default: none)")
    p.add_argument("--out", metavar="GAIT.toml", help="write the gait file (default: none)")
    p.add_argument("--json", metavar="FILE", help="write the report as JSON (.json, or - for "
                   "standard output) (default: none)")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="write a figure of the gait's path "
                   "over a few cycles against the target's poses (default: none)")
    p.set_defaults(func=cmd_synthesize)

    p = sub.add_parser(
        "synthesize-family", help="synthesise gaits over a grid of targets (for control)",
        description="Synthesise a gait for every target of a grid (on the Dask sweep engine, "
                    "in waves outward from the grid's middle, each gait starting from a "
                    "solved neighbour) and store them with what they achieve, so that a "
                    "controller can look up and interpolate a gait for a commanded motion "
                    "per cycle (docs/synthesis.md).")
    p.add_argument("--grid", required=True, metavar="DX=A:B:N,DTHETA=A:B:N",
                   help="the targets: per axis (DX, DY, DTHETA) START:STOP:NUM or one VALUE; "
                   "axes not given are 0")
    p.add_argument("--out", required=True, metavar="FAMILY/",
                   help="a new (or empty) folder for family.json, members.csv, gaits/")
    _common(p, None, order=2)
    p.add_argument("--join", metavar="G1,D1,G2,D2", default="0.35,0.345,-0.35,0.345",
                   help="the shape every member begins and ends its cycles at, legs still, "
                   "so that a controller can switch members at cycle boundaries (type2)")
    p.add_argument("--no-join", action="store_true",
                   help="members free at their boundaries (not switchable); the default for "
                   "type1 and mixed families")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on an existing Dask scheduler (default: a local cluster)")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="write a figure of the targets "
                   "against what the members achieve (default: none)")
    p.set_defaults(func=cmd_synthesize_family)


def _robot(path):
    from ..model.robot import Robot

    return Robot.from_toml(path) if path else Robot()


def _limits(voltage: float):
    from ..synthesis import Limits

    try:
        return Limits(voltage=voltage)
    except ParameterError as exc:
        raise exc.renamed("--voltage") from None


def _budget(text: str) -> int:
    from ..synthesis.search import check_budget

    try:
        value = int(text)
    except ValueError:
        value = text
    return check_budget(value, "--budget")


def _join(text: str | None):
    from ..synthesis import Join

    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError("--join", text, "four numbers G1,D1,G2,D2 [rad, m, rad, m]"
                             ) from None
    if len(values) != 4:
        raise ParameterError("--join", text, "four numbers G1,D1,G2,D2 [rad, m, rad, m]")
    return Join(values)


def cmd_synthesize(args) -> int:
    """Run ``rollerblader synthesize``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..synthesis import Target, UnreachableTarget, family, synthesize

    if args.workers < 1:
        raise ParameterError("--workers", args.workers, "a whole number >= 1")
    budget = _budget(args.budget)
    with Outputs() as outs:
        inputs = [args.robot] if args.robot else []
        gait_path = outs.add("--out", args.out, GAIT_EXT, inputs=inputs)
        jsn = outs.add("--json", args.json, JSON_EXT, stdout=True, inputs=inputs)
        plot = outs.add("--plot", args.plot, PLOT_EXT, inputs=inputs)
        robot = _robot(args.robot)
        limits = _limits(args.voltage)
        with user_names(FLAGS):
            target = Target.parse(args.target, args.from_rest)
            fam = family(args.family, order=args.order, period=args.period)
            msg = sys.stderr

            def say(line: str) -> None:
                print("  " + line, file=msg, flush=True)

            print(f"synthesize: {fam.name} gait, {fam.size} parameters", file=msg,
                  flush=True)
            try:
                res = synthesize(target, fam, robot=robot, cost=args.cost, limits=limits,
                                 seed=args.seed, tolerance=args.tolerance,
                                 workers=args.workers, progress=say, join=_join(args.join),
                                 budget=budget)
            except UnreachableTarget as exc:
                print(f"rollerblader synthesize: {exc}", file=sys.stderr)
                outs.discard()
                return 1
        if gait_path:
            header = "".join(f"# {line}\n" for line in res.report(timing=False).splitlines())
            with open(gait_path, "w") as f:
                f.write("# written by rollerblader synthesize\n" + header
                        + dumps_toml(res.gait.to_dict()))
        if jsn:
            with open(jsn, "w") as f:
                json.dump(res.to_dict(), f, indent=1, allow_nan=False)
        if plot:
            from ..synthesis.plots import plot_synthesis

            plot_synthesis(res, robot, plot)
    out = sys.stderr if outs.uses_stdout else sys.stdout
    print(res.report(), file=out)
    report = outs.report({"--out": "gait", "--json": "report", "--plot": "figure"})
    if report:
        print(report, file=out)
    return 0


def cmd_synthesize_family(args) -> int:
    """Run ``rollerblader synthesize-family``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from pathlib import Path

    from ..synthesis import family
    from ..synthesis.gait_family import parse_grid, synthesize_family

    if args.workers is not None and args.workers < 1:
        raise ParameterError("--workers", args.workers, "a whole number >= 1")
    budget = _budget(args.budget)
    out = Path(args.out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ParameterError("--out", args.out, "a new or empty folder")
    if not out.resolve().parent.is_dir():
        raise ParameterError("--out", args.out, "a folder whose parent exists")
    with Outputs() as outs:
        plot = outs.add("--plot", args.plot, PLOT_EXT, inputs=[args.robot] if args.robot
                        else [])
        robot = _robot(args.robot)
        limits = _limits(args.voltage)
        with user_names({**FLAGS, "grid": "--grid"}):
            axes = parse_grid(args.grid)
            fam = family(args.family, order=args.order, period=args.period)
            if args.from_rest is not None:
                from ..synthesis import Target

                Target(1.0, 0.0, 0.0, from_rest=args.from_rest)  # checks --from-rest
            join = None if args.no_join or fam.name != "type2" else _join(args.join)
            result = synthesize_family(fam, axes, robot=robot, cost=args.cost, join=join,
                                       from_rest=args.from_rest, limits=limits,
                                       tolerance=args.tolerance, seed=args.seed,
                                       workers=args.workers, scheduler=args.scheduler,
                                       budget=budget,
                                       # a bar on a terminal, plain lines in a log
                                       progress=None)
        result.save(out)
        if plot:
            from ..synthesis.plots import plot_family

            plot_family(result, plot)
    n, ok = len(result.members), result.reached
    sims = sum(m.simulations for m in result.members)
    print(f"{fam.name} family: {ok} of {n} targets reached ({sims} simulations); wrote "
          f"{out}/family.json, members.csv and {ok} gait files")
    for m in result.members:
        if m.x is None:
            t, a = m.target, m.achieved
            print(f"  unreachable: target ({t[0]:g}, {t[1]:g}, {t[2]:g}); closest "
                  f"({a[0]:.4f}, {a[1]:.4f}, {a[2]:.4f})")
    report = outs.report({"--plot": "figure"})
    if report:
        print(report)
    return 0
