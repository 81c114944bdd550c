"""The controller of one tick: snapshot -> updaters -> task rows -> solver -> command.

:meth:`Controller.tick` takes an :class:`~wbc.sim.simulator.Observation` (or anything with its
``t``, ``q``, ``v``, ``wrench_in_tool``: a real robot's measurements) and returns a
:class:`TickOutput`: the command, the solver's result, the tick's timings, and a typed
:class:`~wbc.core.stop.Stop` when no safe command exists (a non-finite measurement, a controller
error, a solver failure).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from wbc._core import unit_rows_rank
from wbc.control.assembly import ControllerParts, build_controller
from wbc.control.formulation import Formulation
from wbc.control.references import PoseReference, Reference
from wbc.control.stack import Stack
from wbc.control.updaters.base import Updater
from wbc.core.errors import WbcError, placed
from wbc.core.stop import Stop, StopKind
from wbc.core.timeseries import Column
from wbc.model.robot import RobotModel
from wbc.model.rpy import RpySingularity, check_rates_amplification
from wbc.model.state import Snapshot
from wbc.solvers.base import Solver, SolveResult

POSE_AXES = ("x", "y", "z", "roll", "pitch", "yaw")

HEAD_COLUMNS = (
    Column("t", "s", "time of the control tick"),
    *(
        Column(f"tool_{k}", "m" if k in "xyz" else "rad", "tool pose in world (Solanes eq. 4)")
        for k in POSE_AXES
    ),
    *(
        Column(f"ref_{k}", "m" if k in "xyz" else "rad", "path reference (else the tool pose)")
        for k in POSE_AXES
    ),
    Column("force_n_ref", "N", "desired normal force (0 without a force task)"),
)
"""The controller's first columns (joints, commands and residuals follow, per arm and stack)."""

TAIL_COLUMNS = (
    Column("hard_violation", "-", "norm of the violation of the hard rows"),
    *(
        Column(f"{part}_us", "us", f"controller time of the tick: {part}")
        for part in ("snapshot", "tasks", "solve", "tick")
    ),
    Column("solver_ok", "-", "1 if the solver succeeded"),
    Column("solver_relaxed", "-", "1 if the solver relaxed rows that could not all hold"),
)
"""The controller's last columns."""

TASK_COMMAND_PREFIX = "taskcmd_"
"""Prefix of the columns ``taskcmd_<task>.<row>``: each task's own rows of the command,
``A x`` with ``A`` the rows the task wrote this tick (``J q''`` for a tracking task, ``K J_n q''``
for a sliding-mode force row, 0 for an inactive inequality row); read by
:func:`wbc.runs.metrics.task_chattering`."""


RANK_TOLERANCE = 1e-4
"""Smallest singular value [-] of level 1's rows, each scaled to unit norm, below which level 1
has lost rank (Solanes 4.6.2): a unit combination of its rows then has a norm below this, so
holding every row needs joint accelerations about ``1 / RANK_TOLERANCE`` times those of a well
conditioned level (the rows are scaled first so that the gains in them do not count)."""


def level_rank(A: np.ndarray, tolerance: float = RANK_TOLERANCE) -> tuple[int, int, float]:
    """Rank of a level's rows, the rows it has, and the smallest singular value.

    Zero rows are left out: they are the inactive rows of the sliding-mode inequalities (an
    inequality row exists only while it is active, Solanes eq. 14). The others are scaled to
    unit norm; the rank is the number of singular values above ``tolerance``.

    Args:
        A: the level's equality rows (m, n).
        tolerance: see :data:`RANK_TOLERANCE` [-].

    Returns:
        ``(rank, rows, smallest singular value)``; a level with more rows than unknowns has a
        smallest singular value of 0.
    """
    rank, rows, s_min = unit_rows_rank(np.ascontiguousarray(A, dtype=float), tolerance)
    return rank, rows, s_min  # compiled (src/problem_rows.cpp): Jacobi sweeps, no LAPACK


class Measurement(Protocol):
    """What a tick reads: time [s], joints [rad, rad/s], wrench on the tool, tool frame."""

    @property
    def t(self) -> float:
        """Time of the measurement [s]."""

    @property
    def q(self) -> np.ndarray:
        """Joint positions (nq,) [rad]."""

    @property
    def v(self) -> np.ndarray:
        """Joint velocities (nv,) [rad/s]."""

    @property
    def wrench_in_tool(self) -> np.ndarray:
        """The wrench exerted on the tool, tool frame [N, N m]."""


