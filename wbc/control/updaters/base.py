"""Updaters: laws that change task parameters between ticks (adaptive gains, schedules).

An updater owns its state, is reset with the scenario, runs after the snapshot and before the
tasks compute their rows (it reads the snapshot and the previous solution), and declares the
columns it writes. It says which task type it adapts (:attr:`Updater.task_type`): pointed at
another kind of task it is refused when the scenario is built, naming the file and the place.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from wbc.control.tasks.task import Task
from wbc.core.errors import ScenarioError, UnknownName, WbcError, placed
from wbc.core.registry import Registry
from wbc.core.spec import Spec, registered_entry
from wbc.core.timeseries import Column
from wbc.model.state import Snapshot

UPDATERS: Registry[type[Updater]] = Registry("updater", packs=True)


class UpdaterParams(Spec):
    """Parameters every updater accepts."""

    type: str = Field(description="registered updater name")
    task: str = Field(description="name of the task whose parameters it changes")


class Updater:
    """Base class.

    Args:
        params: validated parameters.
        task: the task it acts on (an instance of :attr:`task_type`).
        dt: control period [s].
    """

    Params: ClassVar[type[UpdaterParams]] = UpdaterParams
    task_type: ClassVar[type[Task]] = Task
    """The task class it adapts; the builder refuses any other."""
    adapts: ClassVar[str] = "parameters"
    """What it changes in that task, for messages ("switching gains")."""

    def __init__(self, params: UpdaterParams, task: Task, dt: float):
        self.params = params
        self.task = task
        self.dt = dt
        self.name = f"{params.type} on {task.name}"

    @classmethod
    def accepts(cls, task: Task) -> str | None:
        """Why ``task`` cannot be adapted by this updater, or None if it can."""
        if not isinstance(task, cls.task_type):
            return (
                f"task {task.name!r} ({task.params.type}) has no {cls.adapts}: it needs a "
                f"{cls.task_type.__name__} task"
            )
        return None

    def reset(self) -> None:
        """Back to the initial state."""

    def update(self, snap: Snapshot, last_solution: np.ndarray | None) -> None:
        """Change the task's parameters for this tick."""
        raise NotImplementedError

    def columns(self) -> list[Column]:
        """The time-series columns this updater writes."""
        return []

    def write_columns(self, row: np.ndarray) -> None:
        """Write this tick's values into ``row``, in the order of :meth:`columns`."""


def build_updaters(
    entries: list[dict], tasks: list[Task], dt: float, file: str, prefix: str
) -> list[Updater]:
    """Validate and construct declared updaters, each on the task it names.

    Args:
        entries: the declarations (a scenario's ``controller.updaters``).
        tasks: the tasks of the stack, looked up by name.
        dt: control period [s].
        file: where the declarations came from, for messages.
        prefix: the dotted path of ``entries`` there (``controller.updaters``).

    Raises:
        ScenarioError: an unknown updater or task, a task of another type, bad parameters.
    """
    by_name = {t.name: t for t in tasks}
    out = []
    for i, entry in enumerate(entries):
        path = f"{prefix}[{i}]"
        cls, params = registered_entry(UPDATERS, entry, file, path)
        if params.task not in by_name:
            raise ScenarioError(
                file, f"{path}.task", str(UnknownName("task", params.task, by_name))
            )
        task = by_name[params.task]
        why = cls.accepts(task)
        if why is not None:
            raise ScenarioError(file, f"{path}.task", f"{params.type}: {why}")
        try:
            out.append(cls(params, task, dt))
        except (WbcError, ValueError) as exc:
            raise placed(file, path, exc) from exc
    return out
