"""The controller of one tick: snapshot -> updaters -> task rows -> solver -> command."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from wbc.formulation import Formulation
from wbc.robot import RobotModel
from wbc.solvers.base import Solver, SolveResult
from wbc.stack import Stack
from wbc.state import Snapshot


@dataclass
class TickTimings:
    """Cost of one tick [us]: snapshot, updaters + task rows, solve, and the whole tick."""

    snapshot_us: float
    tasks_us: float
    solve_us: float
    tick_us: float


@dataclass
class TickOutput:
    """What one tick produced."""

    snapshot: Snapshot
    result: SolveResult
    command: np.ndarray
    timings: TickTimings


class Controller:
    """Runs the stack every tick.

    Args:
        robot: the controller's robot model (may differ from the plant's: model error).
        stack: the task stack.
        solver: the prioritisation solver.
        updaters: adaptive laws run before the tasks.
        jacobian_error: optional elementwise relative error of ``J_n`` (Solanes 7.4).
    """

    def __init__(self, robot: RobotModel, stack: Stack, solver: Solver, updaters=(),
                 jacobian_error: np.ndarray | None = None):  # fmt: skip
        self.robot = robot
        self.stack = stack
        self.solver = solver
        self.updaters = list(updaters)
        self.formulation: Formulation = stack.formulation
        self.jacobian_error = jacobian_error
        self._last_x: np.ndarray | None = None

    def reset(self) -> None:
        """Reset tasks, updaters and solver warm starts."""
        self.stack.reset()
        for u in self.updaters:
            u.reset()
        self.solver.reset()
        self._last_x = None

    def tick(
        self, t: float, q: np.ndarray, v: np.ndarray, wrench_in_tool: np.ndarray
    ) -> TickOutput:
        """One control tick; the command is ``q''_c`` [rad/s^2] or ``tau`` [N m]."""
        t0 = time.perf_counter_ns()
        snap = self.robot.snapshot(q, v, t, wrench_in_tool, self.jacobian_error)
        t1 = time.perf_counter_ns()
        for u in self.updaters:
            u.update(snap, self._last_x)
        problem = self.stack.build(snap)
        t2 = time.perf_counter_ns()
        result = self.solver.solve(problem)
        t3 = time.perf_counter_ns()
        x = result.x
        if self.formulation.name == "acceleration":
            command = self.formulation.joint_acceleration(x)
        else:
            command = self.formulation.joint_torque(x)
        self._last_x = x
        timings = TickTimings((t1 - t0) * 1e-3, (t2 - t1) * 1e-3, (t3 - t2) * 1e-3,
                              (t3 - t0) * 1e-3)  # fmt: skip
        return TickOutput(snap, result, command, timings)

    def log(self) -> dict[str, float]:
        """Task and updater values of the last tick."""
        out: dict[str, float] = {}
        for t in self.stack.tasks:
            out.update(t.log())
        for u in self.updaters:
            out.update(u.log())
        return out
