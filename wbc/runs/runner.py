"""The closed loop of a whole run: step a :class:`~wbc.runs.session.Session` to its end.

:func:`run` returns a :class:`RunRecord` (the time series, the metrics, why it stopped); writing
the run directory is :func:`wbc.viz.artifacts.write_run`'s job, so the loop imports no figure and no
viewer.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from wbc.control.references import PoseReference
from wbc.core.interrupts import HeldSignals, Terminated
from wbc.core.stop import Stop, StopKind
from wbc.core.timeseries import TimeSeries
from wbc.model.robot import RobotModel
from wbc.runs import metrics as metrics_mod
from wbc.runs.scenario import Scenario
from wbc.runs.session import Session


@dataclass
class RunRecord:
    """A finished run.

    Attributes:
        scenario: the scenario it ran.
        solver: the solver's name.
        columns: the time series (column -> array, with units).
        stop: the safety stop that ended it early, or None.
        wall_s: wall time of the loop [s].
        tracking_axes: the position axes the stack tracks (for ``tracking_rms``).
        hard_limits_enforced: whether the solver can enforce inequalities (the hard limits).
        lateral_limit: the stack's lateral force limit [N], if any.
        robot: the plant's robot model (to draw the run).
        path: the path reference, if any (to draw the run).
        task_levels: task name -> (level number from 1, level name) of the tasks judged for a
            degraded run (:func:`wbc.runs.metrics.degraded`).
        hard_tasks: the names of the stack's hard tasks (the hard limits), for messages.
        metrics: the scored metrics (:mod:`wbc.runs.metrics`).
    """

    scenario: Scenario
    solver: str
    columns: TimeSeries
    stop: Stop | None
    wall_s: float
    tracking_axes: list[str]
    lateral_limit: float | None
    hard_limits_enforced: bool | None = None
    robot: RobotModel | None = field(default=None, repr=False)
    path: PoseReference | None = field(default=None, repr=False)
    task_levels: dict[str, tuple[int, str]] = field(default_factory=dict)
    hard_tasks: list[str] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)

    @property
    def stop_reason(self) -> str | None:
        """The safety stop as text, or None."""
        return None if self.stop is None else str(self.stop)


def run(
    scenario: Scenario,
    solver: str | None = None,
    progress: bool | None = None,
    on_step: Callable[[Session], None] | None = None,
) -> RunRecord:
    """Run a scenario to its end or to a safety stop.

    Args:
        scenario: the loaded scenario.
        solver: overrides the scenario's solver.
        progress: show a progress bar (default: when stderr is a terminal).
        on_step: called with the session after every control tick (a live viewer).

    Returns:
        The run's record, its metrics computed.
    """
    session = Session(scenario, solver)
    session.reset()
    bar = None
    if sys.stderr.isatty() if progress is None else progress:
        from tqdm import tqdm

        bar = tqdm(total=session.n_ticks, desc=scenario.name, unit="tick", file=sys.stderr)
    wall0 = time.perf_counter()
    try:
        for _ in range(session.n_ticks):
            if not session.step():
                break
            if on_step is not None:
                on_step(session)
            if bar is not None:
                bar.update(1)
    except KeyboardInterrupt as exc:  # what ran is a record like any other, with its reason
        t = session.tick_index * session.dt_control
        how = "SIGTERM" if isinstance(exc, Terminated) else "Ctrl-C"
        session.stop = Stop(StopKind.INTERRUPTED, t, f"interrupted ({how})")
    wall = time.perf_counter() - wall0
    if bar is not None:
        bar.close()
    # the loop is over: a Ctrl-C now would lose what ran; the caller writes it, then stops
    with HeldSignals("computing the run's metrics; the run is kept", act=False):
        return _record(scenario, session, wall)


def _record(scenario: Scenario, session: Session, wall: float) -> RunRecord:
    """The record of a finished loop, the packs' derived columns added, its metrics computed."""
    stack = session.stack
    levels = zip(stack.problem.levels, stack.level_tasks, strict=True)
    record = RunRecord(
        scenario=scenario,
        solver=session.solver_name,
        columns=session.recorder.columns(),
        stop=session.stop,
        wall_s=wall,
        tracking_axes=stack.tracked_position_axes(),
        lateral_limit=stack.lateral_force_limit(),
        hard_limits_enforced=session.solver.enforces_inequalities,
        robot=session.plant_robot,
        path=session.controller.path,
        task_levels={
            task.name: (k + 1, level.name)
            for k, (level, tasks) in enumerate(levels)
            for task in tasks
            if task.error_tolerance is not None
        },
        hard_tasks=[task.name for task in stack.hard_tasks],
    )
    metrics_mod.add_pack_columns(record)  # the packs' derived columns, after the loop
    record.metrics = metrics_mod.compute(record)
    return record
