"""``rollerblader simulate``, ``rollerblader gaits`` and ``rollerblader equations``."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys

from .._io import Outputs
from .._validation import ParameterError, read_toml, user_names
from ..modes import MODES

CSV_EXT = (".csv",)
JSON_EXT = (".json",)
PLOT_EXT = (".png", ".svg", ".pdf")
ANIM_EXT = (".gif", ".mp4")

# The API's names of simulate()'s inputs -> the flags that set them: the API checks the
# values (one set of limits, in one place) and the CLI only renames its errors.
SIMULATE_FLAGS = {
    "cycles": "--cycles",
    "rate": "--rate",
    "formulation": "--formulation",
    "plant": "--plant",
    "initial_velocity": "--initial-velocity",
    "initial_velocity.xi_x": "--initial-velocity",
    "initial_velocity.xi_y": "--initial-velocity",
    "initial_velocity.xi_theta": "--initial-velocity",
    "options.rtol": "--rtol",
}


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``simulate``, ``gaits`` and ``equations`` to the ``rollerblader`` command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    p = sub.add_parser(
        "simulate", help="simulate a gait and write its trajectory, summary and plots",
        description="Simulate a built-in gait (see `rollerblader gaits`) or a gait TOML "
                    "file on the robot, from rest at the origin unless --initial-velocity. "
                    "Prints a summary; every output file is checked before the run and "
                    "all of them are written at the end, or none if anything fails. "
                    "--out - or --json - writes that file to standard output (the summary "
                    "then goes to standard error).")
    p.add_argument("gait", metavar="GAIT_OR_FILE", help="built-in gait name or .toml file")
    p.add_argument("--cycles", type=float, default=1.0, metavar="N",
                   help="number of gait cycles, a number in (0, 100000] (default 1)")
    p.add_argument("--robot", metavar="FILE", help="robot parameters (TOML; see "
                   "docs/conventions.md) (default: the reference robot)")
    p.add_argument("--formulation", choices=("reduced", "full"), default=None,
                   help="reduced (momenta on S_q, the paper's way) or full "
                   "(Lagrange-d'Alembert with multipliers) (default reduced)")
    p.add_argument("--plant", choices=("fixed", "steering", "slip"), default=None,
                   help="which model runs: fixed (ideal fixed blades), steering (steerable "
                   "blades) or slip (blades that slip; finite mu or losses) (default: "
                   "steering for a steering gait or Ib > 0, slip for a robot with finite "
                   "mu or losses, else fixed; docs/engine.md)")
    p.add_argument("--engine", choices=("rollerblader", "mujoco"), default="rollerblader",
                   help="rollerblader (ours) or mujoco: the same robot in MuJoCo, wheels "
                   "with the robot's mu (1 for ideal blades), compared with our slip plant "
                   "on the same gait; --plot then draws both paths (docs/mujoco.md; needs "
                   "the [mujoco] extra) (default rollerblader)")
    p.add_argument("--dt", type=float, default=None, metavar="SECONDS",
                   help="MuJoCo's largest time step, in [1e-5, 2e-3] (--engine mujoco only) "
                   "(default 1e-4)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="output sampling rate in Hz, in (0, 100000] (default 100)")
    p.add_argument("--initial-velocity", metavar="XI_X,XI_Y,XI_THETA",
                   help="initial body velocity at O, body frame [m/s, m/s, rad/s], three "
                   "finite numbers (default: from rest)")
    p.add_argument("--servo-model", metavar="FILE", help="simulate what the servos make of "
                   "the gait: the [servos] table of a TOML file (lag, rate limit, per-leg "
                   "gain; docs/servo-model.md) (default: ideal servos)")
    p.add_argument("--rtol", type=float, default=None, metavar="TOL",
                   help="integrator relative tolerance, in [1e-14, 1e-2] (default 1e-10)")
    p.add_argument("--out", metavar="CSV", help="write the samples as CSV (.csv, or - for "
                   "standard output) (default: none)")
    p.add_argument("--json", metavar="FILE", help="write the summary as JSON (.json, or - "
                   "for standard output) (default: none)")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="write the overview figure "
                   "(default: none)")
    p.add_argument("--gait-plot", metavar="PNG|SVG|PDF", help="write the gait's timing "
                   "diagram and blade paths relative to the body, as the paper's Fig. 5a-b "
                   "(default: none)")
    p.add_argument("--animate", metavar="GIF|MP4", help="write an animation (default: none)")
    p.add_argument("--quiet", action="store_true", help="print no summary (default: off)")
    p.set_defaults(func=cmd_simulate)

    g = sub.add_parser("gaits", help="list the built-in gaits, one line each",
                       description="List the built-in gaits: name and one line each. Any "
                                   "of them can be given to simulate, servo play, ...")
    g.set_defaults(func=cmd_gaits)

    e = sub.add_parser("equations", help="print the reduced equations of a contact mode",
                       description="Print the reduced equations of one contact mode, "
                                   "derived by SymPy from the geometry: Lagrangian, "
                                   "constraints, basis of S_q, momenta, connection, momentum "
                                   "equation. The derivation is cached in the user cache "
                                   "folder, so only the first run for a mode takes long.")
    e.add_argument("--mode", choices=MODES, default="both",
                   help="which blades are down (default both)")
    e.add_argument("--format", choices=("text", "latex"), default="text",
                   help="plain text or LaTeX (default text)")
    e.set_defaults(func=cmd_equations)


def _parse_velocity(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        if len(parts) == 3:
            return tuple(float(v) for v in parts)  # type: ignore[return-value]
    except ValueError:
        pass
    raise ParameterError("--initial-velocity", text, "three numbers XI_X,XI_Y,XI_THETA")


# Samples a run keeps in memory for its plots and animation; the CSV gets every one.
KEEP_SAMPLES = 50_000

# The columns a run with steerable blades adds after the usual ones (docs/results.md), as
# SteerResult.trajectory (and so SimResult.to_csv) writes them.
STEERING_COLUMNS = ("delta1", "delta2", "delta1dot", "delta2dot")


class _SteeringCsvSink:
    """The streamed CSV of a run with steerable blades: the usual columns, then
    ``delta1, delta2`` [rad] and ``delta1dot, delta2dot`` [rad/s], the gait's steering at
    each sample's time (the run follows the steering exactly, as the shape)."""

    def __init__(self, fh, gait) -> None:
        from ..simulation.plants import steered_path
        from ..simulation.samples import EXTRA_COLUMNS
        from ..trajectory import CSV_HEADER

        self._fh = fh
        self._path = steered_path(gait)  # a sequence's members' steering laid end to end
        fh.write(",".join(CSV_HEADER + EXTRA_COLUMNS + STEERING_COLUMNS) + "\n")

    def write(self, chunk) -> None:
        """Append the chunk's rows with their steering columns."""
        import numpy as np

        from ..trajectory import write_csv_rows

        s = self._path(chunk.t)
        write_csv_rows(self._fh, np.column_stack([chunk.table(),
                                                  np.reshape(s.r[..., 4:], (-1, 2)),
                                                  np.reshape(s.rdot[..., 4:], (-1, 2))]))


