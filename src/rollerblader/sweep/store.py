"""A sweep's output folder: a Parquet dataset written chunk by chunk, whole or not at all.

Layout of ``DIR``::

    DIR/part-000000-1a2b3c4d.parquet   one file per completed chunk (the dataset)
    DIR/_spec.toml                      the spec file, copied
    DIR/_sweep.json                     what defines the runs (base gait and robot tables,
                                        cycles, formulation, rate, the varied parameters)
    DIR/_trajectories/KEY.parquet       with --trajectories: each run's samples

``pandas.read_parquet(DIR)`` reads the rows: pyarrow's dataset discovery skips names that
start with ``_`` or ``.``, which keeps the metadata, the trajectories and the temporary
files of writes in progress out of it. Every file is written to a hidden temporary name
and renamed into place when complete (``rollerblader._io``), and a chunk's trajectories
are in place before its part file, so a part file on disk means its runs are done.
"""

from __future__ import annotations

import json
import secrets
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .._io import atomic_output, write_text_atomic
from .._validation import RollerbladerError
from .columns import RESULT_COLUMNS, TRAJECTORY_KEY

SPEC_FILE = "_spec.toml"
META_FILE = "_sweep.json"
TRAJECTORY_DIR = "_trajectories"
PART_GLOB = "part-*.parquet"
FORMAT_VERSION = 1


def schema(paths: Sequence[str]):
    """The pyarrow schema of a sweep's rows: one float64 column per varied parameter,
    then :data:`~rollerblader.sweep.columns.RESULT_COLUMNS` (strings, a nullable bool
    ``periodic`` and float64 figures).

    Parameters
    ----------
    paths : sequence of str
        The varied parameters' paths, in spec order.
    """
    import pyarrow as pa

    fields = [pa.field(p, pa.float64()) for p in paths]
    for name in RESULT_COLUMNS:
        kind = (pa.string() if name in ("key", "status", "message")
                else pa.bool_() if name == "periodic" else pa.float64())
        fields.append(pa.field(name, kind, nullable=name not in ("key", "status")))
    return pa.schema(fields)


