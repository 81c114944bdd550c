"""``wbc study list`` and ``wbc study run``: the registered studies, their folder, bad input, and
a study added by a pack exactly as ``docs/how-to/study.md`` says."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from wbc.cli import main as cli
from wbc.studies.dataset import read_rows
from wbc.studies.registry import STUDIES, VariantStudy

HOW_TO = Path(__file__).resolve().parent.parent / "docs" / "how-to" / "study.md"

PAPER_STUDIES = {
    "solanes2018_cac_tune",
    "solanes2018_jacobian_error",
    "solanes2018_lateral",
    "solanes2018_reorient",
    "solanes2018_filter",
    "solanes2018_face",
    "solanes2018_gain_convergence",
    "solanes2018_asg_fsg",
    "solanes2018_dynamic",
    "solanes2018_noise",
    "gierlak2021_adaptation",
    "gierlak2021_disturbance",
    "gierlak2021_stiffness",
    "gierlak2021_defects",
    "gierlak2021_fig10",
}
"""One study per ``--study`` branch of the former benchmark scripts."""


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_list_shows_every_paper_study_with_its_parameters_and_units(capsys):
    assert cli.main(["study", "list"]) == 0
    out = capsys.readouterr().out
    listed = {line.split()[0] for line in out.splitlines() if line and not line[0].isspace()}
    assert listed >= PAPER_STUDIES
    assert "    cutoffs_hz: [Hz] the sensor's cut-off frequencies (default [73.0," in out
    assert "    runs: [-] sign patterns per error (seeds 0 .. runs-1) (default 20)" in out


@pytest.mark.parametrize("name", sorted(PAPER_STUDIES))
def test_every_paper_study_declares_units_and_builds_its_runs(name):
    study = STUDIES.get(name)
    assert study.name == name and study.description
    for param, info in study.Params.model_fields.items():
        assert re.match(r"\[[^\]]+\] ", info.description or ""), (name, param)
    if issubclass(study, VariantStudy):  # the default runs, as the former scripts ran them
        labels = [v.label for v in study().variants(study.Params())]
        assert labels and len(set(labels)) == len(labels)


def test_run_writes_the_dataset_summary_and_report(tmp_path, capsys):
    out = tmp_path / "filter"
    argv = ["study", "run", "solanes2018_filter", "--jobs", "1", "--quiet", "--out", str(out)]
    argv += ["--set", "cutoffs_hz=[73]", "--set", "duration=4"]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "# solanes2018_filter" in printed and '"filter_73"' in printed
    rows = read_rows(out / "results.parquet")
    assert [(r["run_id"], r["status"]) for r in rows] == [("filter_73", "completed")]
    numbers = json.loads((out / "numbers.json").read_text())
    # 4.6.3: a first-order filter at 73 Hz passes 1 / sqrt(1 + (25/73)^2) = 0.946 at 25 Hz
    assert numbers["filter"]["filter_73"]["gain_at_25Hz"] == pytest.approx(0.946, abs=5e-4)
    assert numbers["filter"]["filter_73"]["ok"] is True
    assert '"gain_at_25Hz": 0.946' in (out / "summary.md").read_text()
    report = (out / "report.html").read_text()
    assert "solanes2018_filter" in report and "filter_73" in report
    assert (out / "overlay_force_n.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["solanes2018_filtr"],
            "unknown study 'solanes2018_filtr' (did you mean 'solanes2018_filter'?)",
        ),
        (["solanes2018_filter", "--set", "cutoffs=[73]"], "did you mean 'cutoffs_hz'"),
        (["solanes2018_filter", "--set", "duration=-1"], "duration: "),
        (["solanes2018_filter", "--set", "duration"], "--set 'duration': expected PARAM=VALUE"),
        (["solanes2018_filter", "--set", "duration=1", "--set", "duration=2"], "given twice"),
        (["solanes2018_jacobian_error", "--set", "runs=many"], "runs: "),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert cli.main(["study", "run", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert message in err
    assert not out.exists()  # refused before any work


def test_a_folder_of_the_users_is_refused_and_left_alone(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    code = cli.main(["study", "run", "solanes2018_filter", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert "is not a wbc study directory" in err and err.count("\n") == 1
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


def test_the_how_to_page_adds_a_study_in_a_pack_that_is_listed_and_runs(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    blocks = _python_blocks(HOW_TO.read_text())
    assert len(blocks) == 2
    exec(compile(blocks[0], str(HOW_TO), "exec"), {})  # writes the pack my_studies
    exec(compile(blocks[1], str(HOW_TO), "exec"), {})  # loads it and runs press_rates
    rows = read_rows(tmp_path / "runs/press_rates/results.parquet")
    assert [(r["run_id"], r["status"]) for r in rows] == [
        ("rate_50", "completed"),
        ("rate_100", "completed"),
    ]
    numbers = json.loads((tmp_path / "runs/press_rates/numbers.json").read_text())
    assert set(numbers) == {"rate_50", "rate_100"}
    assert all(n["force_peak_N"] > 0 and n["stop"] is None for n in numbers.values())
    assert (tmp_path / "runs/press_rates/report.html").is_file()
    capsys.readouterr()
    assert cli.main(["study", "list"]) == 0
    out = capsys.readouterr().out
    assert re.search(
        r"^press_rates +the static press at several control rates: the force peak per rate$",
        out,
        re.M,
    )
    assert "    rates_hz: [Hz] control rates (default [50.0, 100.0])" in out
    # a second run into the same folder computes nothing
    argv = ["study", "run", "press_rates", "--out", "runs/press_rates", "--set", "duration=0.5"]
    assert cli.main(argv) == 0
    assert "resume: 2 of 2 runs already in" in capsys.readouterr().err
