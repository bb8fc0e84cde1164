"""Compare a real run with the simulation: align them in time and space, then measure the gap.

Alignment
---------
- *Time offset* ``time_offset`` (tau): experiment time t is simulation time t + tau. It is
  found by matching the two runs' *body velocities* (forward, sideways and turning rate,
  which do not depend on where the floor frame is), smoothed alike, by normalised
  cross-correlation; the simulation is taken to be at rest before it starts, so a video
  that starts before the robot moves is placed correctly. Sub-sample precision comes from
  maximising the correlation between the neighbouring grid lags.
- *Periodic gaits*: the velocities of a periodic gait repeat, so offsets a period (or
  half a period) apart correlate nearly equally. Among the peaks within ``NEAR_PEAK`` of
  the highest, :func:`find_time_offset` takes the one that lines up the two starts of
  motion when the experiment shows the robot at rest first, else the smallest offset,
  and reports the choice, its margin and the candidates (:class:`OffsetEstimate`).
- *90-degree branch*: a square marker fixes the heading only modulo 90 degrees, and the
  tracker picks the branch nearest its ``initial_heading``; the branch that makes the body
  velocities match is chosen here and reported as ``branch_offset``.
- *Pose* (an SE(2) transform, reported with the experiment's initial pose): with
  ``align="start"`` (default) the experiment is moved so that it starts where the
  simulation starts, using the samples from up to 1 s before the start to
  ``align_window`` after it (a least-squares fit of positions and headings, headings
  weighted by ``length_scale``); the gap then grows as the runs drift apart, as in the
  paper's figures. ``align="best"`` fits the transform over the whole overlap instead (the
  shape difference, without the drift), ``align="none"`` leaves the experiment as it is.

Measures (over the time both runs cover, at the experiment's samples)
---------------------------------------------------------------------
final-pose gap (position and heading at the last common sample), RMS path gap (time-matched
distance), path-shape gap (distance from each experiment point to the simulated path,
ignoring timing), heading drift rate (slope of the heading difference), and for each run the
displacement and turn per gait cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite
from .experiment import Experiment, read_experiment

ALIGN_MODES = ("start", "best", "none")
PERIOD_KEYS = ("period", "gait_period", "cycle_period", "T")


@dataclass(frozen=True)
class CompareOptions:
    """How to align and compare.

    Parameters
    ----------
    time_offset : float, optional
        Fix tau [s] (experiment time + tau = simulation time) instead of estimating it.
    max_offset : float, optional
        Search tau only within +-max_offset [s].
    align : {"start", "best", "none"}
        How the pose is aligned (see the module docstring).
    align_window : float
        Length of the start used by ``align="start"`` [s].
    period : float, optional
        Gait cycle period T [s] for the per-cycle measures; by default the simulation
        file's ``# period:`` metadata, else the ``period`` of its JSON summary
        (``NAME.json`` beside ``NAME.csv``), else the period of the built-in gait its
        ``# gait:`` metadata names, else 1 s.
    length_scale : float
        Weight of headings against positions in the pose fit and the velocity match [m].
    max_gap : float
        The experiment is not interpolated across gaps longer than this [s].
    min_overlap : float
        Smallest part of the shorter run that must overlap the other [0-1].
    branch : bool
        Let the comparison choose the experiment's 90-degree heading branch.
    """

    time_offset: float | None = None
    max_offset: float | None = None
    align: str = "start"
    align_window: float = 0.5
    period: float | None = None
    length_scale: float = 0.12
    max_gap: float = 0.5
    min_overlap: float = 0.5
    branch: bool = True

    def __post_init__(self) -> None:
        if self.time_offset is not None:
            object.__setattr__(self, "time_offset",
                               finite("compare.time_offset", self.time_offset))
        if self.max_offset is not None:
            object.__setattr__(self, "max_offset",
                               finite("compare.max_offset", self.max_offset, low=0.0))
        if self.align not in ALIGN_MODES:
            raise ParameterError("compare.align", self.align, f"one of {list(ALIGN_MODES)}")
        object.__setattr__(self, "align_window",
                           finite("compare.align_window", self.align_window, low=0.0))
        if self.period is not None:
            object.__setattr__(self, "period", finite("compare.period", self.period, low=0.0,
                                                      low_open=True))
        object.__setattr__(self, "length_scale",
                           finite("compare.length_scale", self.length_scale, low=0.0,
                                  low_open=True))
        object.__setattr__(self, "max_gap", finite("compare.max_gap", self.max_gap, low=0.0,
                                                   low_open=True))
        object.__setattr__(self, "min_overlap", finite("compare.min_overlap",
                                                       self.min_overlap, low=0.01, high=1.0))


@dataclass(frozen=True)
class CycleStats:
    """Per-cycle motion of one run over whole cycles of the common time.

    Attributes
    ----------
    cycles : int
        Whole cycles measured.
    distance : float
        Mean length of the net displacement per cycle [m].
    dx, dy : float
        Mean displacement per cycle in the simulation's frame [m].
    forward : float
        Mean displacement per cycle along the cycle's mean heading [m].
    dtheta : float
        Mean heading change per cycle [rad].
    """

    cycles: int
    distance: float
    dx: float
    dy: float
    forward: float
    dtheta: float


@dataclass(frozen=True, eq=False)
class Comparison:
    """The result of :func:`compare`. Lengths in m, angles in rad, times in s.

    Attributes
    ----------
    time_offset : float
        tau: experiment time + tau = simulation time [s].
    time_offset_estimated : bool
        False when it was given.
    correlation : float
        Correlation of the two runs' body velocities at that offset (1 = same motion).
    branch_offset : float
        Added to the experiment's heading to match the simulation's body axes (a multiple
        of pi/2: the square marker's symmetry) [rad].
    transform : (float, float, float)
        Rigid motion (x0, y0, phi) from the floor frame to the simulation's frame:
        p_sim = R(phi) p_floor + (x0, y0).
    start_pose : (float, float, float)
        Where the experiment started on the floor: its (x, y, theta) at the simulation's
        start time.
    align : str
        The alignment mode used.
    overlap : (float, float)
        The common time, in simulation time [s].
    samples : int
        Experiment samples in the common time.
    final_gap, final_gap_xy, final_gap_heading
        Distance, (dx, dy) (experiment minus simulation, simulation frame) and heading
        difference at the last common sample.
    rms_path_gap : float
        RMS distance between the runs at the same times.
    rms_shape_gap, max_shape_gap : float
        RMS and largest distance of the experiment's points from the simulated path.
    heading_drift_rate : float
        Slope of (theta_exp - theta_sim) over time [rad/s].
    period, period_source
        The cycle period used [s] and where it came from.
    sim_cycle, exp_cycle : CycleStats or None
        Per-cycle motion of each run (None without a whole cycle).
    notes : tuple of str
        Things a reader should know (weak correlation, an ambiguous offset, gaps, dropped
        rows).
    offset : OffsetEstimate or None
        How the offset was found and how sure it is (None when it was given).
    sim, aligned : Experiment
        The simulation as read, and the experiment moved into its time and frame (for
        plots).
    """

    time_offset: float
    time_offset_estimated: bool
    correlation: float
    branch_offset: float
    transform: tuple[float, float, float]
    start_pose: tuple[float, float, float]
    align: str
    overlap: tuple[float, float]
    samples: int
    final_gap: float
    final_gap_xy: tuple[float, float]
    final_gap_heading: float
    rms_path_gap: float
    rms_shape_gap: float
    max_shape_gap: float
    heading_drift_rate: float
    period: float
    period_source: str
    sim_cycle: CycleStats | None
    exp_cycle: CycleStats | None
    notes: tuple[str, ...] = ()
    offset: OffsetEstimate | None = None
    sim: Experiment | None = field(default=None, repr=False)
    aligned: Experiment | None = field(default=None, repr=False)

    def summary(self) -> dict[str, Any]:
        """The comparison's figures, JSON-ready (what ``compare --json`` writes; units in
        the key names: ``_m`` [m], ``_s`` [s], ``_rad`` [rad], ``_rad_per_s`` [rad/s])."""
        def cyc(c: CycleStats | None) -> dict[str, Any] | None:
            if c is None:
                return None
            return {"cycles": c.cycles, "distance_m": c.distance, "dx_m": c.dx, "dy_m": c.dy,
                    "forward_m": c.forward, "dtheta_rad": c.dtheta}
        ratio = (self.exp_cycle.distance / self.sim_cycle.distance
                 if self.exp_cycle and self.sim_cycle and self.sim_cycle.distance > 0
                 else None)
        return {
            "time_offset_s": self.time_offset,
            "time_offset_estimated": self.time_offset_estimated,
            "velocity_correlation": self.correlation,
            "time_offset_confidence": None if self.offset is None else {
                "margin": self.offset.margin, "ambiguous": self.offset.ambiguous,
                "resolved_by": self.offset.resolved_by,
                "candidates_s": [c[0] for c in self.offset.candidates],
                "candidate_correlations": [c[1] for c in self.offset.candidates],
                "start_of_motion_offset_s": self.offset.onset},
            "branch_offset_rad": self.branch_offset,
            "transform_floor_to_sim": {"x_m": self.transform[0], "y_m": self.transform[1],
                                       "phi_rad": self.transform[2]},
            "experiment_start_pose": {"x_m": self.start_pose[0], "y_m": self.start_pose[1],
                                      "theta_rad": self.start_pose[2]},
            "align": self.align,
            "overlap_s": list(self.overlap),
            "samples": self.samples,
            "final_gap_m": self.final_gap,
            "final_gap_xy_m": list(self.final_gap_xy),
            "final_gap_heading_rad": self.final_gap_heading,
            "rms_path_gap_m": self.rms_path_gap,
            "rms_shape_gap_m": self.rms_shape_gap,
            "max_shape_gap_m": self.max_shape_gap,
            "heading_drift_rate_rad_per_s": self.heading_drift_rate,
            "heading_drift_per_cycle_rad": self.heading_drift_rate * self.period,
            "period_s": self.period,
            "period_source": self.period_source,
            "sim_per_cycle": cyc(self.sim_cycle),
            "exp_per_cycle": cyc(self.exp_cycle),
            "exp_to_sim_distance_ratio": ratio,
            "notes": list(self.notes),
        }

    def _offset_words(self) -> str:
        if not self.time_offset_estimated:
            return "given"
        s = f"estimated, velocity correlation {self.correlation:.2f}"
        o = self.offset
        if o is None:
            return s
        if not o.ambiguous:
            return s + f", {o.margin:.2f} above any other offset"
        return s + f"; AMBIGUOUS: {len(o.candidates)} near-equal peaks, chose {o.resolved_by}"

    def report(self) -> str:
        """A table for the terminal (also ``str(comparison)``)."""
        deg = math.degrees
        x0, y0, th0 = self.start_pose
        lines = [
            f"time offset      {self.time_offset:+.3f} s ({self._offset_words()})"
            "  [experiment time + offset = simulation time]",
            f"experiment start ({x0:+.3f}, {y0:+.3f}) m, heading {deg(th0):+.1f} deg on the "
            f"floor (align: {self.align})",
        ]
        if self.branch_offset:
            lines.append(f"heading branch   experiment heading shifted by "
                         f"{deg(self.branch_offset):+.0f} deg (square marker symmetry)")
        lines += [
            f"compared         {self.overlap[0]:.2f} .. {self.overlap[1]:.2f} s of the "
            f"simulation, {self.samples} samples",
            f"final-pose gap   {100 * self.final_gap:.1f} cm (dx {100 * self.final_gap_xy[0]:+.1f}, "
            f"dy {100 * self.final_gap_xy[1]:+.1f} cm), heading {deg(self.final_gap_heading):+.1f} deg",
            f"RMS path gap     {100 * self.rms_path_gap:.1f} cm (same time); to the simulated "
            f"path {100 * self.rms_shape_gap:.1f} cm RMS, {100 * self.max_shape_gap:.1f} cm max",
            f"heading drift    {deg(self.heading_drift_rate):+.2f} deg/s "
            f"({deg(self.heading_drift_rate * self.period):+.2f} deg per cycle)",
        ]
        if self.sim_cycle and self.exp_cycle:
            s, e = self.sim_cycle, self.exp_cycle
            ratio = e.distance / s.distance if s.distance > 0 else math.nan
            lines += [
                f"per cycle (T = {self.period:g} s from {self.period_source}, "
                f"{s.cycles} cycles)",
                f"  simulation     {100 * s.distance:.1f} cm ({100 * s.forward:+.1f} cm "
                f"forward), turn {deg(s.dtheta):+.1f} deg",
                f"  experiment     {100 * e.distance:.1f} cm ({100 * e.forward:+.1f} cm "
                f"forward), turn {deg(e.dtheta):+.1f} deg  ({100 * ratio:.0f}% of the "
                "simulation's distance)",
            ]
        else:
            lines.append(f"per cycle        no whole cycle (T = {self.period:g} s) in the "
                         "common time")
        for n in self.notes:
            lines.append(f"note: {n}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()


def _wrap(a: float) -> float:
    """Angle into (-pi, pi] [rad]."""
    return float(math.pi - (math.pi - a) % (2.0 * math.pi))


def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _sim_at(sim: Experiment, t: np.ndarray) -> np.ndarray:
    """Simulation poses at times t, at rest before its start, NaN after its end."""
    tq = np.asarray(t, dtype=float)
    out = np.column_stack([np.interp(tq, sim.t, c) for c in (sim.x, sim.y, sim.theta)])
    out[tq > sim.t[-1] + 1e-9] = np.nan
    return out


def _smooth_derivative(y: np.ndarray, h: float, window: int) -> np.ndarray:
    """Savitzky-Golay derivative over runs of finite values. NaN where a run is shorter than
    the window and in the half window at each end of a run (where the filter would
    extrapolate, which biases the time offset)."""
    from scipy.signal import savgol_filter
    out = np.full_like(y, np.nan)
    ok = np.all(np.isfinite(y), axis=1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(int), [0]])))
    half = window // 2
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        if b - a >= window + 2 * half:
            d = savgol_filter(y[a:b], window, 2, deriv=1, delta=h, axis=0)
            out[a + half:b - half] = d[half:len(d) - half]
    return out


def _body_velocity(poses: np.ndarray, h: float, window: int) -> np.ndarray:
    d = _smooth_derivative(poses, h, window)
    th = poses[:, 2]
    c, s = np.cos(th), np.sin(th)
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]])


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    """Correlation coefficient of two (n, 3) vector signals (means removed per component)."""
    if len(a) < 3:
        return -math.inf
    a = a - a.mean(axis=0)
    b = b - b.mean(axis=0)
    den = math.sqrt(float(np.sum(a * a)) * float(np.sum(b * b)))
    return float(np.sum(a * b)) / den if den > 0 else -math.inf


class _VelocityMatch:
    """The experiment's body velocity on a uniform grid, and its correlation with the
    simulation's, smoothed alike, for a time offset tau and a 90-degree branch k."""

    def __init__(self, sim: Experiment, exp: Experiment, options: CompareOptions):
        self.sim, self.options = sim, options
        self.h = h = min(max(exp.sample_interval, 1e-3), 0.05)
        self.window = max(5, int(round(0.3 / h)) | 1)
        self.grid = np.arange(exp.t[0], exp.t[-1] + 0.5 * h, h)
        e_vel = _body_velocity(exp.at(self.grid, max_gap=options.max_gap), h, self.window)
        self.valid = np.all(np.isfinite(e_vel), axis=1)
        if self.valid.sum() < 3:
            raise RollerbladerError("compare: the experiment has too few evenly spaced "
                                    "samples to estimate a time offset; give --time-offset")
        self.base = np.where(self.valid[:, None], e_vel, 0.0)
        ls = options.length_scale
        if np.sum(self.base[:, :2] ** 2) + np.sum((ls * self.base[:, 2]) ** 2) < 1e-12:
            raise RollerbladerError("compare: the experiment does not move, so the time "
                                    "offset cannot be found from the motion; give "
                                    "--time-offset")

    def signal(self, v: np.ndarray, k: int = 0) -> np.ndarray:
        """(forward, sideways, length_scale * turning rate), the first two turned by k
        quarter turns."""
        R = _rot(k * 0.5 * math.pi)
        return np.column_stack([v[:, :2] @ R.T, self.options.length_scale * v[:, 2]])

    def sim_velocity(self, t: np.ndarray) -> np.ndarray:
        return _body_velocity(_sim_at(self.sim, t), self.h, self.window)

    def score(self, tau: float, k: int) -> float:
        """Correlation of the velocities with the simulation shifted by tau."""
        sv = self.signal(self.sim_velocity(self.grid + tau))
        m = self.valid & np.all(np.isfinite(sv), axis=1)
        return _pearson(self.signal(self.base, k)[m], sv[m])

    def branch(self, tau: float) -> tuple[int, float]:
        """The quarter turn k (and its correlation) that matches best at offset tau."""
        scores = [self.score(tau, k) for k in range(4)]
        k = int(np.argmax(scores))
        return k, float(scores[k])


