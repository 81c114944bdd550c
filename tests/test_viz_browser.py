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
from urllib.parse import unquote

import numpy as np
import pytest
from helpers import process_alive

from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.viz.artifacts import write_run
from wbc.viz.live import LiveView

# the meshcat viewers these tests start take the first free port from 7000: one worker runs
# them all, one after the other (pytest -n with --dist loadgroup), so none takes another's
pytestmark = pytest.mark.xdist_group("meshcat")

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


# -- report.html and the simplified replay ----------------------------------------------------

SILHOUETTE_IOU = 0.97
"""Least intersection over union of the robot's silhouettes, simplified against full meshes.

With ``P`` boundary pixels and area ``A`` (about 1 000 and 17 000 for the panda at the default
camera in 800 x 600), a mean displacement of the outline by ``d`` pixels flips about ``P d``
pixels, so IoU ~ 1 - P d / A: 0.97 allows d ~ 0.5 px, less than a pixel (~2 mm at the work).
Measured: IoU 0.996, d = 0.08 px.
"""

BOUNDARY_OFFSET_PX = 0.4
"""Most mean displacement of the outline [px]: pixels that differ per boundary pixel."""

SHADING_DIFFERENCE = 12.0
"""Most mean difference of the lit robot's pixels, per channel [of 255]: same look, not only
same outline (measured: 6.6)."""

_BLACK_ROBOT = """() => {
  viewer.scene_tree.find(['meshcat', 'wbc', 'robot']).object.traverse(o => {
    if (!o.material) return;
    for (const m of [].concat(o.material)) {
      m.color.setRGB(0, 0, 0);
      if (m.specular) m.specular.setRGB(0, 0, 0);
      if (m.emissive) m.emissive.setRGB(0, 0, 0);
    }
  });
  viewer.set_dirty();
}"""

_HIDE = """() => { for (const n of ['robot', 'tool'])
  viewer.scene_tree.find(['meshcat', 'wbc', n]).object.visible = false; viewer.set_dirty(); }"""

_SEEK0 = "() => { const a = viewer.animator; a.play(); a.pause(); a.seek(0); viewer.set_dirty(); }"


@pytest.fixture(scope="module")
def cold_cache_run(tmp_path_factory):
    """A short run, its meshes simplified from a cold cache (a folder of its own)."""
    from wbc.viz import simplified_mesh

    cache = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(cache))
        simplified_mesh._simplified.cache_clear()
        record = run(load_scenario("free_space_circle", ["duration=2"]), progress=False)
        out = write_run(record, tmp_path_factory.mktemp("report") / "run")
        assert list((cache / "wbc" / "meshes").glob("*.npz"))
        yield record, out
    simplified_mesh._simplified.cache_clear()


def _element_pixels(locator, name: str) -> np.ndarray:
    from io import BytesIO

    from PIL import Image

    ARTIFACTS.mkdir(exist_ok=True)
    data = locator.screenshot(path=str(ARTIFACTS / f"{name}.png"))
    return np.asarray(Image.open(BytesIO(data)).convert("RGB"), dtype=np.int16)


def _images_loaded(page) -> list[list]:
    page.wait_for_function("() => [...document.images].every(i => i.complete)", timeout=60_000)
    return page.evaluate("() => [...document.images].map(i => [i.alt, i.naturalWidth])")


def test_run_report_draws_its_figures_and_replay(browser, cold_cache_run):
    _, out = cold_cache_run
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto((out / "report.html").as_uri(), timeout=120_000)
    images = _images_loaded(page)
    pngs = sorted(p.stem for p in out.glob("*.png"))
    assert sorted(alt for alt, _ in images) == pngs and len(pngs) >= 3
    assert all(width > 100 for _, width in images), images
    frame = next(f for f in page.frames if f.url.endswith("/replay.html"))
    frame.wait_for_function("() => window.wbc_ready === true", timeout=120_000)
    frame.evaluate(_SEEK0)
    iframe = page.locator("iframe.replay")
    iframe.scroll_into_view_if_needed()
    frame.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    view = _element_pixels(iframe, "report_replay")
    frame.evaluate(_HIDE)
    frame.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    background = _element_pixels(iframe, "report_replay_background")
    page.close()
    assert all(u.startswith(("file:", "data:")) for u in requests), requests
    _assert_robot_drawn(view, background)


