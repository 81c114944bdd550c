"""Stack = ordered levels of tasks, plus hard constraints; building the problem of one tick.

Building is apart from solving: :meth:`Stack.build` fills a :class:`Problem` (fixed-size
arrays allocated once) that any solver reads, and that a test can inspect without a solver.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from wbc.control.formulation import Formulation
from wbc.control.tasks import TASKS, Task, TaskContext
from wbc.core.errors import ScenarioError, WbcError, placed
from wbc.core.safe_yaml import excerpt
from wbc.core.spec import Spec, registered_entry
from wbc.model.state import Snapshot
from wbc.solvers.problem import LevelRows, Problem

MAX_LEVELS = 50
"""Most priority levels of a stack (the default level weights are 1000^(L-1-i))."""
MAX_TASKS = 100
"""Most tasks of one level, and most hard constraints."""


class LevelSpec(Spec):
    """One priority level (index 0 = highest)."""

    name: str | None = None
    weight: float | None = Field(
        None, gt=0, description="weight of the level in the weighted solver (default 1000^(L-1-i))"
    )
    tasks: list[dict[str, Any]] = Field(min_length=1, max_length=MAX_TASKS)


class StackSpec(Spec):
    """A task stack (``tasks/*.yaml`` or inline in a scenario)."""

    name: str = "stack"
    formulation: str = Field("acceleration", description="acceleration | torque")
    hard: list[dict[str, Any]] = Field(
        default_factory=list, max_length=MAX_TASKS, description="hard constraints"
    )
    levels: list[LevelSpec] = Field(min_length=1, max_length=MAX_LEVELS)


def _allocate(name: str, tasks: list[Task], n: int, weight: float, extra_eq: int = 0) -> LevelRows:
    m_eq = extra_eq + sum(t.n_rows for t in tasks if t.kind == "equality")
    m_in = sum(t.n_rows for t in tasks if t.kind == "inequality")
    rows = LevelRows(
        name=name,
        A=np.zeros((m_eq, n)),
        b=np.zeros(m_eq),
        w_eq=np.ones(m_eq),
        C=np.zeros((m_in, n)),
        lower=np.full(m_in, -np.inf),
        upper=np.full(m_in, np.inf),
        w_in=np.ones(m_in),
        weight=weight,
    )
    i_eq, i_in = extra_eq, 0
    for t in tasks:
        k = t.n_rows
        if t.kind == "equality":
            sl = slice(i_eq, i_eq + k)
            t.bind(rows.A[sl], rows.b[sl])
            rows.w_eq[sl] = t.params.weight
            i_eq += k
        else:
            sl = slice(i_in, i_in + k)
            t.bind(rows.C[sl], None, rows.lower[sl], rows.upper[sl])
            rows.w_in[sl] = t.params.weight
            rows.in_labels.extend(f"{t.name}.{r}" for r in t.row_names)
            i_in += k
    return rows


class Stack:
    """Levels of tasks plus hard constraints, with preallocated rows.

    Args:
        formulation: the decision-vector layout.
        levels: (name, tasks, weight) per level, highest priority first.
        hard: tasks holding at every level.
    """

    def __init__(
        self,
        formulation: Formulation,
        levels: list[tuple[str, list[Task], float]],
        hard: list[Task],
        name: str = "stack",
    ):
        self.name = name
        self.formulation = formulation
        self.level_tasks = [tasks for _, tasks, _ in levels]
        self.hard_tasks = hard
        n = formulation.n
        self.problem = Problem(
            n=n,
            hard=_allocate("hard", hard, n, np.inf, extra_eq=formulation.n_dynamics_rows),
            levels=[_allocate(nm, tasks, n, w) for nm, tasks, w in levels],
        )

    @property
    def tasks(self) -> list[Task]:
        """All tasks, hard first, then level by level."""
        return self.hard_tasks + [t for tasks in self.level_tasks for t in tasks]

    def tracked_position_axes(self) -> list[str]:
        """The position axes (x y z) the first path-tracking task follows (none: [])."""
        for t in self.tasks:
            if t.tracked_position_axes:
                return list(t.tracked_position_axes)
        return []

    def lateral_force_limit(self) -> float | None:
        """The tightest lateral force limit [N] of the stack's tasks, if any."""
        limits = [t.lateral_force_limit for t in self.tasks if t.lateral_force_limit is not None]
        return min(limits) if limits else None

    def reset(self) -> None:
        """Reset every task's internal state."""
        for t in self.tasks:
            t.reset()

    def build(self, snap: Snapshot) -> Problem:
        """Fill the problem of this tick from the snapshot (tasks write their own rows)."""
        nd = self.formulation.n_dynamics_rows
        if nd:
            h = self.problem.hard
            self.formulation.dynamics_rows(snap, h.A[:nd], h.b[:nd])
        for t in self.tasks:
            t.compute(snap)
        return self.problem

    def describe(self) -> str:
        """Each task's level, weight and error with its unit."""
        lines = [f"stack {self.name!r} ({self.formulation.name} formulation)"]
        for t in self.hard_tasks:
            lines.append(f"  hard: {t.describe()}")
        for i, (rows, tasks) in enumerate(zip(self.problem.levels, self.level_tasks, strict=True)):
            lines.append(f"  level {i + 1} {rows.name!r} (weight {rows.weight:g}):")
            lines += [f"    {t.describe()}" for t in tasks]
        return "\n".join(lines)


def build_task(entry: Any, ctx: TaskContext, file: str, path: str) -> Task:
    """Validate one task entry of a stack and construct it; errors name file and path."""
    if not isinstance(entry, dict):
        raise ScenarioError(file, path, f"expected a mapping with a 'type', got {excerpt(entry)}")
    cls, params = registered_entry(TASKS, entry, file, path)
    try:
        return cls(params, ctx)
    except WbcError as exc:
        raise placed(file, path, exc) from exc
    except ValueError as exc:
        raise placed(file, path, exc) from exc


def build_stack(spec: StackSpec, ctx: TaskContext, file: str | Path, prefix: str = "") -> Stack:
    """Construct the tasks of a validated stack spec."""
    file = str(file)
    pre = f"{prefix}." if prefix else ""
    hard = [build_task(e, ctx, file, f"{pre}hard[{i}]") for i, e in enumerate(spec.hard)]
    L = len(spec.levels)
    levels = []
    for i, lv in enumerate(spec.levels):
        tasks = [
            build_task(e, ctx, file, f"{pre}levels[{i}].tasks[{j}]") for j, e in enumerate(lv.tasks)
        ]
        weight = lv.weight if lv.weight is not None else 1000.0 ** (L - 1 - i)
        levels.append((lv.name or f"level{i + 1}", tasks, weight))
    names = [t.name for t in hard] + [t.name for _, ts, _ in levels for t in ts]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ScenarioError(file, f"{pre}levels", f"task names repeated: {sorted(dup)}; set 'name'")
    return Stack(ctx.formulation, levels, hard, spec.name)
