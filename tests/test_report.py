"""report.html of a run and of a study, and the simplified, cached robot meshes of the replay.

What a user opens must be whole: every metric with its unit, every figure inside the page as a
data URI equal to the PNG file, the replay and the runs linked relatively; no network. The
mesh cache starts cold in every test (its own cache folder).
"""

import base64
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.studies.dataset import FILE_NAME, to_frame
from wbc.studies.report import study_report_html, write_study_report
from wbc.studies.summary import metric_unit
from wbc.viz import simplified_mesh
from wbc.viz.artifacts import write_run
from wbc.viz.replay import replay_html
from wbc.viz.report import REPORT_FILE, run_report_html
from wbc.viz.scene import Scene


class _Page(HTMLParser):
    """Collects the tags a report is checked by."""

    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.rows: list[list[str]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)

    def find(self, tag):
        return [a for t, a in self.tags if t == tag]


def _parse(path: Path) -> tuple[str, _Page]:
    text = path.read_text(encoding="utf-8")
    page = _Page()
    page.feed(text)
    return text, page


def _self_contained(text: str, page: _Page) -> None:
    assert "http://" not in text and "https://" not in text
    assert not page.find("link") and not page.find("script")
    for img in page.find("img"):
        assert img["src"].startswith("data:image/png;base64,")
    for a in page.find("a") + page.find("iframe"):
        ref = a.get("href", a.get("src"))
        assert ref and not ref.startswith("/") and ":" not in ref, ref  # relative


@pytest.fixture(autouse=True)
def cold_mesh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    simplified_mesh._simplified.cache_clear()
    yield tmp_path / "cache" / "wbc" / "meshes"
    simplified_mesh._simplified.cache_clear()


@pytest.fixture(scope="module")
def short_run():
    return run(
        load_scenario("free_space_circle", ["duration=1", "metrics.tracking_start=0.0"]),
        progress=False,
    )


def test_run_report_has_metrics_with_units_figures_and_replay(short_run, tmp_path):
    out = write_run(short_run, tmp_path / "run")
    text, page = _parse(out / REPORT_FILE)
    _self_contained(text, page)
    spec = short_run.scenario.spec
    assert spec.description and spec.description in text
    assert f"<h1>{spec.name}</h1>" in text
    table = {r[0]: r[1:3] for r in page.rows if len(r) == 4}
    m = short_run.metrics
    assert table["tracking_rms"] == [f"{m['tracking_rms']:.4g}", "m"]
    assert table["tick_us_median"][1] == "us" and table["duration_s"][1] == "s"
    assert table["completed"][0] == "yes"
    for name, value in m.items():
        if isinstance(value, float) and name in table:
            assert table[name][1] == metric_unit(name)
    # every figure of the run, as the bytes of its file
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) >= 3
    images = page.find("img")
    assert [i["alt"] for i in images] == [p.stem for p in pngs]
    for img, png in zip(images, pngs, strict=True):
        assert base64.b64decode(img["src"].split(",", 1)[1]) == png.read_bytes()
    assert [f["src"] for f in page.find("iframe")] == ["replay.html"]
    for a in page.find("a"):
        assert (out / a["href"]).is_file(), a["href"]


def test_the_metrics_table_is_ordered_by_meaning_with_every_unit(short_run):
    # issue 21, item 17: outcome first, timings last, a unit in every row, group headings
    metrics = {"tick_us_median": 12.0, **short_run.metrics, "my_own_metric": 1.5}
    page = _Page()
    page.feed(run_report_html("s", "", metrics))
    rows = [r for r in page.rows if r and r[0] != "metric"]
    groups = [r[0] for r in rows if len(r) == 1]
    assert groups[0] == "outcome" and groups[-2:] == ["timing", "other"]
    assert groups.index("tracking") < groups.index("limits") < groups.index("solver")
    names = [r[0] for r in rows if len(r) == 4]
    assert names[0] == "completed" and names[-1] == "my_own_metric"
    assert names.index("tracking_rms") < names.index("wall_s") < names.index("tick_us_median")
    assert names.count("tick_us_median") == 1
    assert all(r[2] for r in rows if len(r) == 4), [r for r in rows if len(r) == 4 and not r[2]]
    assert [r for r in rows if r[0] == "my_own_metric"] == [["my_own_metric", "1.5", "-", ""]]
    assert {"scenario", "solver", "warnings", "stop_reason"}.isdisjoint(names)


def test_run_report_without_artifacts(short_run, tmp_path):
    out = write_run(short_run, tmp_path / "run", artifacts=False)
    text, page = _parse(out / REPORT_FILE)
    _self_contained(text, page)
    assert not page.find("iframe") and not page.find("img")
    assert "No replay was written" in text and "No figures were written" in text
    assert any(r[0] == "tracking_rms" for r in page.rows)


