"""``rollerblader fit``: fit the plant's parameters to a tracked experiment."""

from __future__ import annotations

import argparse
import json
import sys

from .._io import Outputs
from .._validation import ParameterError, read_toml

PLOT_EXT = (".png", ".svg", ".pdf")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``fit`` to the ``rollerblader`` command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    p = sub.add_parser(
        "fit", help="fit servo lag, leg gains, masses ... to a tracked experiment",
        description="Fit the chosen parameters of the plant (the robot, and the servos "
                    "through which the gait is commanded) to a tracked experiment, by "
                    "least squares on the path and heading aligned as `compare` aligns "
                    "them. Prints the values with standard uncertainties, what the data "
                    "cannot determine, and the RMS gap before and after (docs/fitting.md). "
                    "Every output is checked before the fit and all are written at the "
                    "end, or none if anything fails.")
    p.add_argument("experiment", metavar="EXPERIMENT.csv", help="the tracked run (from "
                   "`track`, or any t,x,y,theta file)")
    p.add_argument("--gait", required=True, metavar="GAIT", help="the commanded gait: a "
                   "built-in name or a gait .toml file")
    params = p.add_argument("--params", default="lag,leg_gain", metavar="NAMES",
                            help="comma-separated parameters to fit (default lag,leg_gain)")
    p.add_argument("--robot", metavar="FILE", help="the robot as known (TOML) (default: "
                   "the reference robot)")
    p.add_argument("--servo-model", metavar="FILE", help="the servo model as known: the "
                   "[servos] table of a TOML file (rate limit, space; lag and leg_gain "
                   "replace its tau and gain) (default: ideal servos)")
    p.add_argument("--align", choices=("best", "start"), default="best",
                   help="best: the experiment's pose fitted over the whole run; start: "
                        "over its start, as `compare` (default best)")
    p.add_argument("--time-offset", type=float, metavar="S", help="known offset "
                   "(experiment time + S = simulation time) (default: fitted, starting "
                   "from compare's estimate)")
    p.add_argument("--no-branch", action="store_true", help="keep the experiment's "
                   "90-degree heading branch as it is (default: chosen as compare does)")
    p.add_argument("--cycles", type=float, metavar="N", help="gait cycles per simulation, "
                   "in (0, 10000] (default: enough to cover the experiment)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="output rate of each simulation, in [10, 10000] (default 100)")
    p.add_argument("--max-iterations", type=int, default=50, metavar="N",
                   help="most residual evaluations of the optimiser, in 1 .. 1000 "
                        "(default 50)")
    p.add_argument("--out", metavar="FITTED.toml", help="write the fitted robot file: "
                   "[robot] and [servos], for simulate --robot FITTED.toml --servo-model "
                   "FITTED.toml (default: none)")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="write the tracked run against "
                   "the simulation before and after the fit (default: none)")
    p.add_argument("--json", metavar="FILE", help="write every number as JSON (.json) "
                   "(default: none)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar "
                   "(default: a bar on a terminal, plain lines in a log)")
    p.set_defaults(func=cmd_fit)
    _name_the_parameters_when_used(p, params)


def _name_the_parameters_when_used(parser: argparse.ArgumentParser,
                                   params: argparse.Action) -> None:
    """The --params help lists every parameter with its unit, from the fitting package,
    which is slow to import (SciPy, the tracking comparison, Matplotlib): it is read when
    ``fit`` itself is parsed (``fit -h`` included), not for every other command, so that
    ``rollerblader --help`` and ``--version`` start fast."""
    parse = parser.parse_known_args

    def parse_known_args(args=None, namespace=None):
        from ..fitting.parameters import PARAMETERS

        known = ", ".join(f"{n} [{e.unit}]" for n, e in PARAMETERS.items())
        params.help = f"comma-separated parameters to fit, from: {known} (default " \
                      "lag,leg_gain)"
        return parse(args, namespace)

    parser.parse_known_args = parse_known_args


def cmd_fit(args: argparse.Namespace) -> int:
    """Run ``rollerblader fit``: fit the plant to an experiment and write its outputs.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..fitting.parameters import get_parameters

    get_parameters(args.params, "--params")   # a bad name fails before any work
    with Outputs() as outs:
        inputs = [args.experiment, args.robot, args.servo_model, args.gait]
        out = outs.add("--out", args.out, (".toml",), inputs=inputs)
        plot = outs.add("--plot", args.plot, PLOT_EXT, inputs=inputs)
        jsn = outs.add("--json", args.json, (".json",), inputs=inputs)
        from ..gaits import load_gait
        from ..hardware.servo_model import ServoDynamics
        from ..model.robot import Robot
        from ..tracking.experiment import read_experiment

        robot = Robot.from_toml(args.robot) if args.robot else Robot()
        servos = None
        if args.servo_model:
            if "servos" not in read_toml(args.servo_model, "servo model"):
                raise ParameterError("--servo-model", args.servo_model,
                                     "a TOML file with a [servos] table (docs/servo-model.md)")
            servos = ServoDynamics.from_toml(args.servo_model)
        gait = load_gait(args.gait)
        exp = read_experiment(args.experiment)
        from ..fitting import fit, fit_figure

        result = fit(exp, gait, robot, args.params, servos=servos, cycles=args.cycles,
                     rate=args.rate, align=args.align, time_offset=args.time_offset,
                     branch=not args.no_branch, max_iterations=args.max_iterations,
                     progress=False if args.no_progress else None)
        if out:
            result.write_toml(out)
            outs.later(f"wrote {args.out} (simulate {args.gait} --robot {args.out} "
                       f"--servo-model {args.out} --cycles {result.cycles:.6g} reproduces "
                       "the fitted run)")
        if plot:
            from ..analysis.plots import save_figure

            save_figure(fit_figure(result), plot)
            outs.later(f"wrote {args.plot}")
        if jsn:
            from .._io import write_text_atomic

            write_text_atomic(jsn, json.dumps(result.to_dict(), indent=2, allow_nan=False)
                              + "\n")
            outs.later(f"wrote {args.json}")
        print(result.report(), file=sys.stdout)
    return 0