def _first_difference(a: Any, b: Any, where: str = "") -> str | None:
    """The first path where two JSON documents differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return f"{where}{k} ({'absent' if k not in a else 'present'} here, " \
                       f"{'absent' if k not in b else 'present'} in the folder)"
            d = _first_difference(a[k], b[k], f"{where}{k}.")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _first_difference(x, y, f"{where.rstrip('.')}[{i}].")
            if d:
                return d
        return None
    if a != b:
        return f"{where.rstrip('.')}: {a!r} here, {b!r} in the folder"
    return None


class SweepStore:
    """The output folder of one sweep (create with :meth:`open`).

    Parameters
    ----------
    folder : Path
        The output folder.
    paths : list of str
        The varied parameters' paths (the first columns).
    """

    def __init__(self, folder: Path, paths: Sequence[str]):
        self.folder = Path(folder)
        self.paths = list(paths)
        self.schema = schema(self.paths)

    @classmethod
    def open(cls, folder: str | Path, description: dict, spec_text: str, paths: Sequence[str],
             *, resume: bool = False) -> SweepStore:
        """Create ``folder`` for a new sweep, or reopen it to resume the same sweep.

        Parameters
        ----------
        folder : str or Path
            The output folder; its parent must exist. A new sweep needs it absent or
            empty.
        description : dict
            :meth:`SweepSpec.describe` of the spec, written to ``_sweep.json``.
        spec_text : str
            The spec file's text, written to ``_spec.toml``.
        paths : sequence of str
            The varied parameters' paths.
        resume : bool
            Reopen a folder holding the same sweep (the runs already there are kept).

        Raises
        ------
        RollerbladerError
            If the folder holds something else, or (resuming) a sweep of a different
            spec (naming the first difference), or nothing to resume.
        """
        p = Path(folder)
        doc = {"format": FORMAT_VERSION, "spec": description}
        meta = p / META_FILE
        if resume:
            if not meta.is_file():
                raise RollerbladerError(f"--resume: {str(p)!r} holds no sweep to resume "
                                        f"(no {META_FILE}); run without --resume")
            try:
                old = json.loads(meta.read_text())
            except (OSError, ValueError) as exc:
                raise RollerbladerError(f"--resume: {str(meta)!r} is unreadable ({exc})") \
                    from None
            diff = _first_difference(json.loads(json.dumps(doc)), old)
            if diff:
                raise RollerbladerError(f"--resume: {str(p)!r} holds a sweep of a different "
                                        f"spec: {diff}")
            store = cls(p, paths)
            store._remove_stale_temporaries()
            return store
        if p.exists():
            if not p.is_dir():
                raise RollerbladerError(f"--out {str(p)!r}: exists and is not a folder")
            if any(p.iterdir()):
                what = "a sweep" if meta.is_file() else "other files"
                raise RollerbladerError(f"--out {str(p)!r}: already holds {what}; add "
                                        "--resume to continue it, or choose a new folder")
        else:
            parent = p.parent if str(p.parent) else Path(".")
            if not parent.is_dir():
                raise RollerbladerError(f"--out {str(p)!r}: folder {str(parent)!r} does "
                                        "not exist")
            try:
                p.mkdir()
            except OSError as exc:
                raise RollerbladerError(f"--out {str(p)!r}: cannot create it ({exc})") \
                    from None
        try:
            write_text_atomic(p / SPEC_FILE, spec_text, "sweep spec copy")
            write_text_atomic(meta, json.dumps(doc, indent=1, allow_nan=True) + "\n",
                              "sweep description")
        except OSError as exc:
            raise RollerbladerError(f"--out {str(p)!r}: cannot write there ({exc})") from None
        return cls(p, paths)

    def _remove_stale_temporaries(self) -> None:
        """Temporary files of writes cut off by a kill (Ctrl-C removes its own)."""
        for d in (self.folder, self.folder / TRAJECTORY_DIR):
            if d.is_dir():
                for f in d.glob(".*.parquet"):
                    f.unlink(missing_ok=True)

    def part_files(self) -> list[Path]:
        """The completed chunks' files, sorted by name."""
        return sorted(self.folder.glob(PART_GLOB))

    def done_keys(self) -> set[str]:
        """The keys of every run already written.

        Raises
        ------
        RollerbladerError
            If a part file is unreadable or a key appears twice.
        """
        import pyarrow.parquet as pq

        keys: set[str] = set()
        for f in self.part_files():
            try:
                col = pq.read_table(f, columns=["key"]).column("key").to_pylist()
            except Exception as exc:  # noqa: BLE001 - any reader error is one message
                raise RollerbladerError(f"{str(f)!r}: not a readable part file ({exc})") \
                    from None
            dup = keys.intersection(col)
            if dup or len(set(col)) != len(col):
                raise RollerbladerError(f"{str(f)!r}: run key(s) written twice "
                                        f"({sorted(dup)[:3] or 'within the file'})")
            keys.update(col)
        return keys

    def write_chunk(self, rows: Sequence[dict[str, Any]], first_index: int) -> Path:
        """Write one chunk's rows (and their trajectories) atomically.

        Parameters
        ----------
        rows : sequence of dict
            The rows (from :func:`~rollerblader.sweep.run.run_one`).
        first_index : int
            The chunk's first run index in the spec's order (names the file, so that
            the files of a sweep sort in run order).

        Returns
        -------
        Path
            The part file written.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        clean = []
        for row in rows:
            traj = row.get(TRAJECTORY_KEY)
            if traj is not None:
                self.write_trajectory(row["key"], traj)
            clean.append({k: row.get(k) for k in self.schema.names})
        table = pa.Table.from_pylist(clean, schema=self.schema)
        path = self.folder / f"part-{first_index:07d}-{secrets.token_hex(4)}.parquet"
        try:
            with atomic_output(path, "sweep part file") as tmp:
                pq.write_table(table, tmp)
        except OSError as exc:
            raise RollerbladerError(f"{str(path)!r}: cannot write the chunk's rows ({exc}); "
                                    "the chunks written before stand (--resume continues)") \
                from None
        return path

    def write_trajectory(self, key: str, columns: dict) -> Path:
        """Write one run's samples to ``_trajectories/KEY.parquet`` atomically.

        Parameters
        ----------
        key : str
            The run's key.
        columns : dict
            Column name -> array of the run's samples.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        d = self.folder / TRAJECTORY_DIR
        path = d / f"{key}.parquet"
        table = pa.table({k: pa.array(v) for k, v in columns.items()})
        try:
            d.mkdir(exist_ok=True)
            with atomic_output(path, "trajectory file") as tmp:
                pq.write_table(table, tmp)
        except OSError as exc:
            raise RollerbladerError(f"{str(path)!r}: cannot write the trajectory ({exc})") \
                from None
        return path


def read_sweep(folder: str | Path):
    """The rows of a sweep folder as a pandas DataFrame (``pandas.read_parquet``).

    Parameters
    ----------
    folder : str or Path
        A sweep's output folder.

    Raises
    ------
    RollerbladerError
        If the folder holds no sweep.
    """
    import pandas as pd

    p = Path(folder)
    if not (p / META_FILE).is_file():
        raise RollerbladerError(f"{str(p)!r}: not a sweep folder (no {META_FILE})")
    if not any(p.glob(PART_GLOB)):
        raise RollerbladerError(f"{str(p)!r}: the sweep has no finished runs yet")
    return pd.read_parquet(p)


def read_description(folder: str | Path) -> dict:
    """The ``_sweep.json`` spec description of a sweep folder.

    Parameters
    ----------
    folder : str or Path
        A sweep's output folder.
    """
    p = Path(folder) / META_FILE
    if not p.is_file():
        raise RollerbladerError(f"{str(Path(folder))!r}: not a sweep folder (no {META_FILE})")
    return json.loads(p.read_text())["spec"]


def read_trajectory(folder: str | Path, key: str):
    """One run's samples (written with ``--trajectories``) as a pandas DataFrame.

    Parameters
    ----------
    folder : str or Path
        A sweep's output folder.
    key : str
        The run's ``key`` (a column of the rows).

    Raises
    ------
    RollerbladerError
        If the sweep holds no trajectory for that run.
    """
    import pandas as pd

    p = Path(folder) / TRAJECTORY_DIR / f"{key}.parquet"
    if not p.is_file():
        raise RollerbladerError(f"{str(p)!r}: no trajectory for run {key!r} (was the sweep "
                                "run with --trajectories?)")
    return pd.read_parquet(p)
