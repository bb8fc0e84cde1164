"""Gait names and gait files: the look-up of the built-in gaits by name, the readers and
the writer of TOML gait files (single gaits and ``[[segment]]`` sequences), and
:func:`gait_sequence`, which takes members by name as well as gaits.

The gait data classes (:mod:`.gait`, the legs, :mod:`.sequence`, :mod:`.braking`) do not
import this module: it sits above them (docs/architecture.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from .._io import dumps_toml, write_text_atomic
from .._validation import ParameterError, check_keys, finite, in_file, read_toml
from .braking import ADAPTIVE, brake, coast
from .fourier import FourierLeg
from .gait import Gait, Leg
from .reference import (
    antisymmetric,
    asymmetric,
    gait1,
    gait2,
    skate_and_stride,
    steer_sideways,
    symmetric,
    symmetric_paper_signs,
)
from .sequence import SequenceGait, compile_sequence
from .sinusoidal import SinusoidalLeg
from .steering import Steering
from .stroke import StrokeLeg

BUILTIN: dict[str, Callable[[], Gait]] = {
    "gait1": gait1,
    "gait2": gait2,
    "skate-and-stride": skate_and_stride,
    "symmetric": symmetric,
    "antisymmetric": antisymmetric,
    "asymmetric": asymmetric,
    "symmetric-paper": symmetric_paper_signs,
    "coast": coast,
    "brake": brake,
    "steer-sideways": steer_sideways,
}


# Leg readers by the ``type`` key of a gait file's [left]/[right] table.
LEG_READERS: dict[str, Callable[[dict, str, float], Leg]] = {
    "sinusoidal": SinusoidalLeg.from_dict,
    "stroke": StrokeLeg.from_dict,
    "fourier": FourierLeg.from_dict,
}


def gait_names() -> list[str]:
    """Names of the built-in gaits."""
    return list(BUILTIN)


def get_gait(name: str) -> Gait:
    """A built-in gait by ``name`` (see :func:`gait_names`).

    Parameters
    ----------
    name : str
        The gait's name, e.g. ``"symmetric"`` or ``"gait2"``.
    """
    try:
        return BUILTIN[name]()
    except KeyError:
        raise ParameterError("gait", name, f"one of {', '.join(gait_names())} or a .toml gait file") from None


def gait_from_dict(data: dict, where: str = "gait") -> Gait:
    """Build a gait from a parsed TOML table (see docs/gaits.md).

    Parameters
    ----------
    data : dict
        The table: ``name``, ``description``, ``period`` [s], the ``left`` and
        ``right`` leg tables (each with a ``type``: "sinusoidal" or "stroke") and an
        optional ``steering`` table (docs/steering.md).
    where : str
        Prefix of field names in error messages.
    """
    check_keys(where, data, {"name", "description", "period", "left", "right", "steering"},
               {"left", "right"})
    period = finite(where + ".period", data.get("period", 1.0), low=0.0, low_open=True)
    legs = []
    for side in ("left", "right"):
        table = data[side]
        w = f"{where}.{side}"
        if not isinstance(table, dict):
            raise ParameterError(w, table, "a table")
        kind = table.get("type", "sinusoidal")
        if kind not in LEG_READERS:
            raise ParameterError(w + ".type", kind, f"one of {', '.join(sorted(LEG_READERS))}")
        legs.append(LEG_READERS[kind](table, w, period))
    name = data.get("name", "custom")
    if not isinstance(name, str) or not name:
        raise ParameterError(where + ".name", name, "a non-empty string")
    desc = data.get("description", "")
    steering = (Steering.from_dict(data["steering"], where + ".steering")
                if "steering" in data else None)
    return Gait(name, legs[0], legs[1], period, str(desc), family="file", steering=steering)


def save_gait(gait: Gait, path: str | Path) -> None:
    """Write ``gait`` as a TOML gait file that :func:`load_gait` reads back.

    Parameters
    ----------
    gait : Gait
        Any gait whose legs can be written (sinusoidal and stroke legs).
    path : str or Path
        The ``.toml`` file to write (whole or not at all).
    """
    write_text_atomic(path, dumps_toml(gait.to_dict()), "gait file")


def load_gait(name_or_path: str | Path) -> Gait:
    """A built-in gait by name, or a gait read from a TOML file.

    Parameters
    ----------
    name_or_path : str or Path
        A name from :func:`gait_names`, or the path of a ``.toml`` gait file.
    """
    s = str(name_or_path)
    if s in BUILTIN:
        return get_gait(s)
    if s.endswith(".toml") or Path(s).exists():
        data = read_toml(s, "gait")
        with in_file(s, "gait"):
            if is_sequence_table(data):  # [[segment]] entries: a gait sequence
                return sequence_from_dict(data, base=Path(s).parent)
            return gait_from_dict(data)
    return get_gait(s)


def gait_sequence(segments: Sequence, *, name: str = "sequence",
                  description: str = "", sources: Sequence[str] | None = None
                  ) -> SequenceGait:
    """Compile segments run back to back into one gait.

    Parameters
    ----------
    segments : sequence of (Gait or str, int)
        Each a gait (or the name of a built-in gait; ``"coast"`` and ``"brake"`` are
        placed at the shape where the segment before ends) and its number of whole
        cycles (a positive integer).
    name : str
        The sequence's name.
    description : str
        One line.
    sources : sequence of str, optional
        How each segment was named (for messages); default ``"inline"``.

    Returns
    -------
    SequenceGait
        Period = the sum of cycles x period over the segments [s].

    Raises
    ------
    ParameterError
        Naming ``segment[i]`` for a bad entry, a jump in shape at a join, or a jump in
        shape rate while a blade stays down (see :mod:`rollerblader.gaits.sequence`).
    """
    entries = []
    for entry in segments:
        if isinstance(entry, (tuple, list)) and len(entry) == 2 and isinstance(entry[0], str):
            g = ADAPTIVE[entry[0]] if entry[0] in ADAPTIVE else get_gait(entry[0])
            entry = (g, entry[1])
        entries.append(entry)
    return compile_sequence(entries, name=name, description=description, sources=sources)


# -- sequence files ------------------------------------------------------------------------
def is_sequence_table(data: dict) -> bool:
    """Whether a parsed gait file holds a sequence (a ``[[segment]]`` list).

    Parameters
    ----------
    data : dict
        The parsed TOML table.
    """
    return isinstance(data, dict) and "segment" in data


def sequence_from_dict(data: dict, where: str = "gait", base: str | Path = ".",
                       _depth: int = 0) -> SequenceGait:
    """Build a sequence from a parsed TOML table (see docs/gaits.md, "Gait sequences").

    Parameters
    ----------
    data : dict
        The table: ``name``, ``description`` and a ``segment`` list, each entry with
        ``cycles`` (a positive integer) and one of ``gait = "NAME"`` (built in),
        ``file = "PATH"`` (relative to ``base``) or an inline ``[segment.gait]`` table.
    where : str
        Prefix of field names in error messages.
    base : str or Path
        The folder that relative ``file`` paths start from (the sequence file's).
    """
    check_keys(where, data, {"name", "description", "segment"}, {"segment"})
    segs = data["segment"]
    if not isinstance(segs, list) or not segs:
        raise ParameterError("segment", segs, "a list of [[segment]] tables")
    if _depth > 8:
        raise ParameterError("segment", "nested sequences", "at most 8 levels of "
                             "sequence files inside sequence files")
    entries, sources = [], []
    for i, seg in enumerate(segs):
        w = f"segment[{i}]"
        if not isinstance(seg, dict):
            raise ParameterError(w, seg, "a table with cycles and gait or file")
        check_keys(w, seg, {"gait", "file", "cycles"}, {"cycles"})
        if ("gait" in seg) == ("file" in seg):
            raise ParameterError(w, sorted(seg), "exactly one of gait (a built-in name or "
                                 "an inline table) and file")
        if "file" in seg:
            f = seg["file"]
            if not isinstance(f, str) or not f:
                raise ParameterError(w + ".file", f, "the path of a .toml gait file")
            path = Path(base) / f
            sub = read_toml(path, "gait")
            with in_file(path, "gait"):
                if is_sequence_table(sub):
                    g = sequence_from_dict(sub, "gait", path.parent, _depth + 1)
                else:
                    g = load_gait(path)
            sources.append(f"file = {f}")
        elif isinstance(seg["gait"], str):
            g = seg["gait"]
            if g not in BUILTIN:
                raise ParameterError(w + ".gait", g, "one of " + ", ".join(BUILTIN) +
                                     " (or an inline [segment.gait] table, or file = ...)")
            sources.append(f"gait = {g}")
        elif isinstance(seg["gait"], dict):
            table = seg["gait"]
            g = (sequence_from_dict(table, w + ".gait", base, _depth + 1)
                 if is_sequence_table(table) else gait_from_dict(table, w + ".gait"))
            sources.append("inline")
        else:
            raise ParameterError(w + ".gait", seg["gait"], "a built-in gait's name or an "
                                 "inline table")
        entries.append((g, seg["cycles"]))
    name = data.get("name", "sequence")
    if not isinstance(name, str) or not name:
        raise ParameterError(where + ".name", name, "a non-empty string")
    return gait_sequence(entries, name=name, description=str(data.get("description", "")),
                         sources=sources)


__all__ = ["BUILTIN", "LEG_READERS", "gait_from_dict", "gait_names", "gait_sequence",
           "get_gait", "is_sequence_table", "load_gait", "save_gait", "sequence_from_dict"]