@dataclass
class TickTimings:
    """Cost of one tick [us]: snapshot, updaters + task rows, solve, and the whole tick."""

    snapshot_us: float
    tasks_us: float
    solve_us: float
    tick_us: float


@dataclass
class TickOutput:
    """What one tick produced.

    Attributes:
        snapshot: the snapshot the tasks read (None if the measurement was refused).
        result: the solver's result (None if no solve ran).
        command: joint accelerations [rad/s^2] or torques [N m] (None after a stop).
        timings: the tick's cost.
        stop: why no command can be sent, or None.
    """

    snapshot: Snapshot | None
    result: SolveResult | None
    command: np.ndarray | None
    timings: TickTimings | None
    stop: Stop | None = None


class Controller:
    """Runs the stack every tick.

    Args:
        robot: the controller's robot model (may differ from the plant's: model error).
        stack: the task stack.
        solver: the prioritisation solver.
        updaters: adaptive laws run before the tasks.
        jacobian_error: optional elementwise relative error of ``J_n`` (Solanes 7.4).
        path: the pose reference logged beside the tool pose (``ref_*`` columns), if any.
        rank_tolerance: level 1 with a smallest singular value (rows at unit norm) below this
            stops the run (:data:`RANK_TOLERANCE`, Solanes 4.6.2); None never checks.
    """

    def __init__(
        self,
        robot: RobotModel,
        stack: Stack,
        solver: Solver,
        updaters: list[Updater] | tuple[Updater, ...] = (),
        jacobian_error: np.ndarray | None = None,
        path: PoseReference | None = None,
        rank_tolerance: float | None = RANK_TOLERANCE,
    ):
        self.robot = robot
        self.stack = stack
        self.solver = solver
        self.updaters = list(updaters)
        self.formulation: Formulation = stack.formulation
        self.jacobian_error = jacobian_error
        self.path = path
        self.references: dict[str, Reference] = {} if path is None else {"path": path}
        """The references by name (the controller's assembly sets every declared one)."""
        self.last: TickOutput | None = None
        self._last_x: np.ndarray | None = None
        self._n_levels = len(stack.problem.levels)
        self._judged = [task for task in stack.tasks if task.error_tolerance is not None]
        self._level_tasks = [task for tasks in stack.level_tasks for task in tasks]
        self._checks_angle_rates = any(task.uses_angle_rates for task in stack.tasks)
        self.rank_tolerance = rank_tolerance

    @classmethod
    def from_files(
        cls,
        robot: str | Path | RobotModel,
        stack: str | Path | dict[str, Any],
        solver: str = "hqp",
        *,
        rate_hz: float = 50.0,
        references: dict[str, Any] | None = None,
        updaters: list[dict[str, Any]] | tuple = (),
        solver_options: dict[str, dict[str, Any]] | None = None,
        anchor_q: np.ndarray | None = None,
    ) -> Controller:
        """A controller from a robot file and a stack file, without a scenario or a simulator.

        What a real robot's control loop builds once, before calling :meth:`tick` every
        ``1/rate_hz`` seconds with the measured joints and wrench. The arguments take the
        declarations of a scenario's ``controller`` and ``references`` sections; every error
        names its place (``rate_hz``, ``references.path.radius``, ``updaters[0].task``, or the
        robot or stack file and the path inside it).

        Args:
            robot: a bundled robot name, a robot YAML path, or a built :class:`RobotModel`.
            stack: a bundled stack name, a stack YAML path, or a stack mapping.
            solver: ``nullspace``, ``hqp`` or ``weighted``.
            rate_hz: the rate :meth:`tick` is called at [Hz]: the tasks' rate estimates and
                the updaters' steps use the period ``1 / rate_hz``.
            references: name -> declaration, as a scenario's ``references`` (e.g.
                ``{"path": {"type": "circle", "radius": 0.05, "period": 4.0}}``); poses are
                relative to the tool pose at ``anchor_q``.
            updaters: declarations, as a scenario's ``controller.updaters``.
            solver_options: one mapping of options per solver name.
            anchor_q: configuration [rad] the references start from (default: the robot's
                home); pass the measured ``q`` to start a path where the arm stands.

        Raises:
            ScenarioError: an invalid argument or declaration, naming its place.
        """
        from wbc.control.assembly import ControllerFilesSpec, load_stack_mapping
        from wbc.control.stack import StackSpec
        from wbc.core.errors import ScenarioError, UnknownName
        from wbc.core.spec import validate
        from wbc.model.robot import load_robot

        where = "Controller.from_files"
        ref = stack if isinstance(stack, dict) else str(stack)
        declared = {"rate_hz": rate_hz, "solver": solver, "stack": ref,
                    "solver_options": solver_options or {}, "updaters": list(updaters),
                    "references": references or {}}  # fmt: skip
        spec = validate(ControllerFilesSpec, declared, where)
        try:
            model = robot if isinstance(robot, RobotModel) else load_robot(str(robot))
        except UnknownName as exc:
            raise placed(where, "robot", exc) from exc
        try:
            mapping, stack_file = load_stack_mapping(ref, Path.cwd())
        except ScenarioError as exc:
            raise placed(where, "stack", exc) from exc
        inline = not stack_file
        stack_file = stack_file or where
        stack_place = "stack" if inline else ""
        stack_spec = validate(StackSpec, mapping, stack_file, stack_place)
        q_anchor = None if anchor_q is None else np.asarray(anchor_q, float)
        if q_anchor is not None and (
            q_anchor.shape != (model.nq,) or not np.all(np.isfinite(q_anchor))
        ):
            raise ScenarioError(where, "anchor_q", f"expected {model.nq} finite values [rad]")
        parts = build_controller(
            model,
            spec,
            spec.references,
            stack_spec,
            file=where,
            stack_file=stack_file,
            stack_place=stack_place,
            controller_place="",
            anchor_q=q_anchor,
        )
        return cls.from_parts(parts)

    @classmethod
    def from_parts(cls, parts: ControllerParts) -> Controller:
        """A controller, reset, from what :func:`wbc.control.assembly.build_controller` built."""
        ctrl = cls(*parts[:6])
        ctrl.references = dict(parts.references)
        ctrl.reset()
        return ctrl

    def reset(self) -> None:
        """Reset tasks, updaters and solver warm starts."""
        self.stack.reset()
        for u in self.updaters:
            u.reset()
        self.solver.reset()
        self._last_x = None
        self.last = None

    def tick(self, obs: Measurement) -> TickOutput:
        """One control tick from a measurement; the command is ``q''_c`` or ``tau``."""
        t, q, v, wrench = obs.t, obs.q, obs.v, obs.wrench_in_tool
        if not (np.isfinite(q).all() and np.isfinite(v).all() and np.isfinite(wrench).all()):
            # checked before any model or solver sees them (no NaN reaches an SVD)
            named = (("q", q), ("v", v), ("wrench", wrench))
            bad = [k for k, x in named if not np.isfinite(x).all()]
            detail = f"NaN or inf in the measurements ({', '.join(bad)})"
            return self._stopped(StopKind.MEASUREMENT, t, detail)
        t0 = time.perf_counter_ns()
        try:
            snap = self.robot.snapshot(q, v, t, wrench, self.jacobian_error)
            if self._checks_angle_rates:  # a task's rows use E^-1 of eq. (4): within its bound
                check_rates_amplification(snap.pose_tool[4])
            t1 = time.perf_counter_ns()
            for u in self.updaters:
                u.update(snap, self._last_x)
            problem = self.stack.build(snap)
            stop = self._rank_loss(problem, t)
            if stop is not None:
                return TickOutput(None, None, None, None, stop)
            t2 = time.perf_counter_ns()
            result = self.solver.solve(problem)
        except RpySingularity as exc:
            return self._stopped(StopKind.SINGULAR, t, f"controller: {exc}")
        except (WbcError, ValueError, np.linalg.LinAlgError) as exc:
            return self._stopped(StopKind.CONTROLLER, t, f"controller error: {exc}")
        t3 = time.perf_counter_ns()
        timings = TickTimings((t1 - t0) * 1e-3, (t2 - t1) * 1e-3, (t3 - t2) * 1e-3,
                              (t3 - t0) * 1e-3)  # fmt: skip
        if not result.ok:  # the failing tick is kept (recorded with solver_ok = 0), no command
            stop = Stop(StopKind.SOLVER, t, f"solver {self.solver.name}: {result.message}")
            self.last = TickOutput(snap, result, None, timings, stop)
            return self.last
        x = result.x
        self._last_x = x
        self.last = TickOutput(snap, result, self.formulation.command(x), timings)
        return self.last

    def _rank_loss(self, problem, t: float) -> Stop | None:
        """The abort of Solanes 4.6.2 when level 1's rows are no longer independent, or None.

        Counted are level 1's equality rows that are not zero: its equalities and the active
        rows of its sliding-mode inequalities. (The rows of a QP-native inequality are not
        counted: which of them are active is known only after the solve.)
        """
        if self.rank_tolerance is None or not problem.levels:
            return None
        level = problem.levels[0]  # the same check as level_rank, on the rows where they are
        rank, rows, s_min = problem.core().level_rank(0, self.rank_tolerance)
        if rank == rows:
            return None
        detail = (
            f"level 1 ({level.name}) lost rank: {rank} independent rows of the {rows} equality "
            f"and active inequality rows (smallest singular value of the unit rows {s_min:.2e} "
            f"< {self.rank_tolerance:g}); its constraints cannot all be held, the operation is "
            "aborted (Solanes 4.6.2)"
        )
        return Stop(StopKind.RANK_LOSS, t, detail, s_min, self.rank_tolerance)

    def _stopped(self, kind: StopKind, t: float, detail: str) -> TickOutput:
        return TickOutput(None, None, None, None, Stop(kind, t, detail))

    def desired_normal_force(self) -> float:
        """The normal force [N] the first task with a force reference asks for (0 if none)."""
        for task in self.stack.tasks:
            f = task.desired_normal_force
            if f is not None:
                return f
        return 0.0

    # -- the columns it writes -----------------------------------------------------------------
    def columns(self) -> list[Column]:
        """Time, tool pose and reference, joints, command, residuals, timings."""
        nv, n_levels = self.robot.nv, self._n_levels
        cols = list(HEAD_COLUMNS)
        cols += [Column(f"q{i + 1}", "rad", "measured joint position") for i in range(nv)]
        cols += [Column(f"qd{i + 1}", "rad/s", "measured joint velocity") for i in range(nv)]
        unit = self.formulation.command_unit
        what = f"command ({self.formulation.name} formulation)"
        cols += [Column(f"cmd{i + 1}", unit, what) for i in range(nv)]
        for k in range(n_levels):
            cols.append(Column(f"res_eq_{k + 1}", "task unit", "norm of the equality residual"))
            cols.append(Column(f"res_in_{k + 1}", "task unit", "norm of the inequality violation"))
        cols += [
            Column(f"error_ratio_{task.name}", "-", "largest |task error| / its tolerance")
            for task in self._judged
        ]
        cols += [
            Column(
                f"{TASK_COMMAND_PREFIX}{task.name}.{r}",
                f"(row of A) {unit}",
                f"row {r} of the task's own rows of the command, A x (A: its rows this tick)",
            )
            for task in self._level_tasks
            for r in task.row_names
        ]
        return cols + list(TAIL_COLUMNS)

    def write_columns(self, row: np.ndarray) -> None:
        """The last tick's values, in the order of :meth:`columns`."""
        out = self.last
        if out is None or out.snapshot is None or out.result is None or out.timings is None:
            raise RuntimeError("write_columns needs a tick that solved (snapshot, result, timings)")
        snap, res, tim = out.snapshot, out.result, out.timings
        nv, n_levels = self.robot.nv, self._n_levels
        row[0] = snap.t
        row[1:7] = snap.pose_tool
        row[7:13] = self.path.evaluate(snap.t)[0] if self.path is not None else snap.pose_tool
        row[13] = self.desired_normal_force()
        i = 14
        row[i : i + nv] = snap.q
        row[i + nv : i + 2 * nv] = snap.v
        row[i + 2 * nv : i + 3 * nv] = np.nan if out.command is None else out.command
        i += 3 * nv
        row[i : i + 2 * n_levels : 2] = res.residual_eq
        row[i + 1 : i + 2 * n_levels : 2] = res.residual_in
        i += 2 * n_levels
        for task in self._judged:
            row[i] = np.max(np.abs(task.error) / task.error_tolerance, initial=0.0)
            i += 1
        for task in self._level_tasks:
            k = task.n_rows
            row[i : i + k] = task.A @ res.x if res.x is not None else np.nan
            i += k
        row[i] = res.hard_violation
        row[i + 1 : i + 5] = (tim.snapshot_us, tim.tasks_us, tim.solve_us, tim.tick_us)
        row[i + 5] = float(res.ok)
        row[i + 6] = float(res.relaxed)
