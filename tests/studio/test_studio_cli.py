"""``rollerblader studio`` as a user runs it: a real process, real sockets, Ctrl-C."""

import json
import os
import signal
import socket
import subprocess
import time
import urllib.request

import pytest
from studio_support import rollerblader_cmd, start_server, stop_server
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


def run(*args, timeout=300, **kw):
    return subprocess.run(rollerblader_cmd() + list(args), capture_output=True, text=True,
                          timeout=timeout, **kw)


def test_serves_the_page_on_loopback_and_ctrl_c_exits_130_cleanly(gait_folder):
    proc, url = start_server(gait_folder)
    try:
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200 and b"rollerblader studio" in r.read()
        with urllib.request.urlopen(url + "api/gaits", timeout=10) as r:
            assert b"type1-gait1.toml" in r.read()
        # a page still connected when Ctrl-C comes is told, not left hanging
        with connect(url.replace("http://", "ws://") + "ws") as ws:
            ws.send(json.dumps({"type": "ping", "id": 1}))
            assert json.loads(ws.recv(timeout=10))["type"] == "pong"
            code, err = stop_server(proc)
            with pytest.raises(ConnectionClosed) as closed:
                ws.recv(timeout=10)
            assert closed.value.rcvd is not None and closed.value.rcvd.code == 1012
    finally:
        if proc.poll() is None:
            code, err = stop_server(proc)
    assert code == 130
    assert err.strip().splitlines() == ["rollerblader studio: interrupted"]


def test_a_port_in_use_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        r = run("studio", "--port", str(port), "--dir", str(tmp_path))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f"--port: {port} is already in use" in lines[0]


def test_a_missing_folder_is_one_line_and_exit_2(tmp_path):
    r = run("studio", "--port", "0", "--dir", str(tmp_path / "nope"))
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"rollerblader studio: error: --dir: got {str(tmp_path / 'nope')!r}, expected an "
        "existing folder"]


def test_another_host_only_when_asked_with_a_warning_and_open_starts_the_browser(tmp_path):
    opened = tmp_path / "opened.txt"
    fake = tmp_path / "fake-browser"
    fake.write_text(f"#!/bin/sh\necho \"$1\" > {opened}\n")
    fake.chmod(0o755)
    env = {**os.environ, "BROWSER": str(fake), "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(rollerblader_cmd() + ["studio", "--host", "0.0.0.0", "--port", "0",
                                                  "--dir", str(tmp_path), "--open"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()
        assert "serving" in line and "http://0.0.0.0:" in line
        deadline = time.monotonic() + 20
        while not opened.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert opened.read_text().strip().startswith("http://0.0.0.0:")
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    assert "warning: listening on 0.0.0.0" in err and "no authentication" in err
    assert proc.returncode == 130