@dataclass(frozen=True)
class OffsetEstimate:
    """A time offset found from the motion, and how sure it is.

    Attributes
    ----------
    tau : float
        The offset chosen [s] (experiment time + tau = simulation time).
    correlation : float
        Correlation of the body velocities at ``tau`` (1 = same motion).
    branch : int
        Quarter turns k: the experiment's heading must be turned by -k * 90 degrees.
    candidates : tuple of (float, float)
        Every peak of the correlation within :data:`NEAR_PEAK` of the highest, as
        (offset [s], correlation), by offset. A periodic gait makes the correlation
        periodic, so a whole (or half) period off correlates nearly as well.
    margin : float
        Correlation at ``tau`` minus the best peak away from it (1 when there is no
        other peak): the estimate's confidence in correlation units.
    ambiguous : bool
        Whether another peak is within :data:`NEAR_PEAK` of the chosen one.
    resolved_by : str
        How the peak was chosen: ``"the highest correlation"`` (not ambiguous),
        ``"the start of motion"`` or ``"the smallest offset"``.
    onset : float or None
        Offset that lines up the two runs' starts of motion [s], when the experiment
        shows the robot at rest before it moves.
    """

    tau: float
    correlation: float
    branch: int
    candidates: tuple[tuple[float, float], ...]
    margin: float
    ambiguous: bool
    resolved_by: str
    onset: float | None = None