def test_study_report_shows_figures_and_links_the_runs(browser, cold_cache_run, tmp_path):
    """A study folder as the studies write it: run directories, the dataset, overlays."""
    from wbc.studies.dataset import FILE_NAME, to_frame
    from wbc.studies.report import write_study_report
    from wbc.viz.figures import overlay_figures

    record, run_dir = cold_cache_run
    out = tmp_path / "study"
    rows = []
    for label in ("solver=hqp", "solver=nullspace"):
        shutil.copytree(run_dir, out / label)
        rows.append({"run_id": label, "status": "completed", "stop_reason": None,
                     **record.metrics, "run_dir": label})  # fmt: skip
    to_frame(rows).to_parquet(out / FILE_NAME)
    overlay_figures({r["run_id"]: record.columns for r in rows}, out)
    write_study_report(out, "Sweep of free_space_circle", "free_space_circle")
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    page.goto((out / "report.html").as_uri(), timeout=120_000)
    images = _images_loaded(page)
    assert len(images) == len(list(out.glob("*.png"))) >= 2
    assert all(width > 100 for _, width in images), images
    links = page.evaluate("() => [...document.querySelectorAll('table.runs a')].map(a => a.href)")
    assert len(links) == 2
    page.goto(links[1], timeout=120_000)  # the run's own report, from the study's
    assert unquote(page.url).endswith("/solver=nullspace/report.html"), page.url
    assert all(width > 100 for _, width in _images_loaded(page))
    assert page.locator("iframe.replay").count() == 1
    page.close()


def _silhouette(browser, html: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The lit view at t = 0 and the robot's mask (drawn black, against the robot hidden)."""
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(html.as_uri(), timeout=180_000)
    page.wait_for_function("() => window.wbc_ready === true", timeout=180_000)
    page.evaluate(_SEEK0)
    lit = _pixels(page, f"{name}_lit")
    page.evaluate(_BLACK_ROBOT)
    black = _pixels(page, f"{name}_black")
    page.evaluate(_HIDE)
    background = _pixels(page, f"{name}_background")
    page.close()
    return lit, _mask(black, background, threshold=60)


@pytest.mark.slow  # the full meshes' page takes a browser 10-40 s to parse
def test_simplified_replay_looks_like_the_full_one(browser, cold_cache_run, tmp_path):
    from wbc.viz.replay import replay_html
    from wbc.viz.scene import Scene

    record, out = cold_cache_run
    simplified = out / "replay.html"
    full_scene = Scene(record.robot, record.scenario.spec, record.path, mesh_detail="full")
    full = tmp_path / "full.html"
    full.write_text(replay_html(full_scene, record.columns)[0], encoding="utf-8")
    assert full.stat().st_size > 4 * simplified.stat().st_size
    lit_full, mask_full = _silhouette(browser, full, "replay_full")
    lit_simple, mask_simple = _silhouette(browser, simplified, "replay_simplified")
    area = mask_full.sum()
    assert 0.01 < area / mask_full.size < 0.6
    iou = (mask_full & mask_simple).sum() / (mask_full | mask_simple).sum()
    pad = np.pad(mask_full, 1)
    interior = pad[1:-1, 1:-1] & pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    boundary = (mask_full & ~interior).sum()
    offset = (mask_full ^ mask_simple).sum() / boundary
    assert iou >= SILHOUETTE_IOU, f"IoU {iou:.4f}, mean outline offset {offset:.2f} px"
    assert offset <= BOUNDARY_OFFSET_PX, f"mean outline offset {offset:.2f} px"
    both = mask_full & mask_simple
    shading = np.abs(lit_full - lit_simple)[both].mean()
    assert shading <= SHADING_DIFFERENCE, f"mean shading difference {shading:.1f}"
