"""The sweep specification (a TOML file) and the list of runs it stands for.

::

    gait = "asymmetric"          # a built-in gait or a gait file (relative to this file)
    robot = "robot.toml"         # optional robot file; default: the reference robot
    cycles = 10                  # gait cycles per run
    formulation = "reduced"      # optional: "reduced" (default) or "full"
    rate = 100.0                 # optional: output sampling rate [Hz], default 100
    rtol = 1e-10                 # optional: integrator tolerances (default: the
    atol = 1e-12                 #   simulator's, rollerblader.simulation.SolverOptions)
    [grid]                       # every combination (a full factorial) ...
    "left.gamma.amplitude" = [0.1, 0.2, 0.3]
    "right.d.phase" = { start = 0.0, stop = 6.283185307179586, num = 8 }
    [sample]                     # ... or n random points, uniform in each range
    n = 100
    seed = 1
    "robot.M" = [3.0, 6.0]

Everything is checked when the spec is loaded: every run's gait and robot are built
through the package's validators, so a bad spec is refused before any work starts.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError, check_keys, finite, read_toml
from . import params

SPEC_KEYS = {"gait", "robot", "cycles", "formulation", "rate", "rtol", "atol", "grid",
             "sample"}
# the simulator's formulations (rollerblader.simulation.FORMULATIONS; repeated here so that
# reading a spec does not load the compiled kernels: a test checks they agree)
FORMULATIONS = ("reduced", "full")
MAX_RUNS = 1_000_000
MAX_CYCLES = 1e5


@dataclass(frozen=True)
class Axis:
    """One varied parameter.

    Parameters
    ----------
    path : str
        Its path in the gait file or ``robot.<key>``.
    values : tuple of float
        The grid values (a ``[grid]`` axis), in order.
    low, high : float
        The sampling range (a ``[sample]`` axis).
    unit : str
        Its unit ("rad", "m", "s", "kg", ...).
    """

    path: str
    values: tuple[float, ...] = ()
    low: float = math.nan
    high: float = math.nan
    unit: str = ""


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, checked sweep specification.

    Parameters
    ----------
    gait_name : str
        The ``gait`` entry as written (a built-in name or a file).
    gait : dict
        The base gait table (file form, see :mod:`rollerblader.sweep.params`).
    robot : dict
        The base robot table ``{M, Ic, Ip, m, b}`` [kg, kg m^2, kg m^2, kg, m].
    cycles : float
        Gait cycles per run.
    formulation : str
        "reduced" or "full".
    rate : float
        Output sampling rate [Hz].
    tolerances : dict
        ``rtol``/``atol`` given in the spec (the simulator's defaults otherwise).
    kind : str
        "grid" or "sample".
    axes : tuple of Axis
        The varied parameters, in the order of the spec.
    n, seed : int
        Number of points and seed of a ``[sample]`` spec (0 for a grid).
    text : str
        The spec file's text (copied into the output folder).
    """

    gait_name: str
    gait: dict
    robot: dict
    cycles: float
    formulation: str
    rate: float
    tolerances: dict
    kind: str
    axes: tuple[Axis, ...]
    n: int = 0
    seed: int = 0
    text: str = field(default="", compare=False)

    @property
    def paths(self) -> list[str]:
        """The varied parameters' paths, in spec order."""
        return [a.path for a in self.axes]

    @property
    def n_runs(self) -> int:
        """How many runs the spec stands for."""
        if self.kind == "sample":
            return self.n
        return math.prod(len(a.values) for a in self.axes)

    @property
    def duration(self) -> float:
        """Simulated time of one run [s] (``cycles`` times the base gait's period; a
        run that varies ``period`` has its own)."""
        return self.cycles * float(self.gait.get("period", 1.0))

    def runs(self) -> list[dict[str, float]]:
        """Each run's parameter values ``{path: value}``, in a fixed order: a grid's
        combinations with the last axis varying fastest; a sample's points as drawn by
        ``numpy.random.default_rng(seed)`` (one row of ``uniform(low, high)`` per point,
        one column per axis in spec order)."""
        if self.kind == "grid":
            return [dict(zip(self.paths, combo, strict=True))
                    for combo in itertools.product(*(a.values for a in self.axes))]
        rng = np.random.default_rng(self.seed)
        lo = np.array([a.low for a in self.axes])
        hi = np.array([a.high for a in self.axes])
        pts = rng.uniform(lo, hi, size=(self.n, len(self.axes)))
        return [dict(zip(self.paths, (float(v) for v in row), strict=True)) for row in pts]

    def describe(self) -> dict[str, Any]:
        """What defines the runs (JSON-ready), compared on ``--resume``."""
        axes = [{"path": a.path, "values": list(a.values)} if self.kind == "grid"
                else {"path": a.path, "low": a.low, "high": a.high} for a in self.axes]
        return {"gait": self.gait, "robot": self.robot, "cycles": self.cycles,
                "formulation": self.formulation, "rate": self.rate,
                "tolerances": self.tolerances, "kind": self.kind,
                "n": self.n, "seed": self.seed, "axes": axes}


