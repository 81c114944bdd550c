"""``wbc --help``, every ``wbc CMD --help`` and a usage error import none of the heavy libraries.

The parsers are declared in :mod:`wbc.cli.main` without the modules that do the work; each command
imports its work when it runs (:class:`wbc.cli.main.DeferredCommand`). The cost of a start is
measured by ``wbc bench``; here only what is imported is asserted.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from wbc.cli.main import DeferredCommand, build_parser

HEAVY = (
    "pinocchio",
    "numpy",
    "pandas",
    "dask",
    "distributed",
    "matplotlib",
    "scipy",
    "pydantic",
    "casadi",
    "proxsuite",
    "qpsolvers",
    "meshcat",
    "pyarrow",
    "yaml",
    "wbc._core",
)
"""Libraries (and the compiled core) that a help or a usage error has no use for."""

PROBE = """
import json, sys
from wbc.cli.main import main
try:
    code = main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
heavy = sorted({{h for h in {heavy!r} for m in sys.modules if m == h or m.startswith(h + ".")}})
print(json.dumps({{"code": code, "heavy": heavy}}))
"""


def _commands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """Every command path of ``parser`` with its sub-parser, nested ones included."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield (*path, name), sub
                yield from _commands(sub, (*path, name))


COMMANDS = [" ".join(path) for path, _ in _commands(build_parser())]


def _probe(argv: list[str]) -> dict:
    """Run ``wbc ARGV`` in a fresh interpreter: its exit code and the heavy modules it loaded."""
    out = subprocess.run(
        [sys.executable, "-c", PROBE.format(heavy=HEAVY), *argv],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.splitlines()[-1])


def test_every_command_is_probed():
    assert {"run", "validate", "compare", "montecarlo", "robot init", "schema"} <= set(COMMANDS)


@pytest.mark.parametrize(
    "argv", [["--help"], ["--version"]] + [[*c.split(), "--help"] for c in COMMANDS]
)
def test_help_imports_nothing_heavy(argv):
    assert _probe(argv) == {"code": 0, "heavy": []}


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["--bogus"],
        ["nosuch"],
        ["run"],
        ["run", "static_press", "--port", "eighty"],
        ["bench", "--peer", "nobody"],
        ["montecarlo", "static_press", "--out", "x"],
        ["robot"],
    ],
)
def test_a_usage_error_imports_nothing_heavy(argv):
    assert _probe(argv) == {"code": 2, "heavy": []}


def test_every_deferred_command_names_a_function():
    commands = [(path, sub.get_default("func")) for path, sub in _commands(build_parser())]
    leaves = [(path, func) for path, func in commands if func is not None]
    assert {path for path, _ in leaves} >= {("compare",), ("robot", "init"), ("view",)}
    deferred = [(path, func) for path, func in leaves if isinstance(func, DeferredCommand)]
    assert len(deferred) >= 7
    for path, func in deferred:
        assert callable(func.resolve()), path
