"""The studio refuses any name with a ``..`` component, even one that stays inside its
folder (rollerblader.studio.workspace: "It is refused when it ... contains ``..``").

``sub/../x.toml`` resolves to ``x.toml`` inside the folder, so the check that a name
resolves inside the folder lets it through: only the ``..`` rule refuses it. Tested through
the studio's HTTP API (Starlette's test client), reading, saving and plotting.
"""

import warnings

import pytest

from rollerblader import get_gait
from rollerblader.gaits import save_gait

warnings.filterwarnings("ignore", message=".*httpx.*")
from starlette.testclient import TestClient  # noqa: E402

from rollerblader.studio import create_app  # noqa: E402

LOCAL = "http://127.0.0.1:8000"
INSIDE = ["sub/../x.toml", "sub/../sub/../x.toml", "sub/../sub/y.toml"]


@pytest.fixture()
def client(tmp_path):
    folder = tmp_path / "studio"
    (folder / "sub").mkdir(parents=True)
    (folder / "plain").mkdir()
    save_gait(get_gait("symmetric"), folder / "x.toml")
    save_gait(get_gait("antisymmetric"), folder / "sub" / "y.toml")
    with TestClient(create_app(folder), base_url=LOCAL) as c:
        c.folder = folder
        yield c


def _files(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*")
            if p.is_file()}


def test_the_names_without_dot_dot_are_served(client):
    # the same files by their plain names: the refusals below are about the name only
    for name in ("x.toml", "sub/y.toml"):
        r = client.get("/api/gait", params={"file": name})
        assert r.status_code == 200, r.text
    r = client.get("/api/sweep-plot", params={"dir": "plain"})
    assert r.status_code == 400 and "not a sweep folder" in r.json()["error"]["message"]


@pytest.mark.parametrize("name", INSIDE)
def test_a_dot_dot_name_inside_the_folder_is_refused_for_reading(client, name):
    r = client.get("/api/gait", params={"file": name})
    assert r.status_code == 403, f"{name!r} was not refused: {r.status_code} {r.text[:200]}"
    err = r.json()["error"]
    assert err["field"] == "file" and "'..'" in err["message"]


@pytest.mark.parametrize("name", INSIDE + ["sub/../new.toml"])
def test_a_dot_dot_name_inside_the_folder_is_refused_for_saving_and_writes_nothing(client,
                                                                                  name):
    before = _files(client.folder)
    g = get_gait("asymmetric").to_dict()
    r = client.post("/api/save", json={"path": name, "gait": g})
    assert r.status_code == 403, f"{name!r} was not refused: {r.status_code} {r.text[:200]}"
    assert r.json()["error"]["field"] == "path"
    assert _files(client.folder) == before, "the folder changed"


@pytest.mark.parametrize("name", ["sub/../plain", "plain/../plain"])
def test_a_dot_dot_folder_name_inside_the_folder_is_refused(client, name):
    r = client.get("/api/sweep-plot", params={"dir": name})
    assert r.status_code == 403, f"{name!r} was not refused: {r.status_code} {r.text[:200]}"
    err = r.json()["error"]
    assert err["field"] == "dir" and "'..'" in err["message"]
