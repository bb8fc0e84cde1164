"""The studio's folder: the only place the server reads gait files from and writes them to.

Every name the page sends is a path *relative to* the folder. It is refused when it is
empty, absolute, contains ``..`` or a hidden component, does not end in ``.toml``, or
resolves (symbolic links followed) outside the folder.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from .._validation import ParameterError, RollerbladerError, read_toml
from ..gaits import Gait, gait_from_dict, save_gait

# Most gait files a listing returns (a folder with more is listed in part).
MAX_LISTED = 500
MAX_NAME = 255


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
        if not isinstance(name, str) or not name or len(name) > MAX_NAME or "\x00" in name:
            raise PathRefused(field, name, allowed)
        if "\\" in name or name.startswith("/") or ":" in name:
            raise PathRefused(field, name, allowed)
        parts = PurePosixPath(name).parts
        if not parts or any(p in ("..", ".") or p.startswith(".") for p in parts):
            raise PathRefused(field, name, allowed)
        if not name.endswith(".toml"):
            raise PathRefused(field, name, allowed)
        path = self.root.joinpath(*parts)
        real = Path(os.path.realpath(path))
        if real != self.root and self.root not in real.parents:
            raise PathRefused(field, name, allowed + "; it resolves outside the folder")
        return real

    def list_gaits(self) -> list[str]:
        """Relative names of the ``.toml`` files in the folder (sub-folders included,
        hidden names and links that leave the folder skipped), sorted."""
        out: list[str] = []
        for dirpath, dirnames, filenames in os.walk(self.root):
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