NEAR_PEAK = 0.05       # peaks this close to the best correlation are "near-equal"
ONSET_FRACTION = 0.2   # moving: speed above this fraction of the run's typical speed
ONSET_REST = 0.2       # the experiment must be at rest this long [s] to show its start


def _onset(speed: np.ndarray, t: np.ndarray, rest: float) -> float | None:
    """First time ``speed`` exceeds ONSET_FRACTION of its 90th percentile, if it is
    below that for at least ``rest`` seconds of valid samples first; else None."""
    ok = np.isfinite(speed)
    if ok.sum() < 3:
        return None
    ref = float(np.percentile(speed[ok], 90))
    if ref <= 0:
        return None
    moving = ok & (speed > ONSET_FRACTION * ref)
    if not moving.any():
        return None
    i = int(np.argmax(moving))
    still = ok[:i]
    if still.sum() == 0 or t[i] - t[int(np.argmax(ok))] < rest:
        return None
    return float(t[i])


def _peaks(curve: np.ndarray, min_distance: int) -> np.ndarray:
    """Indices of the local maxima of ``curve`` (-inf where undefined), at least
    ``min_distance`` samples apart."""
    from scipy.signal import find_peaks
    c = np.where(np.isfinite(curve), curve, -2.0)
    padded = np.concatenate([[-3.0], c, [-3.0]])  # a maximum at either end counts
    idx, _ = find_peaks(padded, distance=max(1, min_distance))
    return idx - 1


