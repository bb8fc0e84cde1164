"""Gait families for control: gaits synthesised over a grid of targets, stored with what
they achieve, and interpolated for a commanded motion per cycle.

:func:`synthesize_family` solves the grid in waves outward from its middle point: each
member starts from an already solved neighbour (continuation), so that neighbours lie on
the same branch of solutions and their parameters interpolate well; the members of a
wave are solved in parallel on the sweep engine (Dask). A target of zero size is the
family's still gait (a neighbour with its motion taken out). :class:`GaitFamily` stores
the grid (``family.json``, ``members.csv`` and one gait file per member) and
:meth:`GaitFamily.gait` interpolates the parameters multilinearly within a grid cell.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import tempfile
from contextlib import nullcontext
from dataclasses import dataclass
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from .._io import dumps_toml
from .._validation import ParameterError, RollerbladerError, finite, read_text
from ..gaits import Gait
from ..model.robot import Robot
from .families import Family
from .families import family as make_family
from .limits import Limits
from .objective import Join
from .search import DEFAULT_BUDGET, UnreachableTarget, check_budget, synthesize
from .target import Target, size

AXES = ("dx", "dy", "dtheta")
MAX_MEMBERS = 400
FORMAT = "rollerblader-gait-family/1"


@dataclass(frozen=True)
class Member:
    """One grid point of a family.

    Attributes
    ----------
    index : tuple of int
        Its position on the grid (one index per axis of ``AXES``).
    target : numpy.ndarray
        (dx [m], dy [m], dtheta [rad]) per cycle asked for.
    x : numpy.ndarray or None
        The gait's parameters (None if the target was not reached).
    achieved : numpy.ndarray
        What the exact simulation gives (for an unreached target: the closest found).
    status : str
        ``ok``, ``still`` (zero target) or ``unreachable``.
    relative_error : float
        Size of ``achieved - target`` over the target's (0 for ``still``).
    simulations : int
        Simulations the member took.
    """

    index: tuple[int, ...]
    target: np.ndarray
    x: np.ndarray | None
    achieved: np.ndarray
    status: str
    relative_error: float
    simulations: int = 0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready form (:meth:`from_dict` reads it back)."""
        return {"index": list(self.index), "target": self.target.tolist(),
                "x": None if self.x is None else self.x.tolist(),
                "achieved": [None if math.isnan(v) else float(v) for v in self.achieved],
                "status": self.status, "relative_error": _json_float(self.relative_error),
                "simulations": self.simulations}

    @classmethod
    def from_dict(cls, d: dict) -> Member:
        """A member from :meth:`to_dict`'s form.

        Parameters
        ----------
        d : dict
            The form.
        """
        return cls(tuple(d["index"]), np.array(d["target"], dtype=float),
                   None if d["x"] is None else np.array(d["x"], dtype=float),
                   np.array([math.nan if v is None else v for v in d["achieved"]],
                            dtype=float), d["status"],
                   math.inf if d["relative_error"] is None else d["relative_error"],
                   int(d.get("simulations", 0)))


def _json_float(v: float) -> float | None:
    return None if not math.isfinite(v) else float(v)


def parse_grid(text: str, flag: str = "--grid") -> dict[str, tuple[float, ...]]:
    """Axes from ``"DX=0:0.4:9,DTHETA=-1:1:9"`` (START:STOP:NUM, or a single VALUE).

    Parameters
    ----------
    text : str
        Comma-separated ``NAME=START:STOP:NUM`` entries; names DX, DY, DTHETA.
    flag : str, optional
        The option's name in messages.
    """
    out: dict[str, tuple[float, ...]] = {}
    for part in str(text).split(","):
        name, eq, spec = part.partition("=")
        key = name.strip().lower()
        if not eq or key not in AXES:
            raise ParameterError(flag, text, "NAME=START:STOP:NUM entries separated by commas,"
                                 " NAME one of DX, DY, DTHETA")
        if key in out:
            raise ParameterError(flag, text, f"each axis once ({name.strip()} twice)")
        bits = spec.split(":")
        try:
            if len(bits) == 1:
                out[key] = (float(bits[0]),)
                continue
            if len(bits) != 3:
                raise ValueError
            a, b, n = float(bits[0]), float(bits[1]), int(bits[2])
        except ValueError:
            raise ParameterError(f"{flag} ({name.strip()})", spec,
                                 "START:STOP:NUM (NUM a whole number) or one VALUE") from None
        if not 1 <= n <= 41:
            raise ParameterError(f"{flag} ({name.strip()} NUM)", n, "a whole number 1..41")
        out[key] = tuple(float(v) for v in np.linspace(a, b, n))
    for key in AXES:
        out.setdefault(key, (0.0,))
    total = math.prod(len(v) for v in out.values())
    if total > MAX_MEMBERS:
        raise ParameterError(flag, f"{total} grid points", f"at most {MAX_MEMBERS}")
    return {k: out[k] for k in AXES}