def test_study_report_links_each_run_and_shows_units(short_run, tmp_path):
    study = tmp_path / "study"
    write_run(short_run, study / "a", artifacts=False)
    rows = [
        {"run_id": "a", "status": "completed", "stop_reason": None, "plant.dt": 0.001,
         "tracking_rms": 0.0012, "force_rms": None, "run_dir": "a"},
        {"run_id": "b", "status": "error", "stop_reason": "ValueError: x", "plant.dt": 0.002,
         "tracking_rms": None, "force_rms": None, "run_dir": None},
    ]  # fmt: skip
    to_frame(rows).to_parquet(study / FILE_NAME)
    (study / "summary.md").write_text("# Sweep\n\n| group | runs |\n")
    write_run(short_run, tmp_path / "figs")
    shutil.copy(tmp_path / "figs" / "force.png", study / "overlay_force.png")
    path = write_study_report(study, "Sweep of free_space_circle", "free_space_circle",
                              ["plant.dt"])  # fmt: skip
    text, page = _parse(path)
    _self_contained(text, page)
    assert load_scenario("free_space_circle").spec.description in text
    head, *body = [r for r in page.rows if r and r[0] in ("run", "a", "b")]
    assert head[:3] == ["run", "plant.dt", "status"] and "tracking_rms [m]" in head
    assert "force_rms [N]" not in head  # no run has it
    assert body[0][:3] == ["a", "0.001", "completed"] and body[1][2] == "error"
    assert body[0][head.index("tracking_rms [m]")] == "0.0012"
    links = [a["href"] for a in page.find("a")]
    assert links == ["a/report.html"]  # the run that raised has no directory
    assert [i["alt"] for i in page.find("img")] == ["overlay_force"]
    assert "| group | runs |" in text
    # the same page from the rows directly
    assert study_report_html(study, "t", "", rows).count("<tr>") == 3


def test_simplified_meshes_are_cached_and_keep_the_shape(panda, cold_mesh_cache):
    from wbc.viz.robot_visuals import visual_parts

    dae = [p.mesh_path for p in visual_parts(panda) if p.mesh_path.suffix == ".dae"]
    path = next(p for p in dae if p.name == "link3.dae")
    assert not cold_mesh_cache.exists()
    groups = simplified_mesh.simplified_collada(path)
    files = list(cold_mesh_cache.glob("*.npz"))
    assert len(files) == 1
    original = simplified_mesh._read_collada(path)
    n0 = sum(len(g.faces) for g in original)
    n1 = sum(len(g.faces) for g in groups)
    assert n1 <= simplified_mesh.KEEP_FRACTION * n0 + simplified_mesh.MIN_TRIANGLES * len(groups)
    assert n1 < 0.3 * n0
    # the outline holds: the bounding box moves by less than 1 mm
    lo0 = np.min([g.vertices[np.unique(g.faces)].min(axis=0) for g in original], axis=0)
    hi0 = np.max([g.vertices[np.unique(g.faces)].max(axis=0) for g in original], axis=0)
    lo1 = np.min([g.vertices.min(axis=0) for g in groups], axis=0)
    hi1 = np.max([g.vertices.max(axis=0) for g in groups], axis=0)
    assert np.abs(lo1 - lo0).max() < 1e-3 and np.abs(hi1 - hi0).max() < 1e-3
    for g in groups:  # unit normals, one per vertex, colours of the file
        assert g.normals.shape == g.vertices.shape
        assert np.allclose(np.linalg.norm(g.normals, axis=1), 1.0, atol=1e-5)
    assert {g.color for g in groups} == {g.color for g in original}
    # a second process reads the cache: the same arrays
    simplified_mesh._simplified.cache_clear()
    again = simplified_mesh.simplified_collada(path)
    for a, b in zip(groups, again, strict=True):
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
        assert a.color == b.color and a.shininess == b.shininess
    # a damaged cache file is simplified again and replaced
    files[0].write_bytes(b"not a zip")
    simplified_mesh._simplified.cache_clear()
    third = simplified_mesh.simplified_collada(path)
    assert np.array_equal(third[0].faces, groups[0].faces)
    assert files[0].stat().st_size > 1000


def test_an_unwritable_cache_is_skipped(panda, tmp_path, monkeypatch):
    from wbc.viz.robot_visuals import visual_parts

    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # the cache dir cannot be created
    path = next(p.mesh_path for p in visual_parts(panda) if p.mesh_path.name == "link7.dae")
    assert simplified_mesh.simplified_collada(path)
    assert blocker.is_file()


def test_replay_of_the_longest_panda_run_is_at_most_3_mb(short_run):
    """The bundled panda scenarios last up to 75 s: 20 frames per second of animation."""
    from wbc.bundled import bundled_dir

    specs = [load_scenario(p.stem).spec for p in bundled_dir("scenarios").glob("*.yaml")]
    longest = max(s.duration for s in specs if s.robot == "panda")
    assert longest == 75.0
    cols = short_run.columns
    n = len(cols["t"])
    dt = float(cols["t"][1] - cols["t"][0])
    reps = int(np.ceil(longest / (n * dt)))
    long = {k: np.tile(np.asarray(v), reps) for k, v in cols.items()}
    long["t"] = np.arange(n * reps) * dt
    scene = Scene(short_run.robot, short_run.scenario.spec, short_run.path)
    html, info = replay_html(scene, long)
    assert info["duration"] >= longest - 0.1
    assert len(html.encode("utf-8")) <= 3_000_000
    full, _ = replay_html(
        Scene(short_run.robot, short_run.scenario.spec, short_run.path, mesh_detail="full"),
        cols,
    )
    assert len(full) > 10_000_000  # what it was