def find_time_offset(sim: Experiment, exp: Experiment,
                     options: CompareOptions = CompareOptions(),
                     period: float | None = None) -> OffsetEstimate:
    """Estimate tau (experiment time + tau = simulation time), the 90-degree branch, and
    how sure the estimate is.

    The body velocities are correlated over every offset allowed; on a periodic gait the
    correlation has near-equal peaks a period (or half a period) apart. The chosen peak is
    then, in this order: the highest, if no other comes within :data:`NEAR_PEAK` of it;
    the one nearest the offset that lines up the runs' starts of motion, if the experiment
    shows the robot at rest for :data:`ONSET_REST` s before it moves (the simulation is at
    rest before it starts); else the one with the smallest offset (runs that were started
    together).

    Parameters
    ----------
    sim, exp : Experiment
        The simulation and the experiment.
    options : CompareOptions
        ``max_offset``, ``min_overlap``, ``branch``, ``length_scale`` and ``max_gap``
        are used.
    period : float, optional
        The gait period [s], used only to keep apart the peaks (at least a tenth of it).

    Returns
    -------
    OffsetEstimate

    Raises
    ------
    RollerbladerError
        If either run does not move, or no offset gives the overlap asked for.
    """
    match = _VelocityMatch(sim, exp, options)
    h = match.h
    dur_s, dur_e = sim.duration, exp.duration
    ov = options.min_overlap * min(dur_s, dur_e)
    lo = sim.t[0] - exp.t[-1] + ov
    hi = sim.t[-1] - exp.t[0] - ov
    if options.max_offset is not None:
        lo, hi = max(lo, -options.max_offset), min(hi, options.max_offset)
    if hi < lo:
        raise RollerbladerError(
            f"compare: the runs cannot overlap by {100 * options.min_overlap:.0f}% "
            f"(simulation {dur_s:.2f} s, experiment {dur_e:.2f} s"
            + (f", offset within +-{options.max_offset:g} s" if options.max_offset is not None
               else "") + ")")
    # coarse: whole grid lags, the simulation's velocity computed once on a long grid
    L0, L1 = int(math.floor(lo / h)), int(math.ceil(hi / h))
    n = len(match.grid)
    s_vel = match.sim_velocity(exp.t[0] + np.arange(L0, L1 + n + 1) * h)
    s_sig = match.signal(s_vel)
    vs = np.all(np.isfinite(s_sig), axis=1)
    if np.sum(np.where(vs[:, None], s_sig, 0.0) ** 2) < 1e-12:
        raise RollerbladerError("compare: the simulation does not move, so the time offset "
                                "cannot be found from the motion; give --time-offset")
    ve = match.valid
    lags = (L0 + np.arange(L1 - L0 + 1)) * h
    curves = np.full((4, len(lags)), -np.inf)
    for k in range(4) if options.branch else range(1):
        e_sig = match.signal(match.base, k)
        for j in range(len(lags)):
            m = ve & vs[j:j + n]
            if m.sum() < max(3, 0.25 * n):
                continue
            curves[k, j] = _pearson(e_sig[m], s_sig[j:j + n][m])
    if not np.isfinite(curves).any():
        raise RollerbladerError("compare: no time offset gives enough overlap; give "
                                "--time-offset")
    k = int(np.argmax(curves.max(axis=1)))
    curve = curves[k]
    best = float(curve.max())
    sep = int(round(0.1 * period / h)) if period else int(round(0.1 / h))
    peaks = _peaks(curve, sep)
    near = [int(j) for j in peaks if curve[j] >= best - NEAR_PEAK]
    # where the two runs start to move (the simulation is at rest before it starts)
    t_sim = np.arange(sim.t[0] - 1.0, sim.t[-1], h)
    sim_on = _onset(np.linalg.norm(match.signal(match.sim_velocity(t_sim)), axis=1), t_sim,
                    0.0)
    exp_on = _onset(np.where(ve, np.linalg.norm(match.signal(match.base, k), axis=1),
                             np.nan), match.grid, ONSET_REST)
    onset = sim_on - exp_on if sim_on is not None and exp_on is not None else None
    if len(near) == 1:
        j, how = near[0], "the highest correlation"
    elif onset is not None:
        j = min(near, key=lambda i: abs(lags[i] - onset))
        how = "the start of motion"
    else:
        j = min(near, key=lambda i: (abs(lags[i]), -curve[i]))
        how = "the smallest offset"
    # refine: the simulation is dense, so the correlation is a smooth function of a
    # continuous tau; maximise it between the neighbouring grid lags
    from scipy.optimize import minimize_scalar
    res = minimize_scalar(lambda tau: -match.score(tau, k), bounds=(lags[j] - h, lags[j] + h),
                          method="bounded", options={"xatol": 1e-4})
    tau, corr = float(res.x), -float(res.fun)
    others = [float(curve[i]) for i in peaks if i != j and np.isfinite(curve[i])]
    margin = corr - max(others) if others else 1.0
    return OffsetEstimate(tau, corr, k, tuple((float(lags[i]), float(curve[i])) for i in near),
                          float(margin), len(near) > 1, how, onset)