def _grid_values(path: str, entry: Any, where: str) -> tuple[float, ...]:
    w = f"{where}.{path}"
    if isinstance(entry, list):
        if not entry:
            raise ParameterError(w, entry, "a non-empty list of numbers")
        vals = tuple(finite(f"{w}[{i}]", v) for i, v in enumerate(entry))
    elif isinstance(entry, dict):
        check_keys(w, entry, {"start", "stop", "num"}, {"start", "stop", "num"})
        start = finite(w + ".start", entry["start"])
        stop = finite(w + ".stop", entry["stop"])
        num = entry["num"]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_RUNS:
            raise ParameterError(w + ".num", num, f"a whole number in 1..{MAX_RUNS}")
        vals = tuple(float(v) for v in np.linspace(start, stop, num))
    else:
        raise ParameterError(w, entry, "a list of numbers or a table {start, stop, num}")
    if len(set(vals)) != len(vals):
        dup = next(v for v in vals if vals.count(v) > 1)
        raise ParameterError(w, vals, f"distinct values (got {dup!r} more than once)")
    return vals


def _sample_range(path: str, entry: Any, where: str) -> tuple[float, float]:
    w = f"{where}.{path}"
    if not isinstance(entry, list) or len(entry) != 2:
        raise ParameterError(w, entry, "a range [low, high] of two numbers")
    lo, hi = finite(w + "[0]", entry[0]), finite(w + "[1]", entry[1])
    if hi < lo:
        raise ParameterError(w, entry, "a range [low, high] with low <= high")
    return lo, hi


def _base_gait(name: Any, folder: Path) -> dict:
    from ..gaits.library import BUILTIN, gait_from_dict, get_gait

    if not isinstance(name, str) or not name:
        raise ParameterError("gait", name, "a built-in gait name or a gait file")
    if name in BUILTIN:
        return get_gait(name).to_dict()
    p = Path(name)
    p = p if p.is_absolute() else folder / p
    if not p.is_file():
        raise ParameterError("gait", name, f"one of {sorted(BUILTIN)} or an existing "
                             "gait file (relative to the spec's folder)")
    try:
        return gait_from_dict(read_toml(p, "gait")).to_dict()
    except TypeError as exc:
        raise RollerbladerError(f"gait file {str(p)!r}: {exc}") from None


def _base_robot(name: Any, folder: Path) -> dict:
    from ..model.robot import Robot

    if name is None:
        return Robot().to_dict()
    if not isinstance(name, str) or not name:
        raise ParameterError("robot", name, "a robot file")
    p = Path(name)
    p = p if p.is_absolute() else folder / p
    return Robot.from_toml(p).to_dict()


def _slip_formulation(formulation: str, given: bool, robot: dict, axes) -> str:
    """The formulation of a sweep whose runs may slip (a base robot with finite friction
    or losses, or an axis over those parameters): the slip plant extends the full
    formulation only, so it is "full" there, and "reduced" asked for is an error."""
    from ..model.robot import LOSS_PARAMETERS, Robot

    base = Robot(**robot)
    varied = [a.path for a in axes if a.path.startswith("robot.")
              and a.path.split(".", 1)[1] in LOSS_PARAMETERS]
    if base.ideal and not varied:
        return formulation
    if given and formulation == "reduced":
        why = f"the axis {varied[0]!r}" if varied else "the base robot's friction or losses"
        raise ParameterError("formulation", formulation,
                             f"'full' (or none): {why} runs the slip plant, which extends "
                             "the full formulation only (a sliding blade has no constraint "
                             "to reduce by)")
    return "full"


