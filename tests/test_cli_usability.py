"""What a new user trips on (issue 21, items 13, 17 and 18): bundled files to copy and check,
the run's summary, ``--version``, ``wbc list``."""

import json
import re

import pytest

from wbc import __version__
from wbc.cli.copy_command import copy_bundled
from wbc.cli.main import main
from wbc.cli.schema import bundled_schema_path
from wbc.runs.scenario import available_scenarios
from wbc.viz.console import format_value, summary_lines


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"wbc {__version__}"


def test_list_scenarios_gives_one_line_each_with_its_description(capsys):
    assert main(["list", "scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "scenarios:"
    names = [line.split()[0] for line in lines[1:]]
    assert names == available_scenarios()
    line = next(x for x in lines if x.split()[0] == "free_space_circle")
    assert "Free-space circle tracking" in line


@pytest.mark.parametrize("name", ["free_space_circle", "solanes2018_asmc", "gierlak3dof"])
def test_a_copied_bundled_file_validates_and_names_a_schema_that_exists(
    name, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert main(["copy", name, "mine/"]) == 0
    copy = tmp_path / "mine" / f"{name}.yaml"
    first = copy.read_text().splitlines()[0]
    schema = re.fullmatch(r"# yaml-language-server: \$schema=(.+)", first).group(1)
    assert schema in {bundled_schema_path(k).as_posix() for k in ("scenario", "stack", "robot")}
    capsys.readouterr()
    assert main(["validate", str(copy)]) == 0, capsys.readouterr().err
    assert "valid" in capsys.readouterr().out


def test_copy_overwrites_nothing(tmp_path, capsys):
    dest = tmp_path / "scenario.yaml"
    dest.write_text("mine")
    assert main(["copy", "free_space_circle", str(dest)]) == 2
    assert "exists already" in capsys.readouterr().err
    assert dest.read_text() == "mine"
    (tmp_path / "gierlak3dof.urdf").write_text("my urdf")  # a robot's URDF beside it, too
    assert main(["copy", "gierlak3dof", str(tmp_path)]) == 2
    assert not (tmp_path / "gierlak3dof.yaml").exists()
    assert (tmp_path / "gierlak3dof.urdf").read_text() == "my urdf"


def test_copy_of_an_unknown_name_lists_the_bundled_ones(tmp_path, capsys):
    assert main(["copy", "free_space_circel", str(tmp_path / "x.yaml")]) == 2
    err = capsys.readouterr().err
    assert "free_space_circle" in err and len(err.strip().splitlines()) == 1


def test_a_robot_copy_takes_its_urdf_along(tmp_path):
    written = copy_bundled("gierlak3dof", tmp_path)
    assert sorted(p.name for p in written) == ["gierlak3dof.urdf", "gierlak3dof.yaml"]


def test_values_are_shown_rounded_with_their_units():
    assert format_value(0.010185071000023527, "s") == "0.01019 s"
    assert format_value(903.42191, "us") == "903.4 us"
    assert format_value(True) == "yes" and format_value(3, "ticks") == "3 ticks"


def test_the_run_summary_points_at_the_report_and_shows_force_and_reasons(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", "solanes2018_profile", "--out", str(out), "--set", "duration=1", "--quiet"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert f"report: {out / 'report.html'}" in printed
    assert "None" not in printed
    assert not re.search(r"\d\.\d{6,}", printed)  # no 16-digit floats
    metrics = json.loads((out / "metrics.json").read_text())
    lines = summary_lines(metrics, out)
    assert lines == printed.splitlines()[: len(lines)]
    for name in ("force_rms", "force_peak"):
        assert any(line.strip().startswith(f"{name}:") and " N" in line for line in lines)
    if metrics.get("tracking_rms") is None and metrics.get("tracking_rms_reason"):
        assert any(line.strip().startswith("tracking_rms: none (") for line in lines)


def test_a_bad_solver_flag_is_named_with_a_suggestion(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "free_space_circle", "--solver", "HQP", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --solver HQP: ") and "did you mean 'hqp'" in err
    assert not out.exists()