def fit_se2(p_from: np.ndarray, th_from: np.ndarray, p_to: np.ndarray, th_to: np.ndarray,
            length_scale: float) -> tuple[float, float, float]:
    """The rigid motion (x0, y0, phi) taking poses ``from`` onto poses ``to`` in the least-
    squares sense: minimises sum |R(phi) p_from + (x0, y0) - p_to|^2 +
    length_scale^2 sum (th_from + phi - th_to)^2.

    Parameters
    ----------
    p_from : numpy.ndarray, shape (n, 2)
        Positions to move [m].
    th_from : numpy.ndarray, shape (n,)
        Their headings [rad].
    p_to : numpy.ndarray, shape (n, 2)
        Target positions [m].
    th_to : numpy.ndarray, shape (n,)
        Target headings [rad].
    length_scale : float
        Weight of the heading error, as a length [m] (0: positions only).
    """
    from scipy.optimize import minimize_scalar
    a = p_from - p_from.mean(axis=0)
    b = p_to - p_to.mean(axis=0)
    C = float(np.sum(a * b))
    S = float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]))
    dth = th_to - th_from
    phi_h = float(np.mean(dth))
    n = len(dth)
    w = length_scale**2

    def cost(phi: float) -> float:
        return -2.0 * (C * math.cos(phi) + S * math.sin(phi)) + w * float(np.sum((dth - phi) ** 2))

    res = minimize_scalar(cost, bounds=(phi_h - math.pi, phi_h + math.pi), method="bounded",
                          options={"xatol": 1e-10})
    phi = float(res.x)
    # the bounded search may miss a better basin of the position term; try its optimum too
    if n and (C or S):
        phi_p = math.atan2(S, C)
        phi_p += 2 * math.pi * round((phi_h - phi_p) / (2 * math.pi))
        if cost(phi_p) < cost(phi):
            res2 = minimize_scalar(cost, bounds=(phi_p - 0.5, phi_p + 0.5), method="bounded")
            phi = float(res2.x)
    d = p_to.mean(axis=0) - _rot(phi) @ p_from.mean(axis=0)
    return float(d[0]), float(d[1]), phi


