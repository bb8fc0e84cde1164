"""The studio reads and writes only inside its folder."""

import os

import pytest

from rollerblader import ParameterError, get_gait, load_gait
from rollerblader.studio import PathRefused, Workspace


@pytest.fixture()
def ws(tmp_path):
    root = tmp_path / "studio"
    (root / "sub").mkdir(parents=True)
    return Workspace(root)


@pytest.mark.parametrize("name", [
    "../outside.toml", "sub/../../outside.toml", "/etc/passwd.toml", "..", "",
    "sub\\..\\x.toml", ".hidden.toml", "sub/.x.toml", "a.txt", "C:/x.toml", "x\x00.toml",
    "a" * 300 + ".toml", None, 3])
def test_paths_that_leave_the_folder_or_are_not_gait_files_are_refused(ws, name):
    with pytest.raises(PathRefused) as exc:
        ws.resolve(name)
    assert str(exc.value).startswith("path: ")


def test_a_symlink_out_of_the_folder_is_refused_for_reading_and_writing(ws, tmp_path):
    outside = tmp_path / "secret.toml"
    outside.write_text('name = "secret"\n')
    os.symlink(outside, ws.root / "link.toml")
    os.symlink(tmp_path, ws.root / "linkdir")
    for name in ("link.toml", "linkdir/secret.toml"):
        with pytest.raises(PathRefused, match="resolves outside"):
            ws.resolve(name)
        with pytest.raises(PathRefused):
            ws.save(name, get_gait("symmetric"))
    assert outside.read_text() == 'name = "secret"\n'
    assert "link.toml" not in ws.list_gaits()


def test_save_then_load_round_trips_inside_subfolders(ws):
    g = get_gait("asymmetric")
    path = ws.save("sub/mine.toml", g)
    assert path == ws.root / "sub" / "mine.toml"
    assert ws.list_gaits() == ["sub/mine.toml"]
    back = ws.load("sub/mine.toml")
    assert back.to_dict() == load_gait(str(path)).to_dict()
    assert back.left == g.left and back.right == g.right


def test_save_into_a_missing_subfolder_is_refused_and_writes_nothing(ws):
    with pytest.raises(PathRefused, match="existing sub-folder"):
        ws.save("nope/mine.toml", get_gait("symmetric"))
    assert not (ws.root / "nope").exists()


def test_a_folder_that_does_not_exist_is_a_parameter_error(tmp_path):
    with pytest.raises(ParameterError, match="--dir"):
        Workspace(tmp_path / "missing")
