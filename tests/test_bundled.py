"""The bundled robots, stacks and scenarios are found through the package, from any directory."""

import subprocess
import sys
from pathlib import Path

import pytest

from wbc.bundled import KINDS, bundled_dir, bundled_names
from wbc.control.stack import StackSpec
from wbc.core.spec import DeclarationNotFound, load_yaml, resolve_named_file, validate
from wbc.model.robot import available_robots, load_robot
from wbc.runs.scenario import available_scenarios, available_stacks, load_scenario

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("kind", KINDS)
def test_every_listed_name_resolves_to_its_bundled_file(kind):
    names = bundled_names(kind)
    assert names
    for name in names:
        path = resolve_named_file(name, kind)
        assert path == bundled_dir(kind) / f"{name}.yaml"
        assert path.is_file()


def test_the_lists_of_the_cli_are_the_bundled_names():
    assert available_robots() == bundled_names("robots")
    assert available_stacks() == bundled_names("tasks")
    assert available_scenarios() == bundled_names("scenarios")
    assert "free_space_circle" in available_scenarios()


def test_every_bundled_declaration_loads():
    for name in bundled_names("scenarios"):
        assert load_scenario(name).name
    for name in bundled_names("tasks"):
        path = resolve_named_file(name, "tasks")
        validate(StackSpec, load_yaml(path), path)
    for name in bundled_names("robots"):  # a URDF next to its YAML is found there
        assert load_robot(name).nv > 0


def test_bundled_dir_does_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    before = {kind: bundled_dir(kind) for kind in KINDS}
    assert all(path.is_absolute() for path in before.values())
    monkeypatch.chdir(tmp_path)
    assert {kind: bundled_dir(kind) for kind in KINDS} == before
    assert resolve_named_file("free_space_circle", "scenarios") == (
        before["scenarios"] / "free_space_circle.yaml"
    )
    # a path under a bundled folder's name is a path: from elsewhere it is not the bundled file
    with pytest.raises(DeclarationNotFound):
        resolve_named_file("scenarios/free_space_circle.yaml", "scenarios")
    # a fresh interpreter started elsewhere (no checkout on its path) finds the same folders
    code = "from wbc.bundled import KINDS, bundled_dir; print(*(bundled_dir(k) for k in KINDS))"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    ).stdout.split()
    assert [Path(p) for p in out] == [before[kind] for kind in KINDS]


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="unknown bundled kind"):
        bundled_dir("meshes")


def test_every_package_under_wbc_and_every_bundled_folder_is_shipped(tmp_path):
    tomllib = pytest.importorskip("tomllib")
    table = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["scikit-build"]
    bundled = (*KINDS, "schemas")
    # wheel destination -> repository folder: wbc as it is, the bundled folders into wbc.bundled
    assert table["wheel"]["packages"] == {
        "wbc": "wbc",
        **{f"wbc/bundled/{kind}": kind for kind in bundled},
    }
    # every package on disk is found by a fresh interpreter started elsewhere, with the files
    # of its folder in the repository
    folders = {
        ".".join(p.parent.relative_to(ROOT).parts): p.parent
        for p in (ROOT / "wbc").rglob("__init__.py")
    }
    folders |= {f"wbc.bundled.{kind}": ROOT / kind for kind in bundled}
    code = (
        "import importlib.util, pathlib, sys\n"
        "for name in sys.argv[1:]:\n"
        "    print(name, pathlib.Path(importlib.util.find_spec(name).origin).parent)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, *sorted(folders)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    found = dict(line.split(" ", 1) for line in out)
    assert set(found) == set(folders)

    def files(folder):
        # the compiled core is built by the install, not a file of the repository
        names = {p.name for p in Path(folder).iterdir() if p.is_file()}
        return sorted(n for n in names if not n.startswith("_core.") and not n.endswith(".pyc"))

    for name, folder in folders.items():
        assert files(found[name]) == files(folder), name
