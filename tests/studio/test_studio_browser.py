"""End to end in headless Chromium (Playwright): the real server, the real page."""

import io

import numpy as np
import pytest
from PIL import Image

from rollerblader import Robot, load_gait
from rollerblader.analysis.outline import robot_outline
from rollerblader.gaits import gait_from_dict
from rollerblader.simulation import simulate

PATH_RGB = np.array([0x1F, 0x6F, 0xEB])  # the page's path colour


def canvas_pixels(page, selector) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.locator(selector).screenshot()))
                      .convert("RGB")).astype(int)


def path_pixels(img) -> int:
    return int((np.abs(img - PATH_RGB).sum(axis=2) < 60).sum())


def end_of(page) -> dict:
    return page.evaluate("window.studio.state.end")


def simulate_page_gait(page):
    g = gait_from_dict(page.evaluate("window.studio.state.gait"))
    return simulate(Robot(), g, cycles=page.evaluate("window.studio.state.cycles")).q[-1, :3]


def wait_results(page, n):
    page.wait_for_function(f"window.studio.state.results >= {n}", timeout=20000)


def test_the_page_draws_the_exact_simulation_of_the_symmetric_gait(page):
    end = end_of(page)
    ref = simulate_page_gait(page)
    assert [end["x"], end["y"], end["theta"]] == pytest.approx(list(ref), abs=1e-12)
    assert end["x"] > 1.0 and abs(end["y"]) < 1e-9
    img = canvas_pixels(page, "#path")
    assert img.std() > 10 and path_pixels(img) > 300
    for plot in ("#plot-theta", "#plot-xi", "#plot-energy"):
        assert canvas_pixels(page, plot).std() > 5
    # the animation runs: frames advance and the canvas is not blank
    f0 = page.evaluate("window.studio.state.frames")
    page.wait_for_function(f"window.studio.state.frames > {f0 + 10}")
    assert canvas_pixels(page, "#anim").std() > 3


def test_the_page_outline_is_the_packages_robot_outline(page):
    robot = Robot()
    for q in ([0.3, -0.2, 0.7, 0.25, 0.3, -0.4, 0.4], [0, 0, 0, 0, 0.27, 0, 0.27]):
        js = page.evaluate("([q, b]) => window.studio.outline(q, b)", [q, robot.b])
        py = robot_outline(np.array(q), robot)
        for key in ("plate", "legs", "blades", "contacts", "heading"):
            assert np.allclose(np.array(js[key]), py[key], atol=1e-12), key


def test_moving_a_slider_reruns_and_redraws_the_path(page):
    before = end_of(page)
    img0 = canvas_pixels(page, "#path")
    n = page.evaluate("window.studio.state.results")
    slider = page.locator('input[type=range][data-field="gait.left.gamma.amplitude"]')
    slider.focus()
    for _ in range(5):
        page.keyboard.press("ArrowRight")  # 0.30 -> 0.35 rad, a real user's input
    page.wait_for_function("Math.abs(window.studio.state.gait.left.gamma.amplitude - 0.35)"
                           " < 1e-9")
    wait_results(page, n + 1)
    page.wait_for_function("window.studio.idle()")  # the last coalesced request is back
    after = end_of(page)
    assert after != before
    # the asymmetric gait no longer goes straight; the page shows the exact run
    ref = simulate_page_gait(page)
    assert [after["x"], after["y"], after["theta"]] == pytest.approx(list(ref), abs=1e-12)
    assert abs(after["y"]) > 1e-3
    img1 = canvas_pixels(page, "#path")
    assert np.abs(img1 - img0).sum() > 1000 and path_pixels(img1) > 300


def test_an_invalid_value_shows_the_api_error_next_to_its_field(page):
    field = page.locator('input[type=number][data-field="gait.right.d.offset"]')
    field.fill("0.7")
    msg = page.locator('[data-error-for="gait.right.d"]')
    msg.wait_for(state="visible")
    assert "0.15..0.6 m" in msg.text_content()
    field.fill("0.345")
    page.wait_for_function("document.querySelector('[data-error-for=\"gait.right.d\"]')"
                           ".textContent === ''")