CYCLE_SLACK = 0.02   # a common time this fraction of a period short of n cycles holds n


def _cycles(poses_at: Any, t0: float, t1: float, period: float) -> CycleStats | None:
    """Per-cycle motion over the whole cycles in [t0, t1]. A common time a sample short
    of n periods (an estimated offset a hair from zero) still counts n cycles: the last
    cycle then ends at t1, at most CYCLE_SLACK of a period early."""
    n = int(math.floor((t1 - t0) / period + CYCLE_SLACK))
    if n < 1:
        return None
    times = np.minimum(t0 + period * np.arange(n + 1), t1)
    P = poses_at(times)
    d = np.diff(P[:, :2], axis=0)
    dth = np.diff(P[:, 2])
    ok = np.all(np.isfinite(d), axis=1) & np.isfinite(dth)
    if not np.any(ok):
        return None
    # "forward": along the cycle's mean heading (an undulating gait swings about it)
    sub = times[:-1, None] + period * (np.arange(16) + 0.5)[None, :] / 16
    th_sub = poses_at(sub.ravel())[:, 2].reshape(sub.shape)
    fin = np.isfinite(th_sub)
    cnt = fin.sum(axis=1)
    th_mean = np.where(cnt > 0, np.where(fin, th_sub, 0.0).sum(axis=1) / np.maximum(cnt, 1),
                       np.nan)
    fwd = d[:, 0] * np.cos(th_mean) + d[:, 1] * np.sin(th_mean)
    ok &= np.isfinite(fwd)
    return CycleStats(int(ok.sum()), float(np.mean(np.hypot(d[ok, 0], d[ok, 1]))),
                      float(np.mean(d[ok, 0])), float(np.mean(d[ok, 1])),
                      float(np.mean(fwd[ok])), float(np.mean(dth[ok])))