@dataclass(frozen=True, eq=False)
class GaitFamily:
    """Gaits over a grid of targets per cycle.

    Attributes
    ----------
    family : Family
        The gait family the members belong to.
    axes : dict of str to tuple of float
        Grid values of ``dx`` [m], ``dy`` [m] and ``dtheta`` [rad] (one value: a fixed
        component).
    members : tuple of Member
        One per grid point, in C order over ``AXES``.
    cost : str
        The cost the members minimise.
    from_rest : int or None
        The targets' mode (see :class:`~rollerblader.synthesis.Target`).
    robot : Robot
        The robot they were synthesised for.
    join : Join or None
        The boundary shape (rates zero) every member begins and ends its cycles at, so
        that members follow one another at cycle boundaries (two-blade families).
    """

    family: Family
    axes: dict[str, tuple[float, ...]]
    members: tuple[Member, ...]
    cost: str = "energy"
    from_rest: int | None = None
    robot: Robot = Robot()
    join: Join | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(self.axes[a]) for a in AXES)

    def member(self, index: tuple[int, ...]) -> Member:
        """The member at grid ``index``.

        Parameters
        ----------
        index : tuple of int
            One index per axis.
        """
        return self.members[int(np.ravel_multi_index(index, self.shape))]

    @property
    def reached(self) -> int:
        """Members whose target was reached (``ok`` or ``still``)."""
        return sum(m.x is not None for m in self.members)

    def parameters(self, dx: float, dy: float, dtheta: float) -> np.ndarray:
        """The family parameters for a motion per cycle, interpolated multilinearly
        between the members at the corners of the grid cell that holds it.

        Parameters
        ----------
        dx, dy : float
            Displacement per cycle forward and left [m].
        dtheta : float
            Turn per cycle [rad].

        Raises
        ------
        ParameterError
            Outside the grid, or a corner of its cell was not reached.
        """
        want = {"dx": dx, "dy": dy, "dtheta": dtheta}
        lo_idx, weights = [], []
        for a in AXES:
            v = finite(a, want[a])
            grid = np.array(self.axes[a])
            if len(grid) == 1:
                if abs(v - grid[0]) > 1e-9 * max(1.0, abs(grid[0])):
                    raise ParameterError(a, v, f"{grid[0]:g} (the family's only value)")
                lo_idx.append(0)
                weights.append(0.0)
                continue
            if not grid[0] - 1e-12 <= v <= grid[-1] + 1e-12:
                raise ParameterError(a, v, f"within the family's grid {grid[0]:g}..{grid[-1]:g}")
            i = int(np.clip(np.searchsorted(grid, v, side="right") - 1, 0, len(grid) - 2))
            lo_idx.append(i)
            weights.append(float((v - grid[i]) / (grid[i + 1] - grid[i])))
        out = 0.0
        for corner in product((0, 1), repeat=3):
            w = 1.0
            idx = []
            for k, c in enumerate(corner):
                if len(self.axes[AXES[k]]) == 1:
                    if c:
                        w = 0.0
                    idx.append(0)
                    continue
                w *= weights[k] if c else 1.0 - weights[k]
                idx.append(lo_idx[k] + c)
            if w == 0.0:
                continue
            m = self.member(tuple(idx))
            if m.x is None:
                raise ParameterError("target", f"({dx:g}, {dy:g}, {dtheta:g})",
                                     "a motion whose grid cell's members were all reached "
                                     f"(member {tuple(idx)}, target "
                                     f"{np.round(m.target, 4).tolist()}, was not)")
            out = out + w * m.x
        return np.asarray(out, dtype=float)

    def corners(self, dx: float, dy: float, dtheta: float) -> list[np.ndarray]:
        """The parameters of the reached members at the corners of the grid cell that
        holds a motion, nearest first.

        Parameters
        ----------
        dx, dy : float
            Displacement per cycle forward and left [m].
        dtheta : float
            Turn per cycle [rad].
        """
        want = np.array([dx, dy, dtheta])
        spans = np.array([max(np.ptp(self.axes[a]), 1e-9) for a in AXES])
        ranges = []
        for k, a in enumerate(AXES):
            grid = np.array(self.axes[a])
            if len(grid) == 1:
                ranges.append([0])
                continue
            i = int(np.clip(np.searchsorted(grid, want[k], side="right") - 1, 0,
                            len(grid) - 2))
            ranges.append([i, i + 1])
        found = [self.member(idx) for idx in product(*ranges)]
        found = [m for m in found if m.x is not None]
        found.sort(key=lambda m: float(np.linalg.norm((m.target - want) / spans)))
        return [m.x for m in found]

    def gait(self, dx: float, dy: float, dtheta: float, name: str = "family", *,
             refine: bool = True, tolerance: float = 1e-3, strict: bool = False) -> Gait:
        """The gait for a motion per cycle: interpolated (see :meth:`parameters`), then
        refined onto the target by the synthesis' reach step from there (or, if that
        fails, from each member at the cell's corners, nearest first).

        Interpolated parameters alone miss: the displacement is not linear in them, and
        for two-blade gaits the interpolated gait is in general not periodic (its momentum
        drifts from cycle to cycle). The refinement takes a few Jacobians (tens of
        simulations, well under a second for two-blade gaits).

        Parameters
        ----------
        dx, dy : float
            Displacement per cycle forward and left [m].
        dtheta : float
            Turn per cycle [rad].
        name : str, optional
            The gait's name.
        refine : bool, optional
            Refine the interpolated gait onto the target (default).
        tolerance : float, optional
            Relative error the refinement must reach.
        strict : bool, optional
            Raise :class:`~rollerblader.synthesis.UnreachableTarget` if no refinement
            reaches the target (default: return the interpolated gait).
        """
        x = self.parameters(dx, dy, dtheta)
        desc = (f"from the {self.family.name} family for ({dx:g} m, {dy:g} m, "
                f"{dtheta:g} rad) per cycle")
        if not refine or size(np.array([dx, dy, dtheta])) < 1e-4:
            return self.family.gait(x, name, "interpolated " + desc)
        last = None
        for start in [x, *self.corners(dx, dy, dtheta)]:
            try:
                res = synthesize(Target(dx, dy, dtheta, self.from_rest), self.family,
                                 robot=self.robot, cost=self.cost, start=start,
                                 choose=False, tolerance=tolerance, join=self.join,
                                 check=False)
                return self.family.gait(res.x, name, "refined " + desc)
            except UnreachableTarget as exc:
                last = exc
        if strict:
            raise last
        return self.family.gait(x, name, "interpolated " + desc)

    # -- storage ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        fam = self.family
        return {"format": FORMAT, "family": fam.name, "order": getattr(fam, "order", 1),
                "period": fam.period, "cost": self.cost, "from_rest": self.from_rest,
                "robot": self.robot.to_dict(), "axes": {a: list(v) for a, v in self.axes.items()},
                "join": None if self.join is None else list(self.join.shape),
                "parameter_names": list(fam.names),
                "members": [m.to_dict() for m in self.members]}

    def save(self, folder: str | Path) -> Path:
        """Write the family to a new (or empty) ``folder``: ``family.json``,
        ``members.csv`` and ``gaits/NNNN.toml`` per reached member, whole or not at all.

        Parameters
        ----------
        folder : str or Path
            The folder.
        """
        folder = Path(folder)
        if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
            raise ParameterError("family folder", str(folder), "a new or empty folder")
        parent = folder.resolve().parent
        if not parent.is_dir():
            raise ParameterError("family folder", str(folder), "a folder whose parent exists")
        tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=parent))
        try:
            (tmp / "gaits").mkdir()
            (tmp / "family.json").write_text(json.dumps(self.to_dict(), indent=1))
            with open(tmp / "members.csv", "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["member", "target_dx", "target_dy", "target_dtheta",
                            "achieved_dx", "achieved_dy", "achieved_dtheta", "status",
                            "relative_error", "gait_file"])
                for k, m in enumerate(self.members):
                    gfile = f"gaits/{k:04d}.toml" if m.x is not None else ""
                    w.writerow([k, *(f"{v:.9g}" for v in m.target),
                                *(f"{v:.9g}" for v in m.achieved), m.status,
                                f"{m.relative_error:.3g}", gfile])
                    if m.x is not None:
                        t = m.target
                        g = self.family.gait(m.x, f"family-{k:04d}",
                                             f"{self.family.name} family member for ({t[0]:g}"
                                             f" m, {t[1]:g} m, {t[2]:g} rad) per cycle")
                        (tmp / gfile).write_text(dumps_toml(g.to_dict()))
            if folder.exists():
                folder.rmdir()
            os.replace(tmp, folder)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return folder

    @classmethod
    def load(cls, folder: str | Path) -> GaitFamily:
        """Read a family written by :meth:`save`.

        Parameters
        ----------
        folder : str or Path
            The family's folder.
        """
        path = Path(folder) / "family.json"
        text = read_text(path, "gait family", "the JSON a synthesize-family run writes")
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise RollerbladerError(f"{path}: not a gait family's JSON ({exc})") from None
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise RollerbladerError(f"{path}: not a gait family (format {FORMAT!r} expected)")
        fam = make_family(d["family"], order=d["order"], period=d["period"])
        return cls(fam, {a: tuple(d["axes"][a]) for a in AXES},
                   tuple(Member.from_dict(m) for m in d["members"]), d["cost"],
                   d["from_rest"], Robot.from_dict(d["robot"]),
                   None if d.get("join") is None else Join(tuple(d["join"])))


