"""The Fidelity table's rows: each claim has a command, a measured figure and a verdict of a kind.

The verdict kinds are the page's own (``docs/fidelity.md``): ``yes``, ``calibrated`` (matched by
choosing a named parameter), ``partly``, ``no``, each followed by its reason; the commands name a
registered study or a bundled scenario, so a renamed study cannot leave a row behind.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from wbc.runs.scenario import available_scenarios
from wbc.studies.registry import STUDIES

PAGE = Path(__file__).resolve().parents[1] / "docs" / "fidelity.md"
KINDS = ("yes", "calibrated", "partly", "no")


def claim_rows() -> list[list[str]]:
    """The claim rows of the first table: five cells, heading rows (bold) left out."""
    rows = []
    for line in PAGE.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):  # the first table ends at the first section
            break
        if not line.startswith("| ") or line.startswith("| claim") or line.startswith("| **"):
            continue
        rows.append([cell.strip() for cell in line.strip().strip("|").split(" | ")])
    return rows


def test_every_claim_row_has_five_cells_and_a_verdict_of_a_kind_with_its_reason():
    rows = claim_rows()
    assert len(rows) >= 30
    for cells in rows:
        assert len(cells) == 5, cells[0]
        claim, paper, command, measured, verdict = cells
        assert claim and paper and measured, claim
        assert "`" in command, f"{claim}: no command"
        kind, colon, reason = verdict.partition(": ")
        assert kind in KINDS and colon and len(reason) > 10, f"{claim}: verdict {verdict[:40]!r}"


def test_every_study_and_scenario_a_row_names_exists():
    studies, scenarios = set(STUDIES.names()), set(available_scenarios())
    for cells in claim_rows():
        command = cells[2]
        for name in re.findall(r"wbc study run ([a-z0-9_]+)", command):
            assert name in studies, f"{cells[0]}: no study {name}"
        for name in re.findall(r"wbc run ([a-z0-9_]+)", command):
            assert name in scenarios, f"{cells[0]}: no scenario {name}"


@pytest.mark.parametrize("kind", KINDS)
def test_the_page_explains_each_verdict_kind(kind):
    assert f"- **{kind}**: " in PAGE.read_text(encoding="utf-8")