def _summary_period(source: str) -> tuple[float, str] | None:
    """The ``period`` of the simulation's JSON summary ``NAME.json`` beside ``NAME.csv``
    (``simulate --out NAME.csv --json NAME.json``), if there is one."""
    if not source or not source.lower().endswith(".csv"):
        return None
    p = Path(source).with_suffix(".json")
    try:
        import json
        data = json.loads(p.read_text())
        v = float(data["period"])
    except (OSError, ValueError, KeyError, TypeError, UnicodeDecodeError):
        return None
    if not (v > 0 and math.isfinite(v)):
        return None
    return v, f"the simulation's summary {p.name}"


def _period(sim: Experiment, options: CompareOptions) -> tuple[float, str]:
    if options.period is not None:
        return options.period, "the options"
    for key in PERIOD_KEYS:
        if key in sim.meta:
            try:
                v = float(sim.meta[key].split()[0])
            except (ValueError, IndexError):
                continue
            if v > 0 and math.isfinite(v):
                return v, f"the simulation's '{key}' metadata"
    summary = _summary_period(sim.source)
    if summary is not None:
        return summary
    if "gait" in sim.meta:
        try:
            from ..gaits import get_gait
            return float(get_gait(sim.meta["gait"].split()[0]).period), \
                f"gait {sim.meta['gait'].split()[0]!r}"
        except Exception:  # not a built-in gait name; fall through
            pass
    return 1.0, "the default (no period in the simulation file)"