def _csv_sink(fh, robot, gait, plain, plant=None):
    """The sink that streams the run's CSV: ``plain`` (the simulator's CsvSink), or the
    steering one when the run is the steerable-blade model's (the steering plant, or the
    slip plant with a steering gait or blades with a rotational inertia Ib > 0), whose CSV
    has four more columns."""
    from ..simulation.plants import choose_plant

    plant = plant or choose_plant(robot, gait)
    steered = gait.steers or robot.Ib > 0.0
    if plant == "steering" or (plant == "slip" and steered):  # the slip plant steers too
        return _SteeringCsvSink(fh, gait)
    return plain(fh)


def cmd_simulate(args) -> int:
    """Run ``rollerblader simulate``: simulate a gait and write its outputs.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..gaits import load_gait
    from ..model.robot import Robot

    if args.engine == "mujoco":
        return _simulate_mujoco(args)
    if args.dt is not None:
        raise ParameterError("--dt", args.dt, "no --dt without --engine mujoco (our "
                             "integrator is adaptive: --rtol sets its accuracy)")
    # Every output is checked (and its temporary file reserved) before anything runs;
    # all are renamed into place when the block ends, none are left if it raises.
    # A streamed CSV is one more member: write it to outs.path("--out") as it is made.
    with Outputs() as outs:
        inputs = [args.robot, args.gait, args.servo_model]
        out = outs.add("--out", args.out, CSV_EXT, stdout=True, inputs=inputs)
        jsn = outs.add("--json", args.json, JSON_EXT, stdout=True, inputs=inputs)
        plot = outs.add("--plot", args.plot, PLOT_EXT, inputs=inputs)
        gait_plot = outs.add("--gait-plot", args.gait_plot, PLOT_EXT, inputs=inputs)
        anim = outs.add("--animate", args.animate, ANIM_EXT, inputs=inputs)
        robot = Robot.from_toml(args.robot) if args.robot else Robot()
        gait = load_gait(args.gait)
        servo_note = None
        if args.robot and not args.servo_model and "servos" in read_toml(args.robot, "robot"):
            print(f"note: {args.robot} has a [servos] table; it is used only with "
                  f"--servo-model {args.robot}", file=sys.stderr)
        if args.servo_model:
            from ..hardware.servo_model import ServoDynamics, follow

            if "servos" not in read_toml(args.servo_model, "servo model"):
                raise ParameterError("--servo-model", args.servo_model,
                                     "a TOML file with a [servos] table (docs/servo-model.md)")
            response = follow(gait, ServoDynamics.from_toml(args.servo_model))
            gait, servo_note = response.gait, response.report()
        xi0 = _parse_velocity(args.initial_velocity) if args.initial_velocity else None
        tol = {} if args.rtol is None else {"rtol": args.rtol}
        from ..simulation import CsvSink, simulate  # after the inputs: loads the kernels

        with contextlib.ExitStack() as stack:
            # the CSV is written as the run goes, so a run of any length needs memory for
            # the samples the plots use only (at most KEEP_SAMPLES of them)
            plant = getattr(args, "plant", None)
            sinks = [_csv_sink(stack.enter_context(open(out, "w", newline="")), robot,
                               gait, CsvSink, plant)] if out else []
            with user_names(SIMULATE_FLAGS):
                res = simulate(robot, gait, cycles=args.cycles, formulation=args.formulation,
                               rate=args.rate, initial_velocity=xi0, plant=plant,
                               progress=False if args.quiet else None, output=sinks,
                               max_samples=KEEP_SAMPLES, **tol)
        if jsn:
            res.to_json(jsn)
        if plot:
            res.plot(plot)
        if gait_plot:
            from ..analysis.plots import plot_gait_diagram

            plot_gait_diagram(res, gait_plot)
        if anim:
            res.animate(anim)
    if not args.quiet:
        # standard output carries a file: the summary goes to standard error
        text = res.report() if servo_note is None else servo_note + "\n" + res.report()
        report = outs.report({"--out": "csv", "--json": "json", "--plot": "plot",
                              "--gait-plot": "gait plot", "--animate": "animation"})
        print(text + ("\n" + report if report else ""),
              file=sys.stderr if outs.uses_stdout else sys.stdout)
    return 0


def _simulate_mujoco(args) -> int:
    """``rollerblader simulate --engine mujoco``: the MuJoCo run's outputs, and its gap to
    our slip plant on the same gait (docs/mujoco.md)."""
    from ..gaits import load_gait
    from ..model.robot import Robot

    for flag, value, why in (
            ("--formulation", args.formulation, "MuJoCo has its own equations; our two "
             "formulations are for --engine rollerblader"),
            ("--plant", args.plant, "MuJoCo is its own plant; --plant chooses among ours"),
            ("--rtol", args.rtol, "MuJoCo takes fixed steps: set them with --dt")):
        if value is not None:
            raise ParameterError(flag, value, f"no {flag} with --engine mujoco ({why})")
    with Outputs() as outs:
        inputs = [args.robot, args.gait, args.servo_model]
        out = outs.add("--out", args.out, CSV_EXT, stdout=True, inputs=inputs)
        jsn = outs.add("--json", args.json, JSON_EXT, stdout=True, inputs=inputs)
        plot = outs.add("--plot", args.plot, PLOT_EXT, inputs=inputs)
        gait_plot = outs.add("--gait-plot", args.gait_plot, PLOT_EXT, inputs=inputs)
        anim = outs.add("--animate", args.animate, ANIM_EXT, inputs=inputs)
        robot = Robot.from_toml(args.robot) if args.robot else Robot()
        gait = load_gait(args.gait)
        servo_note = None
        if args.servo_model:
            from ..hardware.servo_model import ServoDynamics, follow

            if "servos" not in read_toml(args.servo_model, "servo model"):
                raise ParameterError("--servo-model", args.servo_model,
                                     "a TOML file with a [servos] table (docs/servo-model.md)")
            response = follow(gait, ServoDynamics.from_toml(args.servo_model))
            gait, servo_note = response.gait, response.report()
        xi0 = _parse_velocity(args.initial_velocity) if args.initial_velocity else None
        from ..simulation.mujoco_engine import MujocoOptions, compare_engines, simulate_mujoco

        names = {**SIMULATE_FLAGS, "mujoco.dt": "--dt"}
        with user_names(names):
            opt = MujocoOptions() if args.dt is None else MujocoOptions(dt=args.dt)
            res = simulate_mujoco(robot, gait, cycles=args.cycles, rate=args.rate,
                                  initial_velocity=xi0, options=opt,
                                  progress=False if args.quiet else None)
            cmp = compare_engines(robot, gait, args.cycles, rate=args.rate,
                                  initial_velocity=xi0, options=opt, mujoco_result=res,
                                  progress=False if args.quiet else None)
        if out:
            res.to_csv(out)
        if jsn:
            from .._io import write_text_atomic

            summary = res.summary()
            summary["comparison"] = cmp.summary()
            write_text_atomic(jsn, json.dumps(summary, indent=2, default=float))
        if plot:
            cmp.plot(plot)
        if gait_plot:
            from ..analysis.plots import plot_gait_diagram

            plot_gait_diagram(res, gait_plot)
        if anim:
            res.animate(anim)
    if not args.quiet:
        text = res.report() + "\n" + cmp.report()
        text = text if servo_note is None else servo_note + "\n" + text
        report = outs.report({"--out": "csv", "--json": "json", "--plot": "plot",
                              "--gait-plot": "gait plot", "--animate": "animation"})
        print(text + ("\n" + report if report else ""),
              file=sys.stderr if outs.uses_stdout else sys.stdout)
    return 0


def cmd_gaits(args) -> int:
    """Run ``rollerblader gaits``: list the built-in gaits.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..gaits import BUILTIN

    width = max(len(n) for n in BUILTIN)
    for name, make in BUILTIN.items():
        g = make()
        print(f"{name:<{width}}  {g.description}")
    return 0


def cmd_equations(args) -> int:
    """Run ``rollerblader equations``: print the reduced equations of a contact mode.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from ..model.equations import is_cached, render

    if not is_cached(args.mode, args.format):
        print("deriving the equations (SymPy, up to half a minute; cached after that)...",
              file=sys.stderr, flush=True)
    print(render(args.mode, args.format))
    return 0
