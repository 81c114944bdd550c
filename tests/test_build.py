"""The compiled core is built by the install: ``wbc._core`` is the module this installation
built, the build keeps its flags, and the command line starts without the core."""

import ast
import importlib.machinery
import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest

import wbc
from wbc import _core

ROOT = Path(__file__).resolve().parent.parent
CORE = Path(_core.__file__).resolve()


def _recorded_core_files() -> list[Path]:
    """The files ``wbc/_core.*`` in the RECORD of the installed distribution."""
    dist = importlib.metadata.distribution("wbc")
    return [
        Path(dist.locate_file(f)).resolve()
        for f in dist.files or []
        if f.parts[:1] == ("wbc",) and len(f.parts) == 2 and f.name.startswith("_core.")
    ]


def test_the_core_is_the_module_this_installation_built():
    assert CORE.name == "_core" + importlib.machinery.EXTENSION_SUFFIXES[0]
    # the one file the install wrote: a wheel puts it beside wbc/__init__.py, an editable
    # install in the environment's wbc/ (the Python files are served from the checkout)
    assert _recorded_core_files() == [CORE]
    assert CORE.parent.name == "wbc"
    # no other compiled core beside the Python files (a copy left by a build in the checkout)
    package = Path(wbc.__file__).resolve().parent
    assert [p for p in package.glob("_core.*") if p.resolve() != CORE] == []


def test_the_core_is_not_older_than_its_sources():
    package = Path(wbc.__file__).resolve().parent
    if package != ROOT / "wbc":  # an installed wheel: its sources are not here
        return
    sources = [ROOT / "CMakeLists.txt", *sorted((ROOT / "src").glob("*.[ch]pp"))]
    newer = [p.name for p in sources if p.stat().st_mtime > CORE.stat().st_mtime]
    assert newer == [], f"{newer} changed after wbc._core was built: run pip install -e . again"


def test_the_core_has_every_name_the_package_imports_from_it():
    # a failed rebuild leaves the previous module installed: a name it lacks would fail at the
    # first call of the run, not at the start
    wanted = {
        (path.relative_to(ROOT).as_posix(), alias.name)
        for path in (ROOT / "wbc").rglob("*.py")
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.ImportFrom) and node.module == "wbc._core"
        for alias in node.names
    }
    assert wanted, "no module imports wbc._core"
    assert sorted(w for w in wanted if not hasattr(_core, w[1])) == []


def test_wbc_help_imports_neither_the_core_nor_numba():
    # what the console script `wbc` runs
    entry = (
        "import sys; from wbc.cli.main import main; sys.argv = ['wbc', '--help']; sys.exit(main())"
    )
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", entry],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "usage" in out.stdout
    imported = {
        line.rsplit("|", 1)[-1].strip()
        for line in out.stderr.splitlines()
        if line.startswith("import time:")
    }
    assert "wbc.cli.main" in imported  # the report was read
    assert "wbc._core" not in imported
    assert not {m for m in imported if m == "numba" or m.startswith("numba.")}


def test_the_build_keeps_release_flags_and_needs_no_numba():
    tomllib = pytest.importorskip("tomllib")
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert config["build-system"]["build-backend"] == "scikit_build_core.build"
    assert config["tool"]["scikit-build"]["cmake"]["build-type"] == "Release"
    assert not [d for d in config["project"]["dependencies"] if d.startswith("numba")]
    cmake = (ROOT / "CMakeLists.txt").read_text()
    code = "\n".join(line.split("#", 1)[0] for line in cmake.splitlines())
    assert "NOMINSIZE" in code  # nanobind's default -Os made the compiled code 3.6-6.4x slower
    assert "-ffp-contract=off" in code  # no fused multiply-add: the bits of the reference
    assert "-march" not in code and "-ffast-math" not in code and "-Ofast" not in code
