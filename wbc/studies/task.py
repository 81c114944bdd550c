"""One run of a study as data: the resolved scenario text, its key, where its outputs go.

The client loads every scenario (:func:`wbc.runs.scenario.load_scenario`, overrides applied, the
stack inlined) and sends its text, never a live object: a worker needs nothing but ``wbc``
installed. A robot given as a path is made absolute so that the text loads anywhere the file
is (the bundled robots stay names). The key is the SHA-256 of that text: the same resolved
scenario is the same run (runs are deterministic), which is how a study resumes.
"""

from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from wbc.bundled import bundled_dir
from wbc.core.spec import resolve_named_file
from wbc.runs.scenario import Scenario


@dataclass(frozen=True)
class RunTask:
    """One run of a study.

    Attributes:
        run_id: its name in the dataset and its run directory (unique in the study).
        scenario_text: the resolved scenario (YAML); empty when ``client_error`` is set.
        key: SHA-256 (hex) of the resolved scenario, or of the failed declaration.
        values: the varied or sampled values, by dotted path (columns of the dataset).
        run_dir: directory the worker writes the run into (absolute), or None for none.
        artifacts: also write figures and ``replay.html`` into the run directory.
        return_columns: send the time series back to the client (overlays of a comparison).
        client_error: the run could not even be declared (an invalid sampled value): the
            error, and the run is recorded without being sent to a worker.
    """

    run_id: str
    scenario_text: str
    key: str
    values: dict[str, Any] = field(default_factory=dict)
    run_dir: str | None = None
    artifacts: bool = False
    return_columns: bool = False
    client_error: str | None = None


def resolved_text(scenario: Scenario) -> str:
    """The resolved scenario as YAML, loadable from any folder.

    Like :meth:`wbc.runs.scenario.Scenario.to_yaml`, with a robot path replaced by the absolute path
    of the file (a bundled robot file by its name).
    """
    raw = copy.deepcopy(scenario.raw)
    robot = raw.get("robot")
    if isinstance(robot, str) and (robot.endswith((".yaml", ".yml")) or "/" in robot):
        path = resolve_named_file(robot, "robots", Path(scenario.file).parent)
        bundled = bundled_dir("robots").resolve()
        raw["robot"] = path.stem if path.parent == bundled else str(path)
    return yaml.safe_dump(raw, sort_keys=False)


def text_key(text: str) -> str:
    """The key of a run: SHA-256 (hex) of its resolved scenario text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def make_task(
    run_id: str,
    scenario: Scenario,
    values: dict[str, Any] | None = None,
    run_dir: Path | None = None,
    artifacts: bool = False,
    return_columns: bool = False,
) -> RunTask:
    """The task of a loaded scenario (see :class:`RunTask`)."""
    text = resolved_text(scenario)
    return RunTask(
        run_id=run_id,
        scenario_text=text,
        key=text_key(text),
        values=dict(values or {}),
        run_dir=None if run_dir is None else str(Path(run_dir).resolve()),
        artifacts=artifacts,
        return_columns=return_columns,
    )


def failed_task(
    run_id: str, scenario: str, overrides: list[str], error: str, values: dict[str, Any]
) -> RunTask:
    """The task of a run whose declaration is invalid: it is recorded, never run.

    Args:
        run_id: its name.
        scenario: the scenario name or path.
        overrides: the assignments that made it invalid.
        error: the message of the error.
        values: its sampled values.
    """
    key = text_key("invalid\n" + str(scenario) + "\n" + "\n".join(overrides))
    return RunTask(
        run_id=run_id, scenario_text="", key=key, values=dict(values), client_error=error
    )
