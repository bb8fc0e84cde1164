"""The studio's HTTP API, in process (Starlette's test client)."""

import json
import math
import warnings

import numpy as np
import pytest

from rollerblader import Robot, get_gait, load_gait
from rollerblader.simulation import simulate

warnings.filterwarnings("ignore", message=".*httpx.*")
from starlette.testclient import TestClient  # noqa: E402

from rollerblader.studio import create_app  # noqa: E402

LOCAL = "http://127.0.0.1:8000"
WS_URL = "ws://127.0.0.1:8000/ws"


@pytest.fixture()
def client(gait_folder, tmp_path):
    folder = tmp_path / "dir"
    folder.mkdir()
    for f in gait_folder.glob("*.toml"):
        (folder / f.name).write_text(f.read_text())
    with TestClient(create_app(folder, max_body=4096), base_url=LOCAL) as c:
        c.folder = folder
        yield c


def test_the_page_and_its_files_are_served_from_the_package(client):
    page = client.get("/")
    assert page.status_code == 200 and "<canvas id=\"path\"" in page.text
    for name in ("studio.js", "studio.css"):
        r = client.get(f"/static/{name}")
        assert r.status_code == 200 and len(r.text) > 1000
    # nothing is fetched from elsewhere: every src/href of the page is local
    assert "http://" not in page.text and "https://" not in page.text
    assert client.get("/static/../app.py").status_code == 404


def test_the_listing_names_builtin_gaits_and_the_folders_files(client):
    data = client.get("/api/gaits").json()
    assert {"symmetric", "antisymmetric", "gait1"} <= {g["name"] for g in data["builtin"]}
    assert data["files"] == sorted(p.name for p in client.folder.glob("*.toml"))


def test_a_gait_file_is_read_through_the_gait_file_reader(client):
    r = client.get("/api/gait", params={"file": "type1-gait1.toml"})
    assert r.status_code == 200
    assert r.json()["gait"] == load_gait(str(client.folder / "type1-gait1.toml")).to_dict()


def test_a_broken_gait_file_is_reported_as_the_gait_file_reader_words_it(client):
    (client.folder / "typo.toml").write_text(
        '[left]\ngamma = { offset = 0.0, amplitdue = 0.3 }\nd = 0.345\n'
        '[right]\ngamma = 0.1\nd = 0.345\n')
    (client.folder / "syntax.toml").write_text("[left\n")
    err = client.get("/api/gait", params={"file": "typo.toml"}).json()["error"]
    assert err["field"] == "gait.left.gamma.amplitdue"
    err = client.get("/api/gait", params={"file": "syntax.toml"}).json()["error"]
    assert "syntax.toml" in err["message"] and "not valid TOML" in err["message"]
    assert str(client.folder) not in err["message"]
    r = client.get("/api/gait", params={"file": "missing.toml"})
    assert r.status_code == 400 and "no such file" in r.json()["error"]["message"]


@pytest.mark.parametrize("name", ["../type1-gait1.toml", "/etc/passwd", "sub/../../x.toml",
                                  "..%2Fx.toml"])
def test_path_traversal_is_refused_with_403(client, name):
    for r in (client.get("/api/gait", params={"file": name}),
              client.post("/api/save", json={"path": name,
                                             "gait": get_gait("symmetric").to_dict()})):
        assert r.status_code == 403, r.text
        assert r.json()["error"]["field"] in ("file", "path")
    assert not (client.folder.parent / "x.toml").exists()


def test_validation_errors_name_the_field_as_the_gait_file_reader_does(client):
    g = get_gait("symmetric").to_dict()
    g["left"]["gamma"]["amplitude"] = 2.0
    r = client.post("/api/validate", json={"gait": g})
    assert r.status_code == 400
    err = r.json()["error"]
    assert err["field"] == "gait.left.gamma"
    assert "pi/2" in err["message"]
    g = get_gait("gait1").to_dict()
    g["right"]["phases"][0]["duration"] = 0
    err = client.post("/api/validate", json={"gait": g}).json()["error"]
    assert err["field"] == "gait.right.phases[0].duration"
    assert client.post("/api/validate", json={"gait": get_gait("gait2").to_dict()}).json() == \
        {"ok": True}


def test_save_writes_a_gait_file_that_load_gait_reads_back(client):
    g = get_gait("asymmetric").to_dict()
    g["name"] = "mine"
    r = client.post("/api/save", json={"path": "mine.toml", "gait": g})
    assert r.json() == {"saved": "mine.toml"}
    back = load_gait(str(client.folder / "mine.toml"))
    assert back.to_dict() == {**g}
    assert "mine.toml" in client.get("/api/gaits").json()["files"]
    # an invalid gait is not written at all
    g["period"] = -1
    r = client.post("/api/save", json={"path": "bad.toml", "gait": g})
    assert r.status_code == 400 and r.json()["error"]["field"] == "gait.period"
    assert not (client.folder / "bad.toml").exists()
    assert not [p for p in client.folder.iterdir() if p.name.startswith(".")]


