"""Every text the project writes into a page is escaped (issue 21, item 4).

A script payload goes into every text field of a scenario (its name, description, stack and
level names, even the folder it lies in) and of the studies (the varied and sampled values, the
success criterion); the run and the studies are short (0.2 s, one or two runs, one worker).
Every ``.html`` file written must parse to the same tags as without the payload: no ``<script>``
of the payload, no tag with an ``on...`` attribute, and the payload shown as text. The
markdown files must hold no raw tag of it either.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml

from wbc.cli import main as cli
from wbc.studies.summary import markdown_code, markdown_text
from wbc.viz.recorder import script_json

PAYLOAD = "</title><script>alert(1)</script>\"'<img src=x onerror=alert(2)>"
SHORT = ["--set", "duration=0.2"]


class _Tags(HTMLParser):
    """Start tags, their attributes, the text of ``<script>`` and ``<title>`` elements."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict]] = []
        self.scripts: list[str] = []
        self.titles: list[str] = []
        self.text: list[str] = []
        self._in: str | None = None

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag in ("script", "title"):
            self._in = tag
            (self.scripts if tag == "script" else self.titles).append("")

    def handle_endtag(self, tag):
        if tag == self._in:
            self._in = None

    def handle_data(self, data):
        if self._in == "script":
            self.scripts[-1] += data
        elif self._in == "title":
            self.titles[-1] += data
        else:
            self.text.append(data)


def _check_page(path: Path) -> _Tags:
    text = path.read_text(encoding="utf-8")
    assert "<script>alert" not in text and "<img src=x" not in text, path
    page = _Tags()
    page.feed(text)
    page.close()
    for tag, attrs in page.tags:
        assert tag != "img" or "onerror" not in attrs, (path, tag, attrs)
        assert not any(a.startswith("on") for a in attrs), (path, tag, attrs)
    for script in page.scripts:
        assert "alert(1)" not in script and "alert(2)" not in script, path
    assert len(page.titles) == 1, (path, page.titles)  # one title: nothing closed it early
    return page


def _check_folder(folder: Path) -> list[Path]:
    pages = sorted(folder.rglob("*.html"))
    for path in pages:
        _check_page(path)
    for path in folder.rglob("*.md"):
        # outside code spans (shown as written), every "<" is escaped: no tag can start
        text = re.sub(r"(`+).*?\1", "", path.read_text(encoding="utf-8"))
        assert not re.search(r"(?<!\\)<", text), (path, text)
    return pages


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    """A short free-space scenario with the payload in every text, in a folder named by it."""
    # the payload holds a "/", so its two halves are nested folders: the path holds it whole
    folder = tmp_path_factory.mktemp("xss") / PAYLOAD
    folder.mkdir(parents=True)
    assert PAYLOAD in str(folder)
    bundled = yaml.safe_load((Path(cli.__file__).parents[2] / "scenarios" /
                              "free_space_circle.yaml").read_text())  # fmt: skip
    stack = yaml.safe_load((Path(cli.__file__).parents[2] / "tasks" /
                            "free_space.yaml").read_text())  # fmt: skip
    stack["name"] = PAYLOAD
    for level in stack["levels"]:
        level["name"] = PAYLOAD
    bundled.update(name=PAYLOAD, description=PAYLOAD + " description")
    bundled["controller"]["stack"] = stack
    bundled["metrics"] = {}
    path = folder / "payload.yaml"
    path.write_text(yaml.safe_dump(bundled, sort_keys=False))
    return path


def test_script_json_cannot_end_its_script_element():
    value = {"a": "</script><!--<script>", "b": "\u2028\u2029"}
    text = script_json(value)
    assert "<" not in text and "\u2028" not in text and "\u2029" not in text
    assert json.loads(text) == value


def test_markdown_text_is_plain_and_code_spans_hold_their_backticks():
    assert markdown_text(PAYLOAD).count("\\<") == PAYLOAD.count("<")
    assert markdown_text("[x](javascript:alert(1))") == "[x]\\(javascript:alert(1))"
    assert markdown_text("[-4000, 800)") == "[-4000, 800)"  # a bin stays readable
    assert markdown_text("a | b\nc") == "a \\| b c"  # one table cell, one line
    assert markdown_code("a `b` c") == "``a `b` c``"


def test_a_run_folder_escapes_the_scenario_texts(scenario, tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", str(scenario), *SHORT, "--out", str(out)]) in (0, 3)
    pages = {p.name: p for p in _check_folder(out)}
    assert {"replay.html", "report.html"} <= set(pages)
    assert _check_page(pages["replay.html"]).titles == [f"wbc replay: {PAYLOAD}"]
    report = _check_page(pages["report.html"])
    assert report.titles == [f"wbc run: {PAYLOAD}"]
    assert PAYLOAD in "".join(report.text)  # shown as text, not dropped
    iframes = [a for t, a in report.tags if t == "iframe"]
    assert [a["src"] for a in iframes] == ["replay.html"]


def test_the_study_pages_escape_names_values_and_criterion(scenario, tmp_path, capsys):
    criterion = f"completed or description == {PAYLOAD!r}"
    compare = tmp_path / "compare"
    code = cli.main(["compare", str(scenario), "--solvers", "hqp", *SHORT, "--jobs", "1",
                     "--out", str(compare)])  # fmt: skip
    assert code == 0
    sweep = tmp_path / "sweep"
    code = cli.main(["sweep", str(scenario), "--vary", f"description={PAYLOAD},plain", *SHORT,
                     "--success", criterion, "--jobs", "1", "--out", str(sweep)])  # fmt: skip
    assert code == 0
    montecarlo = tmp_path / "montecarlo"
    code = cli.main(["montecarlo", str(scenario), "--runs", "2", "--seed", "1", "--sample",
                     f"description=choice({PAYLOAD},plain)", *SHORT, "--success", criterion,
                     "--artifacts", "--jobs", "1", "--out", str(montecarlo)])  # fmt: skip
    assert code == 0
    for folder in (compare, sweep, montecarlo):
        pages = _check_folder(folder)
        assert folder / "report.html" in pages
        assert any(p.name == "replay.html" for p in pages), folder
        study = _check_page(folder / "report.html")
        assert PAYLOAD in study.titles[0]
    sweep_page = _check_page(sweep / "report.html")
    assert PAYLOAD in "".join(sweep_page.text)  # the varied value, as text
    summary = (sweep / "summary.md").read_text()
    assert criterion in summary  # in a code span, as written
    montecarlo_page = _check_page(montecarlo / "report.html")
    assert PAYLOAD in "".join(montecarlo_page.text)  # the drawn value (seed 1 draws it)