def _solve(job: tuple) -> Member:
    """Synthesise one member (a Dask task; module level so that it pickles)."""
    (robot, fam, index, target_vec, from_rest, cost, limits, tolerance, seed, start, join,
     budget) = job
    try:
        t = Target(*target_vec, from_rest=from_rest)
    except ParameterError:
        return Member(index, np.asarray(target_vec), None, np.full(3, np.nan), "unreachable",
                      math.inf)
    try:
        res = synthesize(t, fam, robot=robot, cost=cost, limits=limits, seed=seed,
                         tolerance=tolerance, start=start, join=join, budget=budget,
                         check=False)
    except UnreachableTarget as exc:
        if start is not None:  # the neighbour's branch failed: try the usual seeds
            return _solve((robot, fam, index, target_vec, from_rest, cost, limits, tolerance,
                           seed, None, join, budget))
        r = exc.closest
        return Member(index, t.vector, None, r.achieved, "unreachable", r.relative_error,
                      r.simulations)
    return Member(index, t.vector, res.x, res.achieved, "ok", res.relative_error,
                  res.simulations)


def synthesize_family(family: Family | str, axes: dict[str, tuple[float, ...]] | str, *,
                      robot: Robot | None = None, order: int = 1, period: float = 1.0,
                      cost: str = "energy", from_rest: int | None = None,
                      limits: Limits | None = None, tolerance: float = 1e-3, seed: int = 0,
                      workers: int | None = None, scheduler: str | None = None,
                      client: Any = None, progress: bool = False,
                      join: Join | None = None, budget: int = DEFAULT_BUDGET) -> GaitFamily:
    """Synthesise a gait for every target of a grid (see the module's notes).

    Parameters
    ----------
    family : Family or str
        The family, or its name (built with ``order`` and ``period``).
    axes : dict or str
        Grid values per axis (``dx``, ``dy``, ``dtheta``), or a ``--grid`` text
        (:func:`parse_grid`).
    robot : Robot, optional
        The robot (default: the reference robot).
    order, period : optional
        Fourier order and period [s] of a family named by string.
    cost : str, optional
        What each member minimises (see :func:`~rollerblader.synthesis.synthesize`).
    from_rest : int, optional
        The targets' mode: the first N cycles from rest (default: periodic).
    limits : Limits, optional
        The prototype (default: the shipped leg at 4.8 V).
    tolerance : float, optional
        Largest accepted relative error per member.
    seed : int, optional
        Seed of the searches' random starting points.
    workers : int, optional
        Worker processes of the local Dask cluster (default one per core); 1 runs in
        this process without Dask.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler to run on instead.
    client : distributed.Client, optional
        An existing Dask client (left open).
    progress : bool, optional
        Show a progress bar over the members.
    join : Join, optional
        A boundary shape every member begins its cycles at with its rates zero, so that a
        controller can switch members at cycle boundaries (two-blade families; give them
        order >= 2: order 1 has no freedom left once the 8 boundary equations hold).
    budget : int, optional
        Simulations each member's search may run (see
        :func:`~rollerblader.synthesis.synthesize`; a count, so the same call gives the same
        family on any machine).

    Returns
    -------
    GaitFamily
        Unreached members are kept, with status ``unreachable`` and the closest motion.
    """
    from .._progress import progress_bar
    from ..parallel import EngineOptions, connect, map_chunks

    fam = make_family(family, order=order, period=period) if isinstance(family, str) \
        else family
    budget = check_budget(budget)
    grid = parse_grid(axes) if isinstance(axes, str) else {a: tuple(axes.get(a, (0.0,)))
                                                            for a in AXES}
    robot = robot or Robot()
    limits = limits or Limits()
    shape = tuple(len(grid[a]) for a in AXES)
    indices = list(np.ndindex(*shape))
    targets = {i: np.array([grid[a][k] for a, k in zip(AXES, i, strict=True)])
               for i in indices}
    zero = {i for i in indices if size(targets[i]) < 1e-4}
    todo = [i for i in indices if i not in zero]
    if not todo:
        raise ParameterError("grid", grid, "at least one target of non-zero size")
    middle = np.array(shape) // 2
    first = min(todo, key=lambda i: (int(np.abs(np.array(i) - middle).max()),
                                     -size(targets[i])))
    dist = {i: int(np.abs(np.array(i) - np.array(first)).max()) for i in todo}
    solved: dict[tuple[int, ...], Member] = {}
    local = workers == 1 and scheduler is None and client is None
    bar = progress_bar(len(indices), f"synthesize-family {fam.name}", "gait", show=progress)

    def run(jobs):
        if local:
            return [_solve(j) for j in jobs]
        return map_chunks(_solve, jobs, options=EngineOptions(client=cl, chunk_size=1),
                          desc="synthesize")

    try:
        engine = (nullcontext(None) if local else
                  connect(EngineOptions(scheduler=scheduler, workers=workers, client=client)))
        with engine as cl:
            for wave in range(max(dist.values()) + 1):
                members = [i for i in todo if dist[i] == wave]
                jobs = []
                for i in members:
                    near = [solved[j] for j in solved if solved[j].x is not None
                            and int(np.abs(np.array(i) - np.array(j)).max()) == 1]
                    start = near[0].x if near else None
                    jobs.append((robot, fam, i, tuple(targets[i]), from_rest, cost, limits,
                                 tolerance, seed, start, join, budget))
                for m in run(jobs):
                    solved[m.index] = m
                    bar.update(1)
    finally:
        bar.close()
    ref = next((m.x for m in solved.values() if m.x is not None), None)
    for i in zero:
        solved[i] = (Member(i, targets[i], fam.still(ref), np.zeros(3), "still", 0.0)
                     if ref is not None else
                     Member(i, targets[i], None, np.full(3, np.nan), "unreachable", math.inf))
    return GaitFamily(fam, grid, tuple(solved[i] for i in indices), cost, from_rest, robot,
                      join)


__all__ = ["GaitFamily", "Member", "parse_grid", "synthesize_family"]