def test_oversized_and_malformed_bodies_are_refused(client):
    big = json.dumps({"path": "x.toml", "gait": {"name": "x" * 5000}})
    r = client.post("/api/save", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413
    # a body without a length (chunked) is counted as it arrives
    r = client.post("/api/save", content=iter([b"{" + b" " * 3000, b" " * 3000 + b"}"]),
                    headers={"content-type": "application/json"})
    assert r.status_code == 413
    r = client.post("/api/save", content=b"{not json",
                    headers={"content-type": "application/json"})
    assert r.status_code == 400 and "not valid JSON" in r.json()["error"]["message"]
    assert not (client.folder / "x.toml").exists()


def test_the_simulation_is_the_exact_simulator_and_the_symmetric_gait_goes_straight(client):
    g = get_gait("symmetric")
    out = client.post("/api/simulate", json={"gait": g.to_dict(), "cycles": 5}).json()
    ref = simulate(Robot(), g, cycles=5)
    assert out["end"] == {"x": float(ref.q[-1, 0]), "y": float(ref.q[-1, 1]),
                          "theta": float(ref.q[-1, 2])}
    s = out["samples"]
    assert len(s["t"]) == 501 and s["t"][-1] == 5.0
    # docs/conventions.md, Reference gaits: y = 0 and theta = 0 all along, moving forwards
    assert max(abs(v) for v in s["y"]) < 1e-9 and max(abs(v) for v in s["theta"]) < 1e-9
    assert s["x"][-1] > 1.0 and bool(np.all(np.diff(s["x"]) >= -1e-9))
    # singular instants where gamma1 = gamma2 = 0.3 sin(2 pi t) = 0: every half cycle
    assert out["singular"] == pytest.approx([k / 2 for k in range(11)], abs=1e-9)


def test_events_are_the_schedule_of_the_type1_gait(client):
    out = client.post("/api/simulate", json={"gait": get_gait("gait1").to_dict(),
                                             "cycles": 2}).json()
    # docs/conventions.md, Reference gaits: leg 1 pushes at 0, lifts at the end of COAST (0.75 T), lands at T;
    # leg 2 runs half a cycle behind
    got = [(round(e["t"], 9), e["kind"], e["blade"]) for e in out["events"]]
    expected = sorted([(0.25, "liftoff", 1), (0.5, "touchdown", 1), (0.75, "liftoff", 0),
                       (1.0, "touchdown", 0), (1.25, "liftoff", 1), (1.5, "touchdown", 1),
                       (1.75, "liftoff", 0), (2.0, "touchdown", 0)])
    assert got == expected
    assert out["singular"] == []
    c1 = np.array(out["samples"]["contact1"])
    t = np.array(out["samples"]["t"])
    assert not c1[(t > 0.76) & (t < 0.99)].any() and c1[(t > 0.01) & (t < 0.74)].all()


def test_long_runs_are_decimated_to_2000_samples_keeping_the_end(client):
    out = client.post("/api/simulate", json={"gait": get_gait("asymmetric").to_dict(),
                                             "cycles": 50}).json()
    s = out["samples"]
    assert len(s["t"]) <= 2001 and s["t"][-1] == 50.0
    assert s["x"][-1] == pytest.approx(out["end"]["x"], abs=1e-6)
    r = client.post("/api/simulate", json={"gait": get_gait("symmetric").to_dict(),
                                           "cycles": 51})
    assert r.status_code == 400 and r.json()["error"]["field"] == "cycles"
    assert math.isfinite(out["summary"]["energy_final"])


def test_requests_from_other_sites_and_other_host_names_are_refused(client):
    g = get_gait("symmetric").to_dict()
    body = json.dumps({"path": "csrf.toml", "gait": g})
    # another site's page posting to the studio (the browser names that site in Origin)
    r = client.post("/api/save", content=body, headers={
        "content-type": "application/json", "origin": "http://evil.example"})
    assert r.status_code == 403 and r.json()["error"]["field"] == "origin"
    # a form-like post (no preflight in a browser) is not JSON and is refused
    r = client.post("/api/save", content=body, headers={"content-type": "text/plain"})
    assert r.status_code == 400 and "application/json" in r.json()["error"]["message"]
    assert not (client.folder / "csrf.toml").exists()
    # DNS rebinding: the page of evil.example resolved to 127.0.0.1 names its own host
    r = client.get("/api/gaits", headers={"host": "evil.example:8000"})
    assert r.status_code == 403
    # the page's own origin is fine
    r = client.post("/api/save", content=body, headers={
        "content-type": "application/json", "origin": LOCAL})
    assert r.status_code == 200 and (client.folder / "csrf.toml").exists()


def test_a_websocket_from_another_sites_page_is_refused(client):
    from starlette.websockets import WebSocketDisconnect

    with pytest.raises(WebSocketDisconnect) as exc, client.websocket_connect(
            "/ws", headers={"origin": "http://evil.example"}) as ws:
        ws.receive_json()
    assert exc.value.code == 1008
    with client.websocket_connect(WS_URL, headers={"origin": LOCAL}) as ws:
        ws.send_text(json.dumps({"type": "ping", "id": 1}))
        assert ws.receive_json() == {"type": "pong", "id": 1}
