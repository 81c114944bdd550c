"""What a user sees, in a real browser: Debian's Chromium driven by Playwright (system browser).

A live session of the free-space scenario and the ``replay.html`` of a short run are opened,
screenshots are taken (saved under ``test-artifacts/``), and the robot must be drawn: its pixels
differ from the background (the same view with the robot hidden) over a region of plausible
size, and two screenshots at different times differ where the robot moved.
"""

import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import process_alive

from wbc.rundir import write_run
from wbc.runner import run
from wbc.scenario import load_scenario
from wbc.session import Session
from wbc.viz.live import LiveView

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--disable-dev-shm-usage",
    "--hide-scrollbars",
]
VIEWPORT = {"width": 800, "height": 600}
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    if shutil.which(CHROMIUM) is None:
        if os.environ.get("CI"):
            pytest.fail(f"{CHROMIUM} is missing: .ci/run must install Debian's chromium")
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
        yield b
        b.close()


def _pixels(page, name: str) -> np.ndarray:
    from io import BytesIO

    from PIL import Image

    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    data = page.screenshot(path=str(path))
    return np.asarray(Image.open(BytesIO(data)).convert("RGB"), dtype=np.int16)


def _mask(a: np.ndarray, b: np.ndarray, threshold: int = 30) -> np.ndarray:
    return np.abs(a - b).sum(axis=2) > threshold


def _bbox(mask: np.ndarray) -> tuple[int, int]:
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return int(cols[-1] - cols[0] + 1), int(rows[-1] - rows[0] + 1)


def _assert_robot_drawn(with_robot: np.ndarray, background: np.ndarray) -> np.ndarray:
    robot = _mask(with_robot, background)
    h, w = robot.shape
    fraction = robot.mean()
    assert 0.01 < fraction < 0.6, f"robot covers {fraction:.1%} of the view"
    bw, bh = _bbox(robot)
    assert 0.08 * w < bw < 0.95 * w and 0.15 * h < bh < 0.95 * h, (bw, bh)
    return robot


def _sync(view: LiveView, page, marker: str) -> None:
    """Wait until the page has received every command sent before ``marker``."""
    view.visualizer[f"/{marker}"].set_property("visible", False)
    page.wait_for_function(
        f"() => window.viewer && viewer.scene_tree.children['{marker}'] !== undefined",
        timeout=60_000,
    )


def test_live_session_shows_the_robot_moving(browser):
    session = Session(load_scenario("free_space_circle", ["duration=4"]))
    session.reset()
    with LiveView(speed=math.inf) as view:
        assert view.url.startswith("http://127.0.0.1:")
        session.step()
        view.show(session)  # builds the scene, draws tick 1
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(view.url)
        _sync(view, page, "sync_start")
        start = _pixels(page, "live_start")
        view.visualizer["wbc/robot"].set_property("visible", False)
        view.visualizer["wbc/tool"].set_property("visible", False)
        _sync(view, page, "sync_hidden")
        background = _pixels(page, "live_background")
        view.visualizer["wbc/robot"].set_property("visible", True)
        view.visualizer["wbc/tool"].set_property("visible", True)
        for _ in range(150):  # 3 s: the tool has moved along the circle
            session.step()
            view(session)
        view.show(session)
        _sync(view, page, "sync_later")
        later = _pixels(page, "live_later")
        page.close()
        pid = view.server.pid
    robot_start = _assert_robot_drawn(start, background)
    robot_later = _assert_robot_drawn(later, background)
    moved = _mask(start, later)
    assert moved.sum() > 200, "the robot did not move between the two screenshots"
    # what changed is where the robot was or is now (the trail line adds a few pixels)
    inside = (moved & (robot_start | robot_later)).sum() / moved.sum()
    assert inside > 0.8, f"only {inside:.0%} of the change is on the robot"
    assert not process_alive(pid)


def test_replay_html_plays_without_a_server(browser, tmp_path):
    out = tmp_path / "run"
    write_run(run(load_scenario("free_space_circle", ["duration=3"]), progress=False), out)
    html = out / "replay.html"
    assert html.is_file()
    page = browser.new_page(viewport=VIEWPORT)
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto(html.as_uri())
    page.wait_for_function("() => window.wbc_ready === true", timeout=90_000)
    assert all(u.startswith(("file:", "data:")) for u in requests), requests

    def at(t: float, name: str) -> np.ndarray:
        page.evaluate(
            f"() => {{ const a = viewer.animator; a.play(); a.pause(); a.seek({t}); "
            "viewer.set_dirty(); }"
        )
        return _pixels(page, name)

    duration = page.evaluate("() => viewer.animator.duration")
    assert duration == pytest.approx(3.0, abs=0.1)
    early = at(0.0, "replay_t0")
    late = at(2.8, "replay_t2.8")
    page.evaluate(
        "() => { for (const n of ['robot', 'tool']) "
        "viewer.scene_tree.find(['meshcat', 'wbc', n]).object.visible = false; "
        "viewer.set_dirty(); }"
    )
    background = _pixels(page, "replay_background")
    page.close()
    robot_early = _assert_robot_drawn(early, background)
    robot_late = _assert_robot_drawn(late, background)
    moved = _mask(early, late)
    assert moved.sum() > 200
    assert (moved & (robot_early | robot_late)).sum() / moved.sum() > 0.8
