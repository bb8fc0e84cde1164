"""The studio's folder: the only place the server reads gait files from and writes them
to, and where it finds sweeps' output folders.

Every name the page sends is a path *relative to* the folder. It is refused when it is
empty, absolute, contains ``..`` or a hidden component, does not end in ``.toml`` (a gait
file) or name an existing folder (a sweep), or resolves (symbolic links followed) outside
the folder.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from .._validation import ParameterError, RollerbladerError, read_toml
from ..gaits import Gait, gait_from_dict, save_gait
from ..sweep.store import META_FILE

# Most gait files a listing returns (a folder with more is listed in part).
MAX_LISTED = 500
MAX_SWEEPS = 300  # most sweep folders a listing returns
MAX_NAME = 255
SWEEP_META = META_FILE  # what marks a sweep's output folder (rollerblader.sweep.store)


class PathRefused(ParameterError):
    """A path from the page that would leave the studio's folder (or is not a gait file).

    Parameters
    ----------
    field : str
        The request's field.
    value : object
        The path given.
    allowed : str
        What is allowed.
    """


@dataclass(frozen=True)
class Workspace:
    """The studio's folder.

    Parameters
    ----------
    root : Path
        An existing folder; gait files are read and written only inside it.
    """

    root: Path

    def __post_init__(self) -> None:
        root = Path(self.root)
        if not root.is_dir():
            raise ParameterError("--dir", str(self.root), "an existing folder")
        object.__setattr__(self, "root", root.resolve())

    def _inside(self, name: object, field: str, allowed: str, suffix: str | None) -> Path:
        """The real path of relative name ``name`` if it stays inside the folder (the one
        check every name from the page goes through)."""
        if not isinstance(name, str) or not name or len(name) > MAX_NAME or "\x00" in name:
            raise PathRefused(field, name, allowed)
        if "\\" in name or name.startswith("/") or ":" in name:
            raise PathRefused(field, name, allowed)
        parts = PurePosixPath(name).parts
        if not parts or any(p in ("..", ".") or p.startswith(".") for p in parts):
            raise PathRefused(field, name, allowed)
        if suffix is not None and not name.endswith(suffix):
            raise PathRefused(field, name, allowed)
        path = self.root.joinpath(*parts)
        real = Path(os.path.realpath(path))
        if real != self.root and self.root not in real.parents:
            raise PathRefused(field, name, allowed + "; it resolves outside the folder")
        return real

    def resolve(self, name: object, field: str = "path") -> Path:
        """The absolute path of the gait file ``name`` inside the folder.

        Parameters
        ----------
        name : str
            A relative path with ``/`` separators, ending in ``.toml``.
        field : str
            Field name for the error message.

        Raises
        ------
        PathRefused
            For anything that is not a plain relative path to a ``.toml`` file inside
            the folder.
        """
        allowed = ("a relative path to a .toml file inside the studio folder "
                   "(no '..', no absolute path, no hidden names)")
        return self._inside(name, field, allowed, ".toml")

    def resolve_folder(self, name: object, field: str = "dir") -> Path:
        """The absolute path of the sub-folder ``name`` of the studio's folder.

        Parameters
        ----------
        name : str
            A relative path with ``/`` separators naming an existing folder inside the
            studio's folder (not the folder itself).
        field : str
            Field name for the error message.

        Raises
        ------
        PathRefused
            For an absolute path, ``..``, hidden names or a name that resolves (links
            followed) outside the folder.
        ParameterError
            For a name inside the folder that is not an existing folder.
        """
        allowed = ("a relative path to a folder inside the studio folder "
                   "(no '..', no absolute path, no hidden names)")
        real = self._inside(name, field, allowed, None)
        if not real.is_dir():  # inside, but nothing there: not a refusal (400, not 403)
            raise ParameterError(field, name, "the name of an existing folder inside the "
                                 "studio folder")
        return real

    def list_sweeps(self) -> list[str]:
        """Relative names of the sweep folders (holding a sweep's ``_sweep.json``) inside
        the folder, the folder itself excluded; hidden names and links that leave the
        folder skipped; a sweep's own sub-folders are not searched. Sorted; at most
        :data:`MAX_SWEEPS`."""
        out: list[str] = []
        for dirpath, dirnames, _ in os.walk(self.root):
            if Path(dirpath) != self.root and os.path.isfile(os.path.join(dirpath,
                                                                          SWEEP_META)):
                rel = Path(dirpath).relative_to(self.root).as_posix()
                dirnames[:] = []
                try:
                    self.resolve_folder(rel)
                except PathRefused:
                    continue
                out.append(rel)
                if len(out) >= MAX_SWEEPS:
                    break
                continue
            dirnames[:] = sorted(d for d in dirnames if not d.startswith(".")
                                 and not os.path.islink(os.path.join(dirpath, d)))
        return sorted(out)

    def list_gaits(self) -> list[str]:
        """Relative names of the ``.toml`` files in the folder (sub-folders included,
        hidden names, links that leave the folder and sweep folders skipped), sorted."""
        out: list[str] = []
        for dirpath, dirnames, filenames in os.walk(self.root):
            if Path(dirpath) != self.root and SWEEP_META in filenames:
                dirnames[:] = []  # a sweep's folder: its _spec.toml is not a gait file
                continue
            dirnames[:] = sorted(d for d in dirnames if not d.startswith(".")
                                 and not os.path.islink(os.path.join(dirpath, d)))
            for f in sorted(filenames):
                if f.startswith(".") or not f.endswith(".toml"):
                    continue
                rel = Path(dirpath, f).relative_to(self.root).as_posix()
                try:
                    self.resolve(rel)
                except PathRefused:
                    continue
                out.append(rel)
                if len(out) >= MAX_LISTED:
                    return out
        return out

    def read_table(self, name: str) -> dict:
        """The parsed TOML table of gait file ``name`` (not yet validated).

        Parameters
        ----------
        name : str
            The gait file's name, relative to the studio's folder.
        """
        path = self.resolve(name, "file")
        if not path.is_file():
            raise RollerbladerError(f"gait file {name!r}: no such file in the studio folder")
        try:
            return read_toml(path, "gait")
        except RollerbladerError as exc:
            # the message names the absolute path; the page only knows the relative one
            raise RollerbladerError(str(exc).replace(str(path), name)) from None

    def load(self, name: str) -> Gait:
        """The gait in file ``name``, validated like any gait file.

        Parameters
        ----------
        name : str
            The gait file's name, relative to the studio's folder.
        """
        return gait_from_dict(self.read_table(name))

    def save(self, name: str, gait: Gait) -> Path:
        """Write ``gait`` to ``name`` inside the folder (whole or not at all).

        Parameters
        ----------
        name : str
            Relative path ending in ``.toml``; its folder must exist.
        gait : Gait
            The gait to write.
        """
        path = self.resolve(name)
        if not path.parent.is_dir():
            raise PathRefused("path", name, "a file in an existing sub-folder of the studio "
                              "folder")
        if path.exists() and not path.is_file():
            raise PathRefused("path", name, "the name of a file, not of a folder")
        save_gait(gait, path)
        return path
