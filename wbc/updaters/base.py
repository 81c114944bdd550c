"""Updaters: laws that change task parameters between ticks (adaptive gains, schedules).

An updater owns its state, is reset with the scenario, runs after the snapshot and before the
tasks compute their rows (it reads the snapshot and the previous solution), and logs what it
changed.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from wbc.registry import Registry
from wbc.spec import Spec
from wbc.state import Snapshot

UPDATERS: Registry[type[Updater]] = Registry("updater")


class UpdaterParams(Spec):
    """Parameters every updater accepts."""

    type: str = Field(description="registered updater name")
    task: str = Field(description="name of the task whose parameters it changes")


class Updater:
    """Base class.

    Args:
        params: validated parameters.
        task: the task it acts on.
        dt: control period [s].
    """

    Params: ClassVar[type[UpdaterParams]] = UpdaterParams

    def __init__(self, params: UpdaterParams, task: Any, dt: float):
        self.params = params
        self.task = task
        self.dt = dt

    def reset(self) -> None:
        """Back to the initial state."""

    def update(self, snap: Snapshot, last_solution: np.ndarray | None) -> None:
        """Change the task's parameters for this tick."""
        raise NotImplementedError

    def log(self) -> dict[str, float]:
        """Values to add to the time series."""
        return {}
