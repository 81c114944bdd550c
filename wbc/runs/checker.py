"""The contract every registered entry keeps, checked the same way for each (like ``check_env``).

:func:`check_task`, :func:`check_updater`, :func:`check_reference`, :func:`check_formulation`
and :func:`check_tool_shape` build one registered entry with its defaults (on the robot and
formulation the task names, the panda by default) and verify what the rest of wbc relies on:

- a task writes exactly its declared rows (shapes), finite rows and ordered bounds, every column
  it declares (finite), and ``reset()`` brings it back: the same snapshots after a reset give
  bit-identical rows and columns;
- an updater, on a default task of the type it declares, changes nothing but that task, writes
  its declared columns, and is reproducible after ``reset()`` likewise;
- a reference returns values of its declared shapes whose rates agree with finite differences;
- a formulation maps a decision vector of its size to a command of one per joint;
- a tool shape has face weights that sum to one and finite points.

Each function raises :class:`ContractError` naming the entry and the broken rule.
"""

from __future__ import annotations

import numpy as np

from wbc.control.formulation import FORMULATIONS, build_formulation
from wbc.control.references import REFERENCES, PoseReference, Reference, ScalarReference
from wbc.control.stack import Stack
from wbc.control.tasks import TASKS, Task, TaskContext
from wbc.control.updaters import UPDATERS, Updater
from wbc.core.errors import WbcError
from wbc.core.timeseries import Recorder
from wbc.model.robot import RobotModel, load_robot
from wbc.model.state import Snapshot

N_TICKS = 40
"""Snapshots each check runs through."""

DT = 0.02
"""Control period of the checks [s]."""


class ContractError(WbcError):
    """A registered entry breaks its contract.

    Attributes:
        entry: ``task 'posture'``, ``updater 'switching_gain'``...
        rule: the broken rule.
    """

    def __init__(self, entry: str, rule: str):
        self.entry, self.rule = entry, rule
        super().__init__(f"{entry}: {rule}")


def default_references(robot: RobotModel) -> dict[str, Reference]:
    """A moving ``path`` (a circle from the home pose) and a ``force`` profile."""
    home = robot.tool_pose(robot.q_home)
    circle = REFERENCES.get("circle")
    force = REFERENCES.get("sigmoid_force")
    return {
        "path": circle.from_spec(circle.Spec.model_validate({"radius": 0.02, "period": 2.0}), home),
        "force": force.from_spec(
            force.Spec.model_validate({"rise_time": 0.1, "fall_time": 5.0}), home
        ),
    }


def snapshots(robot: RobotModel, n: int = N_TICKS) -> list[Snapshot]:
    """A deterministic sequence of states near home, with a wrench that changes sign.

    The lateral force crosses +-25 N and the normal force varies about -15 N, so that sliding-mode
    rows switch on and off and every branch of the force tasks runs.
    """
    q_mid = np.clip(robot.q_home, robot.q_min + 0.1, robot.q_max - 0.1)
    out = []
    for k in range(n):
        t = k * DT
        phase = np.arange(robot.nv)
        q = q_mid + 0.05 * np.sin(3.0 * t + phase)
        v = 0.15 * np.cos(3.0 * t + phase)
        w = np.array([25 * np.sin(5 * t), -25 * np.cos(4 * t), -15 + 3 * np.sin(7 * t),
                      0.2 * np.sin(6 * t), -0.2 * np.cos(6 * t), 0.0])  # fmt: skip
        out.append(robot.snapshot(q, v, t, w))
    return out


def _build_task(name: str, robot: RobotModel | None = None) -> tuple[Task, Stack]:
    cls = TASKS.get(name)
    robot = robot or load_robot(cls.check_robot)
    formulation = build_formulation(cls.check_formulation, robot.nv)
    ctx = TaskContext(robot, formulation, DT, default_references(robot))
    task = cls(cls.Params.model_validate({"type": name}), ctx)
    stack = Stack(formulation, [("check", [task], 1.0)], [])
    return task, stack


def _rows_of(stack: Stack) -> list[np.ndarray]:
    lv = stack.problem.levels[0]
    return [lv.A.copy(), lv.b.copy(), lv.C.copy(), lv.lower.copy(), lv.upper.copy()]


def _run(entry: str, stack: Stack, snaps: list[Snapshot], before=None) -> list[np.ndarray]:
    """Build the stack over ``snaps``; check rows and columns; every tick's rows and columns."""
    writers = [(f"task {t.name!r}", t) for t in stack.tasks]
    if before is not None:
        writers.append((entry, before))
    rec = Recorder(writers, len(snaps))
    trace = []
    last_x = None
    for k, snap in enumerate(snaps):
        if before is not None:
            before.update(snap, last_x)
        stack.build(snap)
        rows = _rows_of(stack)
        for m, what in zip(rows[:3], ("A", "b", "C"), strict=True):
            if not np.all(np.isfinite(m)):
                raise ContractError(entry, f"non-finite {what} at tick {k}")
        lo, up = rows[3], rows[4]
        if np.any(np.isnan(lo)) or np.any(np.isnan(up)) or np.any(lo > up):
            raise ContractError(entry, f"inequality bounds NaN or lower > upper at tick {k}")
        rec.write(k)
        trace += rows
        last_x = np.zeros(stack.formulation.n)
    data = rec.data[: rec.rows]
    if data.size and not np.all(np.isfinite(data)):
        bad = [c.name for i, c in enumerate(rec.declared) if not np.all(np.isfinite(data[:, i]))]
        raise ContractError(entry, f"declared columns not written (or non-finite): {bad}")
    trace.append(data.copy())
    return trace