def compare(sim: Experiment, exp: Experiment,
            options: CompareOptions = CompareOptions()) -> Comparison:
    """Align an experiment with a simulation and measure how far apart they are.

    Parameters
    ----------
    sim : Experiment
        The simulated run (e.g. ``read_experiment("sim.csv")``, or
        ``Experiment.from_trajectory(traj)``).
    exp : Experiment
        The tracked run.
    options : CompareOptions
        Alignment and per-cycle settings.

    Returns
    -------
    Comparison
    """
    notes: list[str] = []
    period, period_src = _period(sim, options)
    est = None
    if options.time_offset is None:
        est = find_time_offset(sim, exp, options, period)
        tau, corr, k = est.tau, est.correlation, est.branch
        estimated = True
        if corr < 0.5:
            notes.append(f"the velocities correlate weakly ({corr:.2f}); the time offset "
                         "may be wrong; give it with --time-offset if you know it")
        if est.ambiguous:
            peaks = ", ".join(f"{c[0]:+.2f}" for c in est.candidates)
            spacing = np.diff([c[0] for c in est.candidates])
            why = (f" (about {float(np.median(spacing)):.2f} s apart; the gait period is "
                   f"{period:g} s)" if len(spacing) else "")
            notes.append(f"the time offset is ambiguous: the velocity correlation has "
                         f"near-equal peaks at {peaks} s{why}; chose {est.resolved_by}"
                         f"{'' if est.onset is None else f' ({est.onset:+.2f} s)'}; give "
                         "--time-offset if the runs did not start that way")
    else:
        tau, estimated = options.time_offset, False
        k, corr = 0, math.nan
        if options.branch:
            k, corr = _VelocityMatch(sim, exp, options).branch(tau)
    branch = -k * 0.5 * math.pi
    branch -= 2 * math.pi * round(branch / (2 * math.pi))
    e = exp.shifted(tau)
    if branch:
        e = Experiment(e.t, e.x, e.y, e.theta + branch, e.meta, e.extra, e.dropped, e.source)
    t_lo = max(sim.t[0], e.t[0])
    t_hi = min(sim.t[-1], e.t[-1])
    if t_hi <= t_lo:
        raise RollerbladerError(f"compare: with a time offset of {tau:+.3f} s the runs do "
                                "not overlap")
    # pose alignment
    # (a sample a hundredth of a sample interval past an end, as an estimated offset a
    # hair from zero puts one, still counts, against the simulation's end pose)
    slack = max(1e-9, 0.01 * exp.sample_interval)
    if options.align == "none":
        g = (0.0, 0.0, 0.0)
    else:
        if options.align == "start":
            sel = (e.t >= sim.t[0] - 1.0) & (e.t <= sim.t[0] + options.align_window + slack)
            if not np.any(sel):
                sel = (e.t >= t_lo) & (e.t <= t_lo + max(options.align_window, 1e-9))
                notes.append(f"the experiment starts {t_lo - sim.t[0]:.2f} s into the "
                             "simulation; aligned there")
            if not np.any(sel):
                sel = np.zeros(len(e.t), dtype=bool)
                sel[np.argmin(np.abs(e.t - t_lo))] = True
        else:
            sel = (e.t >= t_lo) & (e.t <= t_hi)
        s_p = _sim_at(sim, np.clip(e.t[sel], None, sim.t[-1]))
        g = fit_se2(np.column_stack([e.x[sel], e.y[sel]]), e.theta[sel], s_p[:, :2],
                    s_p[:, 2], options.length_scale)
    aligned = e.transformed(*g)
    # the experiment's pose at the simulation's start, in the floor frame
    Rinv = _rot(-g[2])
    s0 = _sim_at(sim, np.array([sim.t[0]]))[0]
    p0 = Rinv @ (s0[:2] - np.array(g[:2]))
    start_pose = (float(p0[0]), float(p0[1]), _wrap(s0[2] - g[2]))
    # measures at the experiment's samples in the common time
    common = (aligned.t >= t_lo - slack) & (aligned.t <= t_hi + slack)
    if common.sum() < 2:
        raise RollerbladerError("compare: fewer than 2 experiment samples in the common time")
    te = aligned.t[common]
    pe = np.column_stack([aligned.x[common], aligned.y[common]])
    the = aligned.theta[common]
    ps = _sim_at(sim, np.minimum(te, sim.t[-1]))
    gap = pe - ps[:, :2]
    dist = np.hypot(gap[:, 0], gap[:, 1])
    dth = the - ps[:, 2]
    A = np.column_stack([te - te.mean(), np.ones_like(te)])
    drift = float(np.linalg.lstsq(A, dth, rcond=None)[0][0])
    shape = _distance_to_path(pe, sim)
    sim_c = _cycles(lambda t: _sim_at(sim, t), t_lo, t_hi, period)
    exp_c = _cycles(lambda t: aligned.at(t, max_gap=options.max_gap), t_lo, t_hi, period)
    if sim_c is None or exp_c is None:
        notes.append(f"the common time {t_hi - t_lo:.2f} s holds no whole cycle of "
                     f"{period:g} s")
        sim_c = exp_c = None
    if exp.dropped:
        notes.append(f"{exp.dropped} row(s) of the experiment file were left out on reading")
    gaps = exp.gaps()
    if gaps:
        longest = max(b - a for a, b in gaps)
        notes.append(f"the experiment has {len(gaps)} gap(s) in its samples, the longest "
                     f"{longest:.2f} s")
    return Comparison(
        time_offset=float(tau), time_offset_estimated=estimated, correlation=float(corr),
        branch_offset=float(branch), transform=(float(g[0]), float(g[1]), _wrap(g[2])),
        start_pose=start_pose, align=options.align, overlap=(float(t_lo), float(t_hi)),
        samples=int(common.sum()), final_gap=float(dist[-1]),
        final_gap_xy=(float(gap[-1, 0]), float(gap[-1, 1])),
        final_gap_heading=float(dth[-1]), rms_path_gap=float(np.sqrt(np.mean(dist**2))),
        rms_shape_gap=float(np.sqrt(np.mean(shape**2))), max_shape_gap=float(shape.max()),
        heading_drift_rate=drift, period=float(period), period_source=period_src,
        sim_cycle=sim_c, exp_cycle=exp_c, notes=tuple(notes), offset=est, sim=sim,
        aligned=aligned)


def _distance_to_path(p: np.ndarray, sim: Experiment) -> np.ndarray:
    """Distance [m] of points from the simulated path (a polyline, densified)."""
    from scipy.spatial import cKDTree
    xy = np.column_stack([sim.x, sim.y])
    seg = np.hypot(*np.diff(xy, axis=0).T)
    total = float(seg.sum())
    if total <= 0:
        return np.hypot(p[:, 0] - xy[0, 0], p[:, 1] - xy[0, 1])
    s = np.concatenate([[0.0], np.cumsum(seg)])
    keep = np.concatenate([[True], np.diff(s) > 0])
    s, xy = s[keep], xy[keep]
    step = min(0.002, total / 10)
    sq = np.arange(0.0, total + step, step)
    dense = np.column_stack([np.interp(sq, s, xy[:, 0]), np.interp(sq, s, xy[:, 1])])
    d, _ = cKDTree(dense).query(p)
    return np.asarray(d, dtype=float)


def compare_files(sim_path: str | Path, exp_path: str | Path,
                  options: CompareOptions = CompareOptions()) -> Comparison:
    """:func:`compare` on two files.

    Parameters
    ----------
    sim_path, exp_path : str or path
        The simulation CSV and the experiment CSV (read by
        :func:`~.experiment.read_experiment`).
    options : CompareOptions
        Alignment and per-cycle settings.
    """
    return compare(read_experiment(sim_path), read_experiment(exp_path), options)


