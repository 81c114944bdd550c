"""The documentation site builds with warnings as errors, and the examples of its pages run.

Every fenced ``python`` block of a page runs in a fresh Python process, and every line of a
``bash`` block that starts with ``wbc `` runs as a command, in the order of the page, from a
temporary working folder of its own per page. An HTML comment on the line before a block's
fence changes that (the convention of docs/about.md): ``<!-- docs-test: skip -- REASON -->`` does
not run it, ``<!-- docs-test: ARGS -->`` adds ARGS to each ``wbc run`` line.
"""

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import markdown
import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
WBC = Path(sys.executable).parent / "wbc"
MARKER = re.compile(r"^<!-- docs-test: (.*) -->$")
SKIP = re.compile(r"^skip -- (\S.*)$")
FENCE = re.compile(r"^(\s*)```(\w*)\s*$")
MAX_SKIPPED = 4
"""Blocks the site may leave unrun (hardware, a server, files of the reader's)."""
EXAMPLE_TIMEOUT_S = 300


def pages() -> list[Path]:
    """README.md and every Markdown page of the site."""
    found = sorted(p for p in DOCS.rglob("*.md") if "hooks" not in p.relative_to(DOCS).parts)
    return [ROOT / "README.md", *found]


@dataclass
class Block:
    """A fenced block of a page."""

    page: Path
    line: int  # of the opening fence, from 1
    lang: str
    code: str
    marker: str | None  # the docs-test comment before it, if any


def blocks(page: Path) -> list[Block]:
    """The page's fenced blocks, each with the docs-test marker on the line before it."""
    lines = page.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang, start = m.group(1), m.group(2), i
        i += 1
        body = []
        while i < len(lines) and lines[i].strip() != "```":
            body.append(lines[i][len(indent) :])
            i += 1
        i += 1
        before = MARKER.match(lines[start - 1].strip()) if start else None
        out.append(Block(page, start + 1, lang, "\n".join(body), before and before.group(1)))
    return out


def markers(page: Path) -> list[tuple[int, str]]:
    """Every docs-test marker of a page: (line from 1, its text)."""
    return [
        (n + 1, m.group(1))
        for n, line in enumerate(page.read_text().splitlines())
        if (m := MARKER.match(line.strip()))
    ]


def commands(block: Block) -> list[list[str]]:
    """The ``wbc`` commands of a bash block (continued lines joined), with the marker's args."""
    joined = block.code.replace("\\\n", " ")
    extra = shlex.split(block.marker) if block.marker else []
    out = []
    for line in joined.splitlines():
        if not line.startswith("wbc "):
            continue
        argv = shlex.split(line, comments=True)
        if argv[1] == "run" or argv[1:3] == ["hw", "run"]:
            argv += extra
        out.append([str(WBC), *argv[1:]])
    return out


def runnable(page: Path) -> list[Block]:
    """The blocks of a page that its test runs."""
    return [
        b
        for b in blocks(page)
        if not (b.marker and SKIP.match(b.marker))
        and (b.lang == "python" or (b.lang == "bash" and commands(b)))
    ]


def _id(page: Path) -> str:
    return str(page.relative_to(ROOT))


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return out


def _text(html: str) -> str:
    import html as html_module

    return html_module.unescape(re.sub(r"<[^>]+>", " ", html))


def test_site_builds_strict_with_the_generated_reference(site):
    from wbc.control.formulation import FORMULATIONS
    from wbc.control.references import REFERENCES
    from wbc.control.tasks import TASKS
    from wbc.control.updaters import UPDATERS
    from wbc.model.servos import SERVOS
    from wbc.model.tool_shape import TOOL_SHAPES
    from wbc.solvers import SOLVERS

    registries = _text((site / "reference/registries/index.html").read_text())
    for registry in (TASKS, UPDATERS, SOLVERS, SERVOS, TOOL_SHAPES, REFERENCES, FORMULATIONS):
        for name in registry.names():
            assert f" {name} " in registries, (registry.kind, name)
    # a parameter with its unit: pose_tracking's kp [1/s^2]
    assert re.search(r"kp\s+float\s+\S+\s+1/s\^2", registries)
    columns = _text((site / "reference/columns/index.html").read_text())
    for name in ("t", "force_n", "solver_relaxed", "u_z_plus", "delta", "sensor_fault"):
        assert f" {name} " in columns, name
    fields = _text((site / "reference/declarations/index.html").read_text())
    for field in ("friction_velocity_eps", "rate_hz", "locked_joints", "levels"):
        assert f" {field} " in fields, field
    api = _text((site / "api/controller/index.html").read_text())
    assert "Controller" in api and "tick" in api  # from the docstrings


def test_the_hook_escapes_what_it_writes_from_declarations():
    path = DOCS / "hooks/reference.py"
    spec = importlib.util.spec_from_file_location("docs_reference_hook", path)
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    hostile = "<script>alert(1)</script> a | b *bold* _it_ `code` [x](y) \\ & '\""
    table = hook.table(["name", "description"], [[hook.code("a|b"), hook.text(hostile)]])
    html = markdown.markdown(table, extensions=["tables"])
    assert html.count("<td>") == 2  # no pipe split a cell
    for markup in ("<script>", "<em>", "<strong>", '<a href="y"'):
        assert markup not in html
    assert hostile in _text(html).replace("  ", " ")


@pytest.mark.parametrize("page", [p for p in pages() if runnable(p)], ids=_id)
def test_the_examples_of_a_page_run(page, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "WBC_PACKS": ""}
    for n, block in enumerate(runnable(page)):
        where = f"{_id(page)}:{block.line}"
        if block.lang == "python":
            script = tmp_path / f"example_{n}.py"
            script.write_text(block.code + "\n")
            argvs = [[sys.executable, str(script)]]
        else:
            argvs = commands(block)
        for argv in argvs:
            done = subprocess.run(
                argv,
                cwd=tmp_path,
                capture_output=True,
                text=True,
                env=env,
                timeout=EXAMPLE_TIMEOUT_S,
            )
            assert done.returncode == 0, f"{where}: {shlex.join(argv)}\n{done.stdout}{done.stderr}"


def test_the_docs_test_markers_are_few_explained_and_placed():
    skipped = []
    for page in pages():
        fenced = {b.line - 1 for b in blocks(page)}  # the line before each fence
        for line, text in markers(page):
            where = f"{_id(page)}:{line}"
            assert line in fenced, f"{where}: a docs-test marker not just before a fence"
            skip = SKIP.match(text)
            if skip:
                skipped.append(where)
            else:
                assert text.startswith("--"), f"{where}: {text!r} is neither skip nor args"
    assert len(skipped) <= MAX_SKIPPED, skipped
    examples = sum(len(runnable(p)) for p in pages())
    assert examples >= 4 * len(skipped), (examples, skipped)


def test_the_editor_support_page_says_how_to_use_the_schemas():
    from wbc.cli.schema import schema_line

    page = (DOCS / "editor-support.md").read_text()
    assert "wbc schema --out schemas" in page
    assert schema_line("scenario") in page
