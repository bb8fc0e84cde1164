"""The hybrid simulator: a robot and a gait in, a trajectory out.

:func:`simulate` checks its inputs, chooses the plant (:mod:`.plants`) and runs it: the
one hybrid run of :mod:`.hybrid` for the fixed and the steered blades, the slip plant's
loop (:mod:`.slipping`) for blades that slip. The run is cut into pieces at every contact
change, every knot of the shape path and every cycle boundary; on each piece the contact
mode is fixed and the compiled integrator advances the chosen formulation; at a cut the
one law of docs/conventions.md acts (liftoffs before touchdowns at one instant).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict

import numpy as np

from .._progress import progress_bar
from .._validation import ParameterError, finite
from ..frames import body_from_world
from ..gaits.gait import Gait
from ..model.robot import Robot
from .hybrid import START_LAWS, HybridRun, SimulationError, SolverOptions, Start
from .result import RunStatus, SimResult
from .samples import Keeper, SampleSink
from .singular import SingularConfigurationError

FORMULATIONS = ("reduced", "full")
# Fastest shape rates a gait may ask for [rad/s, m/s]: over ten times what hobby servos of
# the prototype's class reach (the HS-805BB: about 7.5 rad/s at 6 V). Faster gaits are
# refused: no robot follows them, and their impulses are numerically meaningless.
MAX_JOINT_RATE = 100.0
MAX_REACH_RATE = 10.0
# A run whose first cycle says it will take longer than this [s] announces its estimate.
LONG_RUN_S = 20.0


def simulate(robot: Robot, gait: Gait, *, cycles: float = 1.0,
             formulation: str | None = None, rate: float = 100.0, initial_velocity=None,
             options: SolverOptions | None = None, progress: bool | None = False,
             output: SampleSink | Sequence[SampleSink] = (), max_samples: int | None = None,
             plant: str | None = None, start: Start | None = None,
             **tolerances) -> SimResult:
    """Simulate ``gait`` on ``robot`` for ``cycles`` cycles, from rest at the origin or from
    ``start``.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    gait : Gait
        Prescribed shape path and contact schedule.
    cycles : float
        Duration in gait cycles (> 0, at most 1e5); the run lasts ``cycles * gait.period``
        seconds.
    formulation : {"reduced", "full"}, optional
        Lagrangian reduction (momenta on S_q, the paper's way) or the full
        Lagrange-d'Alembert equations with multipliers. Default: ``"reduced"``, or
        ``"full"`` for the slip plant (which extends the full formulation and has no
        reduced one: asking for it there is an error).
    rate : float
        Output sampling rate [Hz]: samples at t = 0, 1/rate, ... and the final time.
    initial_velocity : sequence of 3 floats, optional
        Shorthand for ``start=Start(velocity=...)``: the body velocity xi0 = (xi_x [m/s],
        xi_y [m/s], xi_theta [rad/s]) at t = 0, body frame at O, which must satisfy the
        constraints of the blades down at t = 0 with the gait's shape rate. Default: start
        from rest (zero momentum along S_q).
    options : SolverOptions, optional
        Integrator settings; ``rtol=...``, ``atol=...`` etc. may be given directly.
    progress : bool or None
        True: show a progress bar on stderr; None: show it only when stderr is a terminal.
        Either way, a run whose first cycle shows that it will take longer than
        ``LONG_RUN_S`` says so on stderr, with its estimate. False: print nothing.
    output : SampleSink or sequence of SampleSink
        Where every sample goes as it is made, a cycle at a time (e.g.
        :class:`~rollerblader.simulation.samples.CsvSink`): a long run can be streamed to a
        file without holding it in memory.
    max_samples : int, optional
        Keep at most about this many samples in the result (every k-th, and the last);
        default: keep all. The summary's extremes and the cycle states are exact either way.
    plant : {"fixed", "steering", "slip"}, optional
        Which model runs (:mod:`rollerblader.simulation.plants`): the fixed ideal blades,
        the steerable blades, or blades that slip (finite friction, losses). Default: the
        rule of :func:`~rollerblader.simulation.plants.choose_plant` (steering when the
        gait steers or ``robot.Ib > 0``, slip when the robot is not ideal). The result's
        summary records it (``plant``).
    start : Start, optional
        Time, pose and body velocity to start from, and the law that takes the velocity
        onto the blades (:class:`Start`). Default: from rest at the origin at t = 0.

    Returns
    -------
    SimResult
        A :class:`~rollerblader.simulation.steering.SteerResult` for the steering plant,
        a :class:`~rollerblader.simulation.slipping.SlipResult` for the slip plant.
    """
    from .plants import PLANTS, choose_plant, make_plant

    if not isinstance(robot, Robot):
        raise ParameterError("robot", robot, "a rollerblader.Robot")
    if not isinstance(gait, Gait):
        raise ParameterError("gait", gait, "a rollerblader.Gait")
    cycles = finite("cycles", cycles, low=0.0, low_open=True, high=1e5)
    rate = finite("rate", rate, low=0.0, low_open=True, high=1e5)
    if formulation is not None and formulation not in FORMULATIONS:
        raise ParameterError("formulation", formulation, f"one of {list(FORMULATIONS)}")
    if max_samples is not None:
        max_samples = int(finite("max_samples", max_samples, low=2))
    if options is None:
        options = SolverOptions(**tolerances)
    elif tolerances:
        options = SolverOptions(**{**asdict(options), **tolerances})
    if start is not None and not isinstance(start, Start):
        raise ParameterError("start", start, "a rollerblader.simulation.Start")
    if initial_velocity is not None:
        if start is not None:
            raise ParameterError("initial_velocity", initial_velocity,
                                 "None when start is given (give start.velocity)")
        start = Start(velocity=tuple(_as_velocity(initial_velocity)))
    start = start or Start()
    sinks = [output] if hasattr(output, "write") else list(output)
    check_shape_rates(gait)
    if plant is None:
        plant = choose_plant(robot, gait)
    elif plant not in PLANTS:
        raise ParameterError("plant", plant, f"one of {list(PLANTS)}")

    if plant == "slip":  # finite friction or losses: the slip plant (docs/slip.md)
        if formulation == "reduced":
            raise ParameterError("formulation", formulation,
                                 "'full' (or none) for the slip plant: a slipping blade "
                                 "has no constraint to reduce by, so the plant extends "
                                 "the full formulation only")
        if gait.steers:
            from .steering import check_steering_rates

            check_steering_rates(gait)
        if start.t != 0.0 or any(start.pose):
            raise ParameterError("start", start, "a velocity and its law only "
                                 "(Start(velocity=..., law=...)) for the slip plant: it "
                                 "starts at t = 0 at the origin")
        from .slipping import simulate_slip

        return simulate_slip(robot, gait, cycles=cycles, rate=rate, initial_velocity=start,
                             options=options, progress=progress, sinks=sinks,
                             max_samples=max_samples)
    formulation = formulation or "reduced"
    if plant == "steering":
        from .steering import check_steering_rates

        check_steering_rates(gait)
        if not robot.ideal:
            raise ParameterError("plant", plant, "'slip' for a robot with finite friction "
                                 "or losses (the steering plant's blades are ideal; the "
                                 "slip plant steers too)")
    model = make_plant(plant, robot, gait)
    T = gait.period
    t_end = cycles * T
    run = HybridRun(model, formulation, options, cycles, rate, start)
    keeper = Keeper(run.clock.total, max_samples)
    sinks.insert(0, keeper)
    n_windows = max(1, math.ceil(cycles - 1e-9))
    wall0 = time.perf_counter()
    bar = progress_bar(t_end, f"simulate {gait.name}", "s", show=progress, seconds=True)
    try:
        for k in range(n_windows):
            w0 = k * T
            last = k == n_windows - 1
            w1 = t_end if last else (k + 1) * T
            chunk = run.window(w0, w1, last, k == 0)
            for sink in sinks:
                sink.write(chunk)
            bar.update(w1 - w0)
            # the second cycle's wall time (the first one also loads the kernels)
            if k == 0:
                wall1 = time.perf_counter()
            elif k == 1 and progress is not False and n_windows > 2:
                _announce(gait, n_windows, time.perf_counter() - wall1)
    finally:
        bar.close()
    wall = time.perf_counter() - wall0
    kept = keeper.kept()
    run.log.trim()
    cycle_q = np.array(run.cycle_q).reshape(-1, 3)
    fields = dict(
        t=kept.t, q=kept.q, qdot=kept.qdot, momenta=kept.momenta, energy=kept.energy,
        residual=kept.residual, contacts=kept.contacts, event_log=run.log,
        cycle_t=np.array(run.cycle_t), cycle_q=cycle_q,
        cycle_xi=body_from_world(cycle_q[:, 2], np.array(run.cycle_gd).reshape(-1, 3)),
        robot=robot, gait=gait,
        formulation=formulation, cycles=cycles, status=RunStatus.OK, message="ok", nfev=run.nfev,
        nsteps=run.nsteps, nrejected=run.nrejected, sample_stride=keeper.stride,
        n_samples=keeper.total,
        extremes={"energy_min": keeper.energy_min, "energy_max": keeper.energy_max,
                  "residual_max": keeper.residual_max},
        options={"solver": asdict(options), "rate": rate, "wall_time": wall,
                 "plant": plant})
    if plant == "steering":
        from .steering import SteerResult

        steer = model.path(kept.t - run.t0)
        return SteerResult(**fields, steering=steer.r[:, 4:].reshape(-1, 2),
                           steering_rate=steer.rdot[:, 4:].reshape(-1, 2))
    return SimResult(**fields)


def _announce(gait: Gait, n_windows: int, cycle_wall: float) -> None:
    """Say up front when a run will take long (from one cycle's wall time [s])."""
    estimate = cycle_wall * n_windows
    if estimate > LONG_RUN_S:
        print(f"simulate {gait.name}: {n_windows} cycles will take about "
              f"{_duration(estimate)} ({1e3 * cycle_wall:.2g} ms per cycle)",
              file=sys.stderr)


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def check_shape_rates(gait: Gait) -> None:
    """Refuse a gait whose shape rates no servo could follow (see ``MAX_JOINT_RATE``).

    Parameters
    ----------
    gait : Gait
        The gait.

    Raises
    ------
    ParameterError
        Naming ``gait.period``, with the shortest period the gait's amplitudes allow.
    """
    joint, reach = gait.peak_shape_rates
    need = max(joint / MAX_JOINT_RATE, reach / MAX_REACH_RATE)
    if need > 1.0:
        raise ParameterError(
            "gait.period", gait.period,
            f"a period the legs can follow: at {gait.period:g} s this gait needs joint "
            f"rates up to {joint:.3g} rad/s and reach rates up to "
            f"{reach:.3g} m/s, beyond any servo (limits {MAX_JOINT_RATE:g} "
            f"rad/s and {MAX_REACH_RATE:g} m/s; the prototype's HS-805BB turns at most "
            f"about 7.5 rad/s); with these amplitudes the period must be at least "
            f"{gait.period * need:.3g} s")


def _as_velocity(initial_velocity) -> np.ndarray:
    try:
        iv = None if isinstance(initial_velocity, str) else \
            list(np.asarray(initial_velocity, dtype=float).reshape(-1))
    except (TypeError, ValueError):
        iv = None
    if iv is None or len(iv) != 3:
        raise ParameterError("initial_velocity", initial_velocity,
                             "three numbers xi_x, xi_y, xi_theta")
    for name, v in zip(("xi_x", "xi_y", "xi_theta"), iv, strict=True):
        finite(f"initial_velocity.{name}", v)
    return np.array(iv)


__all__ = ["FORMULATIONS", "START_LAWS", "SimulationError", "SingularConfigurationError",
           "SolverOptions", "Start", "check_shape_rates", "simulate"]