def parse_spec(data: dict, folder: str | Path = ".", text: str = "") -> SweepSpec:
    """Check a parsed spec table and build every run's gait and robot once.

    Parameters
    ----------
    data : dict
        The spec table (see the module docstring).
    folder : str or Path
        Where relative gait and robot files are looked up.
    text : str
        The spec's text, kept with the result.

    Raises
    ------
    RollerbladerError
        For the first problem found, naming the key (and the run, for a value that a
        gait or robot refuses).
    """
    folder = Path(folder)
    check_keys("spec", data, SPEC_KEYS, {"gait", "cycles"})
    gait_full = _base_gait(data["gait"], folder)
    robot = _base_robot(data.get("robot"), folder)
    cycles = finite("cycles", data["cycles"], low=0.0, low_open=True, high=MAX_CYCLES)
    formulation = data.get("formulation", "reduced")
    if formulation not in FORMULATIONS:
        raise ParameterError("formulation", formulation, f"one of {list(FORMULATIONS)}")
    rate = finite("rate", data.get("rate", 100.0), low=0.0, low_open=True, high=1e5)
    # the ranges of rollerblader.simulation.SolverOptions (a test checks they agree)
    tolerances = {}
    if "rtol" in data:
        tolerances["rtol"] = finite("rtol", data["rtol"], low=1e-14, high=1e-2)
    if "atol" in data:
        tolerances["atol"] = finite("atol", data["atol"], low=0.0, low_open=True, high=1.0)
    has_grid, has_sample = "grid" in data, "sample" in data
    if has_grid and has_sample:
        raise ParameterError("spec", "both [grid] and [sample]", "one of them")
    if not (has_grid or has_sample):
        raise ParameterError("spec", "neither [grid] nor [sample]",
                             "one of them, naming the parameters to vary")
    kind = "grid" if has_grid else "sample"
    table = data[kind]
    if not isinstance(table, dict):
        raise ParameterError(kind, table, "a table")
    n = seed = 0
    entries = dict(table)
    if kind == "sample":
        for key in ("n", "seed"):
            if key not in entries:
                raise ParameterError(f"sample.{key}", None, "this field to be present")
        n, seed = entries.pop("n"), entries.pop("seed")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_RUNS:
            raise ParameterError("sample.n", n, f"a whole number in 1..{MAX_RUNS}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ParameterError("sample.seed", seed, "a whole number >= 0")
    if not entries:
        raise ParameterError(kind, "no parameters", "at least one \"path\" = ... entry")
    axes = []
    for path, entry in entries.items():
        params.check_path(path, gait_full, robot, kind)
        unit = params.unit_of(path, gait_full, robot)
        if kind == "grid":
            axes.append(Axis(path, values=_grid_values(path, entry, kind), unit=unit))
        else:
            lo, hi = _sample_range(path, entry, kind)
            axes.append(Axis(path, low=lo, high=hi, unit=unit))
    formulation = _slip_formulation(formulation, "formulation" in data, robot, axes)
    spec = SweepSpec(data["gait"], params.normalise_gait_dict(gait_full), robot, cycles,
                     formulation, rate, tolerances, kind, tuple(axes), n, seed, text)
    if spec.n_runs > MAX_RUNS:
        raise ParameterError(kind, f"{spec.n_runs} runs", f"at most {MAX_RUNS} runs")
    check_runs(spec)
    return spec


def check_runs(spec: SweepSpec) -> None:
    """Build every run's gait and robot through the validators.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.

    Raises
    ------
    RollerbladerError
        For the first run refused, naming the run's values and the field.
    """
    for i, values in enumerate(spec.runs()):
        g, r = params.apply(spec.gait, spec.robot, values)
        try:
            params.build(g, r)
        except RollerbladerError as exc:
            raise RollerbladerError(f"{spec.kind}: run {i} ({params.format_values(values)})"
                                    f" is refused: {exc}") from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a sweep spec file (see :func:`parse_spec`).

    Parameters
    ----------
    path : str or Path
        The ``.toml`` spec; relative gait and robot files are looked up beside it.
    """
    p = Path(path)
    data = read_toml(p, "sweep spec")
    return parse_spec(data, p.parent, p.read_text())
