"""A sweep's part file is whole or absent: written to a hidden temporary file and renamed.

``--resume`` trusts every ``part-*.parquet`` on disk as a finished chunk, so a part file
must never exist with partial content, whatever stops its write (an error, Ctrl-C).
These tests use the real Parquet writer and interrupt it after it has written.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from rollerblader import RollerbladerError
from rollerblader.sweep.store import PART_GLOB, SweepStore

PATHS = ["robot.mass"]


def _rows(n: int = 4) -> list[dict]:
    return [{"robot.mass": 1.0 + i, "key": f"k{i:03d}", "status": "ok", "message": ""}
            for i in range(n)]


def _store(tmp_path: Path) -> SweepStore:
    folder = tmp_path / "out"
    folder.mkdir()
    return SweepStore(folder, PATHS)


def _half_written(real, exc: BaseException, seen: list):
    """A writer that writes the whole table with the real writer, cuts the file to half
    its size (a write stopped midway) and raises ``exc``."""
    def write(table, where, **kw):
        real(table, where, **kw)
        p = Path(where)
        seen.append(p)
        data = p.read_bytes()
        p.write_bytes(data[:len(data) // 2])
        raise exc
    return write


@pytest.mark.parametrize("exc, raised", [(OSError(28, "No space left on device"),
                                          RollerbladerError),
                                         (KeyboardInterrupt(), KeyboardInterrupt)])
def test_a_part_file_cut_off_midway_is_not_left_behind(tmp_path, monkeypatch, exc, raised):
    store = _store(tmp_path)
    seen: list[Path] = []
    monkeypatch.setattr(pq, "write_table", _half_written(pq.write_table, exc, seen))
    with pytest.raises(raised):
        store.write_chunk(_rows(), first_index=0)
    assert seen, "the writer was not called"
    left = sorted(p.name for p in store.folder.glob(PART_GLOB))
    assert left == [], f"a cut-off part file was left behind: {left}"
    assert store.part_files() == []
    assert store.done_keys() == set()  # --resume would redo these runs
    assert list(store.folder.iterdir()) == [], "the temporary file was left behind"


def test_the_part_file_appears_only_when_complete(tmp_path, monkeypatch):
    store = _store(tmp_path)
    real = pq.write_table
    during: list[tuple[Path, list[str]]] = []

    def watching(table, where, **kw):
        real(table, where, **kw)  # written, not yet in place
        during.append((Path(where), sorted(p.name for p in store.folder.glob(PART_GLOB))))

    monkeypatch.setattr(pq, "write_table", watching)
    path = store.write_chunk(_rows(), first_index=0)
    (written_to, parts_then), = during
    assert written_to != path
    assert parts_then == [], f"a part file existed before its write ended: {parts_then}"
    # the temporary name is hidden from the dataset (pyarrow skips '.' and '_' names)
    assert written_to.name.startswith((".", "_"))
    assert not written_to.exists()
    assert store.part_files() == [path]
    assert store.done_keys() == {r["key"] for r in _rows()}
