"""The README is a front page: its test command is exactly what CI runs, its links resolve."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
MAX_README_LINES = 170
LINK = re.compile(r"\]\(([^)\s]+)\)")
GENERATED = {
    # written while the site is built (docs/hooks/reference.py), never on disk
    "reference/columns.md",
    "reference/declarations.md",
    "reference/registries.md",
}


def _bash_blocks(text):
    blocks, inside, current = [], False, []
    for line in text.splitlines():
        if line.startswith("```bash"):
            inside, current = True, []
        elif line.startswith("```") and inside:
            blocks.append("\n".join(current).strip())
            inside = False
        elif inside:
            current.append(line)
    return blocks


def _prose(text):
    """The text outside fenced blocks (a link inside one is an example, not a link)."""
    out, inside = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            inside = not inside
        elif not inside:
            out.append(line)
    return "\n".join(out)


def _placeholders():
    """Pages of the site's navigation that the hook stands in for while they are missing."""
    hook = (DOCS / "hooks/reference.py").read_text()
    block = hook[hook.index("PLACEHOLDERS = {") : hook.index("}", hook.index("PLACEHOLDERS = {"))]
    return set(re.findall(r'"([\w/.-]+\.md)":', block))


def test_readme_opens_with_two_commands_and_ci_runs_the_second():
    blocks = _bash_blocks((ROOT / "README.md").read_text())
    assert len(blocks) >= 2
    main_job, tests = blocks[0], blocks[1]
    assert "wbc run" in main_job
    assert "pytest" in tests and "ruff check" in tests and "ruff format --check" in tests
    ci_lines = [ln for ln in (ROOT / ".ci/run").read_text().splitlines() if ln and ln[0] != "#"]
    assert tests in ci_lines
    assert ci_lines[-1] == tests  # CI ends with exactly the README's test command


def test_readme_is_a_front_page():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= MAX_README_LINES
    assert re.search(r"!\[[^\]]+\]\(docs/img/[\w.-]+\.png\)", text)  # a picture, described
    assert "mkdocs serve" in text and "mkdocs build --strict" in text


def test_every_relative_link_of_the_readme_and_the_docs_resolves():
    pages = [ROOT / "README.md", *(p for p in DOCS.rglob("*.md") if "hooks" not in p.parts)]
    stand_ins = GENERATED | _placeholders()
    broken = []
    for page in pages:
        for target in LINK.findall(_prose(page.read_text())):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue  # a URL, or an anchor of the same page
            path = (page.parent / target.split("#")[0]).resolve()
            inside_docs = path.is_relative_to(DOCS) and path.relative_to(DOCS).as_posix()
            if not path.exists() and inside_docs not in stand_ins:
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert not broken, broken
