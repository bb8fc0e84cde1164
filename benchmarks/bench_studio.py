"""The studio's responsiveness, measured against the bare simulator in the same run.

* baseline: one bare ``simulate`` call, 5 cycles of a Type II gait (the page's default
  ``symmetric`` with the left amplitude changed, so no cache helps);
* WebSocket round trip: a ``simulate`` request to its result, from a Python client;
* in the browser (headless Chromium, Playwright): from a slider's input event (a real key
  press on the slider) to the path and plots redrawn on the canvas, and to the next frame
  presented after that; target <= 100 ms (median);
* the animation's frames per second (requestAnimationFrame, 3 s), target >= 50 (60 is the cap).

Run: ``python benchmarks/bench_studio.py`` (needs /usr/bin/chromium).
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from rollerblader import Robot, get_gait
from rollerblader.gaits import gait_from_dict
from rollerblader.simulation import simulate

TARGET_MS = 100.0
TARGET_FPS = 50.0  # rAF is capped at the display rate, 60 Hz in headless Chromium
N = 40
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def variant(i: int) -> dict:
    g = get_gait("symmetric").to_dict()
    g["left"]["gamma"]["amplitude"] = 0.25 + 0.002 * i
    return g


def ms(values) -> str:
    v = sorted(values)
    return (f"median {statistics.median(v):6.1f} ms, p95 {v[int(0.95 * (len(v) - 1))]:6.1f} ms, "
            f"max {v[-1]:6.1f} ms")


def main() -> int:
    from rollerblader.studio import serve

    robot = Robot()
    simulate(robot, get_gait("symmetric"), cycles=5)  # compile / load kernels
    base = []
    for i in range(N):
        g = gait_from_dict(variant(i))
        t0 = time.perf_counter()
        simulate(robot, g, cycles=5)
        base.append(1e3 * (time.perf_counter() - t0))
    print(f"bare simulate, 5 cycles Type II:      {ms(base)}")

    folder = tempfile.mkdtemp(prefix="bench-studio-")
    urls: list[str] = []
    threading.Thread(target=serve, args=(folder, "127.0.0.1", 0),
                     kwargs={"on_ready": urls.append}, daemon=True).start()
    while not urls:
        time.sleep(0.02)
    url = urls[0]

    from websockets.sync.client import connect

    rtt = []
    with connect(url.replace("http", "ws") + "ws", max_size=None) as ws:
        for i in range(N):
            t0 = time.perf_counter()
            ws.send(json.dumps({"type": "simulate", "id": i, "gait": variant(i), "cycles": 5}))
            reply = json.loads(ws.recv())
            rtt.append(1e3 * (time.perf_counter() - t0))
            assert reply["type"] == "result", reply
    print(f"WebSocket request -> result:         {ms(rtt)}")

    if not Path(CHROMIUM).exists():
        print(f"{CHROMIUM} missing: browser part skipped")
        return 0
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        ctx = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM,
                                                   args=ARGS, headless=True,
                                                   viewport={"width": 1400, "height": 1000})
        page = ctx.new_page()
        page.goto(url)
        page.wait_for_function("window.studio && window.studio.state.results > 0")
        slider = page.locator('input[type=range][data-field="gait.left.gamma.amplitude"]')
        slider.focus()
        for i in range(N):
            n = page.evaluate("window.studio.state.paintLatencies.length")
            page.keyboard.press("ArrowLeft" if i % 2 else "ArrowRight")
            page.wait_for_function(f"window.studio.idle() && "
                                   f"window.studio.state.paintLatencies.length > {n}")
        drawn = page.evaluate("window.studio.state.latencies")[-N:]
        painted = page.evaluate("window.studio.state.paintLatencies")[-N:]
        print(f"browser: slider -> path redrawn:      {ms(drawn)}")
        print(f"browser: slider -> frame presented:   {ms(painted)}")
        f0, t0 = page.evaluate("[window.studio.state.frames, performance.now()]")
        page.wait_for_timeout(3000)
        f1, t1 = page.evaluate("[window.studio.state.frames, performance.now()]")
        fps = (f1 - f0) / ((t1 - t0) / 1000)
        print(f"browser: animation                    {fps:6.1f} frames per second")
        ctx.close()
    med = statistics.median(painted)
    print(f"ratio browser latency / bare simulate: {med / statistics.median(base):.1f}")
    ok = med <= TARGET_MS and fps >= TARGET_FPS
    print(f"target: median slider->frame <= {TARGET_MS:.0f} ms and >= {TARGET_FPS:.0f} fps: "
          f"{'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
