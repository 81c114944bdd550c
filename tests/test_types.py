"""The package type-checks (mypy, pyproject.toml's [tool.mypy]); its public modules strictly."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PUBLIC_MODULES = (
    "wbc/__init__.py",
    "wbc/core/errors.py",
    "wbc/core/extras.py",
    "wbc/core/packs.py",
    "wbc/core/registry.py",
    "wbc/core/timing.py",
    "wbc/solvers/base.py",
    "wbc/control/assembly.py",
    "wbc/runs/assembly.py",
    "wbc/viz/artifacts.py",
    "wbc/viz/figure_registry.py",
)
"""What ``import wbc`` exports and what a pack or a script builds on."""


def test_the_public_modules_pass_mypy_strict(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(tmp_path), *PUBLIC_MODULES],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_whole_package_passes_mypy(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path), "wbc"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stdout + out.stderr