def test_save_and_reload_a_gait_file(page, gait_folder):
    page.locator('input[type=number][data-field="gait.left.d.amplitude"]').fill("0.06")
    page.locator("#save-path").fill("studio-saved.toml")
    page.click("#save")
    page.wait_for_function("window.studio.state.lastSaved === 'studio-saved.toml'")
    saved = load_gait(str(gait_folder / "studio-saved.toml"))
    assert saved.left.d.amplitude == 0.06
    # load something else, then the saved file again
    page.select_option("#source", "builtin:gait1")
    page.wait_for_function("window.studio.state.gait.left.type === 'stroke'")
    page.select_option("#source", "file:studio-saved.toml")
    page.wait_for_function("window.studio.state.source === 'file:studio-saved.toml'")
    value = page.locator('input[type=number][data-field="gait.left.d.amplitude"]').input_value()
    assert float(value) == 0.06
    # a name that leaves the folder is refused and nothing is written
    page.locator("#save-path").fill("../escaped.toml")
    page.click("#save")
    page.wait_for_function("document.getElementById('save-status').className.includes('bad')")
    assert "inside the studio folder" in page.text_content("#save-status")
    assert not (gait_folder.parent / "escaped.toml").exists()


def test_driving_with_the_keys_moves_the_robot(page):
    page.click("#drive-toggle")
    page.keyboard.down("ArrowUp")
    page.wait_for_function("window.studio.state.drive.pose[0] > 0.8", timeout=20000)
    page.keyboard.up("ArrowUp")
    x, y, th = page.evaluate("window.studio.state.drive.pose")
    assert x > 0.8 and abs(y) < 1e-6 and abs(th) < 1e-6  # forward is straight ahead
    assert page.text_content("#cmd-x") not in ("–", "0")
    img = canvas_pixels(page, "#anim")
    assert path_pixels(img) > 50 and img.std() > 5
    # released: it coasts (the left blade lifted) and keeps going
    page.wait_for_function("document.getElementById('drive-status').textContent"
                           ".startsWith('coasting')", timeout=20000)
    x1 = page.evaluate("window.studio.state.drive.pose[0]")
    page.wait_for_function(f"window.studio.state.drive.pose[0] > {x1 + 0.1}")
    # Space brakes: the robot comes to rest
    page.keyboard.down("Space")
    page.wait_for_timeout(1500)
    page.keyboard.up("Space")
    p1 = page.evaluate("window.studio.state.drive.pose")
    page.wait_for_timeout(500)
    assert page.evaluate("window.studio.state.drive.pose") == pytest.approx(p1, abs=1e-9)
    # turning left turns counter-clockwise
    th0 = p1[2]
    page.keyboard.down("ArrowLeft")
    page.wait_for_function(f"window.studio.state.drive.pose[2] > {th0 + 0.5}", timeout=20000)
    page.keyboard.up("ArrowLeft")
    # Reset: back at rest at the origin (pieces asked for before it are not played)
    page.click("#drive-reset")
    page.wait_for_function("window.studio.state.drive.pieces >= 2")
    page.wait_for_timeout(300)
    assert page.evaluate("window.studio.state.drive.pose") == [0, 0, 0]


def test_a_gamepad_stick_drives_the_robot(browser_context, server):
    # No gamepad is attached here, so the browser's Gamepad API is given one that holds
    # its left stick pushed forward (axis 1 = -1), as a real pad reports it.
    pg = browser_context.new_page()
    pg.add_init_script("""
        const pad = { id: "test pad", connected: true, index: 0, mapping: "standard",
                      axes: [0, -1, 0, 0], buttons: [{ pressed: false, value: 0 }] };
        navigator.getGamepads = () => [pad];
    """)
    try:
        pg.goto(server)
        pg.wait_for_function("window.studio && window.studio.state.results > 0")
        assert "test pad" in pg.text_content("#gamepad")
        pg.click("#drive-toggle")
        pg.wait_for_function("window.studio.state.drive.pose[0] > 0.5", timeout=20000)
        x, y, th = pg.evaluate("window.studio.state.drive.pose")
        assert abs(y) < 1e-6 and abs(th) < 1e-6
    finally:
        pg.close()
