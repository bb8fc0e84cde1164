"""The Analyse panel's sweeps: the folder's sweeps listed, their plot drawn by the sweep
package as a PNG, bad columns and paths refused naming the field, and the page showing the
image in headless Chromium."""

import io
import json
import logging
import os
import shutil
import threading
import time
import warnings

import numpy as np
import pytest
from PIL import Image
from studio_support import start_server, stop_server

from rollerblader.sweep.engine import EngineOptions
from rollerblader.sweep.plot import plot_sweep
from rollerblader.sweep.run import run_sweep
from rollerblader.sweep.spec import parse_spec

warnings.filterwarnings("ignore", message=".*httpx.*")
from starlette.testclient import TestClient  # noqa: E402

from rollerblader.studio import Workspace, create_app  # noqa: E402
from rollerblader.studio.workspace import MAX_SWEEPS  # noqa: E402

LOCAL = "http://127.0.0.1"
AMPLITUDES = [0.25, 0.3]      # rad
MASSES = [2.0, 3.0, 4.0]      # kg


def make_sweeps(specs):
    """Real sweeps (the package's spec, engine and store) on an in-process Dask cluster
    of one single-threaded worker; ``specs``: {output folder: spec table}."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None, silence_logs=logging.CRITICAL) as cluster, \
            Client(cluster, set_as_default=False) as client:
        for out, table in specs.items():
            run_sweep(parse_spec(table), out, options=EngineOptions(client=client))


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """A studio folder with a 2 x 3 grid sweep in ``runs/study``, a 4-point sample sweep,
    a sweep description without finished runs, a broken description, a plain sub-folder,
    a hidden sweep, a gait file, and a link to a sweep outside the folder."""
    base = tmp_path_factory.mktemp("studio-sweeps")
    d = base / "studio"
    (d / "runs").mkdir(parents=True)
    make_sweeps({
        d / "runs" / "study": {"gait": "symmetric", "cycles": 1, "grid": {
            "left.gamma.amplitude": AMPLITUDES, "robot.M": MASSES}},
        d / "sample": {"gait": "symmetric", "cycles": 1, "sample": {
            "n": 4, "seed": 3, "robot.M": [MASSES[0], MASSES[-1]]}}})
    (d / "empty").mkdir()
    shutil.copy(d / "runs" / "study" / "_sweep.json", d / "empty" / "_sweep.json")
    (d / "broken").mkdir()
    (d / "broken" / "_sweep.json").write_text("{not json")
    (d / "plain").mkdir()
    shutil.copytree(d / "runs" / "study", d / ".hidden")
    shutil.copytree(d / "runs" / "study", base / "outside")
    os.symlink(base / "outside", d / "link-out")
    shutil.copy(d / "runs" / "study" / "_spec.toml", d / "plain" / "not-a-sweep.toml")
    return d


@pytest.fixture()
def client(root):
    with TestClient(create_app(root), base_url=LOCAL) as c:
        yield c


def files_under(d):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def decode(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def test_the_listing_names_each_sweep_inside_the_folder_with_its_parameters(client):
    r = client.get("/api/sweeps")
    assert r.status_code == 200
    by_name = {s["name"]: s for s in r.json()["sweeps"]}
    # hidden names, links leaving the folder and plain folders are not sweeps here
    assert sorted(by_name) == ["broken", "empty", "runs/study", "sample"]
    study = by_name["runs/study"]
    assert study["kind"] == "grid" and study["gait"] == "symmetric"
    assert study["runs"] == len(AMPLITUDES) * len(MASSES) and study["parts"] >= 1
    assert study["parameters"] == [
        {"path": "left.gamma.amplitude", "unit": "rad", "values": AMPLITUDES},
        {"path": "robot.M", "unit": "kg", "values": MASSES}]
    columns = {c["name"]: c["unit"] for c in study["columns"]}
    assert columns["dx_per_cycle"] == "m" and columns["dtheta_per_cycle"] == "rad"
    assert columns["energy_final"] == "J"
    assert "key" not in columns and "status" not in columns  # numeric figures only
    sample = by_name["sample"]
    assert sample["kind"] == "sample" and sample["runs"] == 4
    assert sample["parameters"] == [{"path": "robot.M", "unit": "kg", "low": MASSES[0],
                                     "high": MASSES[-1]}]
    assert by_name["empty"]["parts"] == 0
    assert "error" in by_name["broken"] and "unreadable" in by_name["broken"]["error"]
    # a sweep folder's copied spec is not offered as a gait file; other .toml files are
    files = client.get("/api/gaits").json()["files"]
    assert "plain/not-a-sweep.toml" in files
    assert not any(f.endswith("_spec.toml") for f in files)


def test_the_plot_is_the_sweep_packages_heat_map_as_a_png(client, root, tmp_path):
    before = files_under(root)
    r = client.get("/api/sweep-plot", params={"dir": "runs/study", "x": "robot.M",
                                              "y": "left.gamma.amplitude",
                                              "color": "dx_per_cycle"})
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    img = decode(r.content)
    assert img.shape == (600, 800, 3)                      # the default size
    colours = np.unique(img.reshape(-1, 3), axis=0)
    assert len(colours) > 50 and img.std() > 20            # not blank
    # the same picture as plot_sweep draws into a file (the sweep-plot command's)
    plot_sweep(root / "runs" / "study", tmp_path / "ref.png", x="robot.M",
               y="left.gamma.amplitude", color="dx_per_cycle")
    assert np.array_equal(img, decode((tmp_path / "ref.png").read_bytes()))
    # another column, another size, another picture; nothing written in the folder
    r2 = client.get("/api/sweep-plot", params={"dir": "runs/study", "x": "robot.M",
                                               "y": "left.gamma.amplitude",
                                               "color": "energy_final", "size": "400x300"})
    assert r2.status_code == 200 and decode(r2.content).shape == (300, 400, 3)
    assert files_under(root) == before


def test_a_sample_of_one_parameter_is_a_line_plot(client, root, tmp_path):
    r = client.get("/api/sweep-plot", params={"dir": "sample", "color": "energy_final"})
    assert r.status_code == 200
    plot_sweep(root / "sample", tmp_path / "ref.png", color="energy_final")
    assert np.array_equal(decode(r.content), decode((tmp_path / "ref.png").read_bytes()))


def test_a_listing_stops_at_its_limit(tmp_path):
    for i in range(MAX_SWEEPS + 5):
        (tmp_path / f"s{i:04d}").mkdir()
        (tmp_path / f"s{i:04d}" / "_sweep.json").write_text("{}")
    names = Workspace(tmp_path).list_sweeps()
    assert names == [f"s{i:04d}" for i in range(MAX_SWEEPS)]


def test_the_event_loop_answers_while_a_plot_is_drawn(client):
    done = []

    def big_plot():
        r = client.get("/api/sweep-plot", params={"dir": "runs/study", "size": "2400x1800"})
        done.append((r.status_code, time.monotonic()))

    with client.websocket_connect("ws://127.0.0.1/ws") as ws:
        th = threading.Thread(target=big_plot)
        th.start()
        time.sleep(0.05)  # the plot request is in (an early ping would only pass anyway)
        ws.send_text(json.dumps({"type": "ping", "id": 1}))
        assert ws.receive_json()["type"] == "pong"
        pong = time.monotonic()
        th.join(60)
    # the ping is answered while the plot is still drawn in its worker thread
    assert done and done[0][0] == 200 and pong < done[0][1]


def test_a_line_over_one_parameter_needs_the_other_held(client):
    q = {"dir": "runs/study", "x": "robot.M", "line": "1"}
    r = client.get("/api/sweep-plot", params=q)
    assert r.status_code == 400 and r.json()["error"]["field"] == "at"
    assert "left.gamma.amplitude" in r.json()["error"]["message"]
    r = client.get("/api/sweep-plot", params={**q, "at": "left.gamma.amplitude=0.3"})
    assert r.status_code == 200 and decode(r.content).std() > 20


@pytest.mark.parametrize(("query", "field", "needle"), [
    ({"color": "nope"}, "color", "'nope'"),
    ({"color": "key"}, "color", "dx_per_cycle"),
    ({"x": "robot.m"}, "x", "'robot.m'"),
    ({"y": "robot.M", "x": "robot.M"}, "y", "other than"),
    ({"at": "robot.M"}, "at", "PATH=VALUE"),
    ({"at": "robot.M=inf"}, "at", "finite"),
    ({"size": "10x10"}, "size", "200..2400"),
    ({"line": "maybe"}, "line", "0 or 1"),
])
def test_bad_plot_requests_are_400_naming_the_field(client, query, field, needle):
    r = client.get("/api/sweep-plot", params={"dir": "runs/study", **query})
    assert r.status_code == 400
    err = r.json()["error"]
    assert err["field"] == field and err["message"].startswith(f"{field}: ")
    assert needle in err["message"]


@pytest.mark.parametrize("name", ["../outside", "/tmp", "runs/../../outside", "link-out",
                                  ".hidden", "runs\\study", "C:/x", ""])
def test_paths_leaving_the_folder_are_refused_with_403(client, root, name):
    r = client.get("/api/sweep-plot", params={"dir": name})
    assert r.status_code == 403
    err = r.json()["error"]
    assert err["field"] == "dir" and "inside the studio folder" in err["message"]
    assert str(root.parent) not in err["message"]


@pytest.mark.parametrize(("name", "needle"), [
    ("empty", "no finished runs"), ("plain", "not a sweep folder"),
    ("missing", "existing folder"), ("broken", "unreadable")])
def test_folders_that_hold_no_plottable_sweep_are_400_naming_dir(client, root, name, needle):
    r = client.get("/api/sweep-plot", params={"dir": name})
    assert r.status_code == 400
    err = r.json()["error"]
    assert err["field"] == "dir" and needle in err["message"]
    assert str(root) not in err["message"]                 # the page's name, not the path


def test_a_plot_request_without_a_folder_names_dir(client):
    r = client.get("/api/sweep-plot")
    assert r.status_code == 400 and r.json()["error"]["field"] == "dir"


# ---------------------------------------------------------------------------------------
# The page, in headless Chromium (the browser_context fixture of conftest.py).

@pytest.fixture(scope="module")
def sweep_server(root):
    proc, url = start_server(root)
    yield url
    stop_server(proc)


def test_the_page_shows_the_chosen_sweeps_plot_and_errors_by_the_field(browser_context,
                                                                      sweep_server):
    page = browser_context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(sweep_server)
        page.wait_for_function("document.querySelectorAll('#sweep-dir option').length > 4",
                               timeout=30000)
        page.locator("#sweep-dir").select_option("runs/study")
        page.wait_for_function("window.studio.state.sweeps.plots >= 1", timeout=30000)
        img = page.locator("#sweep-img")
        size = img.evaluate("i => [i.complete, i.naturalWidth, i.naturalHeight]")
        assert size == [True, 800, 600]
        shot = np.asarray(Image.open(io.BytesIO(img.screenshot())).convert("RGB")).astype(int)
        assert shot.std() > 20
        assert page.locator("#sweep-x").input_value() == "left.gamma.amplitude"
        assert page.locator("#sweep-y").input_value() == "robot.M"
        # the same parameter on both axes: the API's message under the y field
        page.locator("#sweep-y").select_option("left.gamma.amplitude")
        err = page.locator('[data-sweep-error-for="y"]')
        err.wait_for(state="visible", timeout=30000)
        assert err.inner_text().startswith("y: got 'left.gamma.amplitude'")
        # a column change draws again and clears the error
        page.locator("#sweep-y").select_option("robot.M")
        page.locator("#sweep-color").select_option("energy_final")
        page.wait_for_function("window.studio.state.sweeps.plots >= 3", timeout=30000)
        assert err.inner_text() == ""
        # a folder without finished runs: its message under the sweep select
        page.locator("#sweep-dir").select_option("empty")
        derr = page.locator('[data-sweep-error-for="dir"]')
        derr.wait_for(state="visible", timeout=30000)
        assert "no finished runs" in derr.inner_text()
    finally:
        page.close()
    assert not errors, f"errors in the page: {errors}"