def _same(entry: str, first: list[np.ndarray], again: list[np.ndarray]) -> None:
    for a, b in zip(first, again, strict=True):
        if not np.array_equal(a, b, equal_nan=True):
            raise ContractError(entry, "reset() does not restore it: a rerun gives other values")


def check_task(name: str) -> None:
    """Build task ``name`` with its defaults and verify its contract (module docstring)."""
    entry = f"task {name!r}"
    task, stack = _build_task(name)
    n = stack.formulation.n
    lv = stack.problem.levels[0]
    m_eq, m_in = (task.n_rows, 0) if task.kind == "equality" else (0, task.n_rows)
    if lv.A.shape != (m_eq, n) or lv.C.shape != (m_in, n) or task.n_rows != len(task.row_names):
        raise ContractError(entry, f"rows {lv.A.shape}, {lv.C.shape} but declares {task.n_rows}")
    snaps = snapshots(task.ctx.robot)
    stack.reset()
    first = _run(entry, stack, snaps)
    stack.reset()
    _same(entry, first, _run(entry, stack, snaps))


def check_updater(name: str) -> None:
    """Build updater ``name`` on a default task of its type and verify its contract."""
    entry = f"updater {name!r}"
    cls = UPDATERS.get(name)
    task_names = [t for t, tcls in TASKS.items() if issubclass(tcls, cls.task_type)]
    if not task_names:
        raise ContractError(entry, f"no registered task is a {cls.task_type.__name__}")
    task, stack = _build_task(task_names[0])
    if cls.accepts(task) is not None:
        raise ContractError(entry, f"refuses the default {task_names[0]}: {cls.accepts(task)}")
    updater: Updater = cls(cls.Params.model_validate({"type": name, "task": task.name}), task, DT)
    snaps = snapshots(task.ctx.robot)
    stack.reset()
    updater.reset()
    first = _run(entry, stack, snaps, updater)
    stack.reset()
    updater.reset()
    _same(entry, first, _run(entry, stack, snaps, updater))


def check_reference(name: str) -> None:
    """Build reference ``name`` from its default spec; shapes and rates (finite differences)."""
    entry = f"reference {name!r}"
    cls = REFERENCES.get(name)
    home = np.array([0.4, 0.0, 0.4, np.pi, 0.0, 0.0])
    ref = cls.from_spec(cls.Spec(), home)
    if not isinstance(ref, PoseReference | ScalarReference):
        raise ContractError(entry, "is neither a pose nor a scalar reference")
    h = 1e-5
    for t in np.linspace(0.0, 12.0, 25):
        p, pd, pdd = (np.atleast_1d(np.asarray(x, float)) for x in ref.evaluate(t))
        size = 6 if isinstance(ref, PoseReference) else 1
        if not (p.shape == pd.shape == pdd.shape == (size,)):
            raise ContractError(entry, f"values of shape {p.shape}, expected ({size},)")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(pd)) and np.all(np.isfinite(pdd))):
            raise ContractError(entry, f"non-finite values at t = {t:g} s")
        if t < h:
            continue
        after = [np.atleast_1d(np.asarray(x, float)) for x in ref.evaluate(t + h)]
        before = [np.atleast_1d(np.asarray(x, float)) for x in ref.evaluate(t - h)]
        for k, (value, rate) in enumerate(((0, pd), (1, pdd))):
            fd = (after[value] - before[value]) / (2 * h)
            scale = 1.0 + np.max(np.abs(rate))
            if np.max(np.abs(fd - rate)) > 1e-4 * scale:
                what = ("first", "second")[k]
                raise ContractError(entry, f"its {what} derivative disagrees with finite "
                                           f"differences at t = {t:g} s")  # fmt: skip


def check_formulation(name: str, robot: RobotModel | None = None) -> None:
    """Formulation ``name`` on the panda: sizes, command, and its dynamics rows."""
    entry = f"formulation {name!r}"
    robot = robot or load_robot("panda")
    f = build_formulation(name, robot.nv)
    x = np.arange(f.n, dtype=float)
    if f.command(x).shape != (robot.nv,):
        raise ContractError(entry, "the command is not one value per joint")
    nd = f.n_dynamics_rows
    A, b = np.zeros((nd, f.n)), np.zeros(nd)
    f.dynamics_rows(snapshots(robot, 1)[0], A, b)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
        raise ContractError(entry, "non-finite dynamics rows")


def check_tool_shape(kind: str) -> None:
    """Tool shape ``kind`` with the smallest sizes it needs: weights and points."""
    from wbc.model.tool_shape import ToolGeometry, ToolShapeSpec

    entry = f"tool shape {kind!r}"
    sizes = {"radius": 0.005, "size_x": 0.04, "size_y": 0.03}
    spec = None
    for keys in (("radius",), ("size_x", "size_y")):  # the shapes' size fields, tried in turn
        try:
            spec = ToolShapeSpec.model_validate({"kind": kind, **{k: sizes[k] for k in keys}})
            break
        except ValueError:
            continue
    if spec is None:
        raise ContractError(entry, "no spec with a radius or face sizes validates")
    g = ToolGeometry(spec)
    if abs(float(np.sum(g.face_weights)) - 1.0) > 1e-12:
        raise ContractError(entry, "face weights do not sum to 1")
    if not (
        np.all(np.isfinite(g.face_points_in_tool)) and np.all(np.isfinite(g.side_points_in_tool))
    ):
        raise ContractError(entry, "non-finite contact points")


REGISTRIES = {
    "task": (TASKS, check_task),
    "updater": (UPDATERS, check_updater),
    "reference": (REFERENCES, check_reference),
    "formulation": (FORMULATIONS, check_formulation),
}
"""Kind -> (registry, checker) of every registry whose entries the checker covers."""
