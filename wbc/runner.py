"""The closed loop: plant <-> controller at independent rates, with logging.

:class:`Session` builds everything a scenario declares and advances it one control tick at a
time (so a notebook or a live viewer can step it and change gains between steps);
:func:`run` runs a whole scenario and writes the run directory.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbc import metrics as metrics_mod
from wbc.controller import Controller, TickOutput
from wbc.errors import SafetyStop, ScenarioError, UnknownName, WbcError
from wbc.formulation import Formulation
from wbc.references import PoseReference, build_reference
from wbc.robot import RobotModel, load_robot
from wbc.scenario import Scenario
from wbc.sim.contact import ContactModel
from wbc.sim.plant import Plant
from wbc.sim.sensor import ForceTorqueSensor, wrench_transform
from wbc.sim.tool_shape import ToolShapeSpec
from wbc.solvers import SOLVERS
from wbc.spec import validation_error
from wbc.stack import build_stack
from wbc.tasks import TaskContext
from wbc.timeseries import TimeSeriesLog
from wbc.updaters import UPDATERS


@dataclass
class RunResult:
    """Outcome of a run: the time series (column -> array), metrics, and why it stopped."""

    columns: dict[str, np.ndarray]
    metrics: dict[str, Any]
    stop_reason: str | None = None
    out_dir: Path | None = None
    extras: dict[str, Any] = field(default_factory=dict)


def build_solver(scenario: Scenario, name: str | None = None):
    """The solver named in the scenario (or ``name``), with its options validated."""
    ctrl = scenario.spec.controller
    name = name or ctrl.solver
    try:
        cls = SOLVERS.get(name)
    except UnknownName as exc:
        raise ScenarioError(scenario.file, "controller.solver", str(exc)) from None
    opts = {k: v for k, v in ctrl.solver_options.items() if k in cls.Options.model_fields}
    try:
        options = cls.Options.model_validate(opts)
        return cls(options)
    except WbcError as exc:
        raise ScenarioError(scenario.file, "controller.solver_options", str(exc)) from None
    except ValueError as exc:  # pydantic
        raise validation_error(exc, scenario.file, "controller.solver_options") from None


class Session:
    """A scenario built and ready to step.

    Args:
        scenario: the loaded scenario.
        solver: overrides the scenario's solver name.
    """

    def __init__(self, scenario: Scenario, solver: str | None = None):
        self.scenario = scenario
        spec = scenario.spec
        try:
            self.robot: RobotModel = load_robot(spec.robot, Path(scenario.file).parent)
        except UnknownName as exc:
            raise ScenarioError(scenario.file, "robot", str(exc)) from None
        self.plant_robot = self.robot
        err = spec.plant.model_error
        if err.inertia_scale != 1.0:
            self.robot = self.plant_robot.with_inertia_scale(err.inertia_scale)
        jacobian_error = None
        if err.jacobian_error > 0.0:
            signs = np.random.default_rng(err.jacobian_sign_seed).choice(
                [-1.0, 1.0], (6, self.robot.nv)
            )
            jacobian_error = err.jacobian_error * signs
        self.dt_control = 1.0 / spec.controller.rate_hz
        self.steps_per_tick = round(self.dt_control / spec.plant.dt)
        formulation = Formulation(scenario.stack.formulation, self.robot.nv)
        q0 = self.robot.q_home if spec.initial.q is None else np.array(spec.initial.q, float)
        if q0.shape != (self.robot.nq,):
            raise ScenarioError(scenario.file, "initial.q", f"expected {self.robot.nq} values")
        self.q0 = q0
        home_pose = self.robot.tool_pose(q0)
        self.references: dict[str, Any] = {
            name: build_reference(r, home_pose) for name, r in spec.references.items()
        }
        ctx = TaskContext(self.robot, formulation, self.dt_control, self.references)
        prefix = "controller.stack" if scenario.stack_file == scenario.file else ""
        self.stack = build_stack(scenario.stack, ctx, scenario.stack_file, prefix)
        self.solver = build_solver(scenario, solver)
        self.solver_name = solver or spec.controller.solver
        updaters = self._build_updaters()
        self.controller = Controller(self.robot, self.stack, self.solver, updaters, jacobian_error)
        self.contact = self._build_contact()
        self.plant = Plant(
            self.plant_robot,
            dt=spec.plant.dt,
            actuation=formulation.name,
            contact=self.contact,
            friction=spec.plant.friction,
            disturbance=self._build_disturbance(),
        )
        try:
            rate = spec.controller.rate_hz
            self.sensor = ForceTorqueSensor(spec.plant.sensor, spec.plant.dt, rate)
        except ValueError as exc:
            raise ScenarioError(scenario.file, "plant.sensor", str(exc)) from None
        self._tool_to_sensor = self.plant_robot.tool_in_sensor()
        self.log = TimeSeriesLog()
        self.t = 0.0
        self.tick_index = 0
        self.last: TickOutput | None = None
        self.stop_reason: str | None = None

    def _build_contact(self) -> ContactModel | None:
        plant = self.scenario.spec.plant
        if plant.surface is None:
            return None
        try:
            shape = ToolShapeSpec.model_validate(self.plant_robot.spec.tool.shape)
        except ValueError as exc:
            raise validation_error(exc, str(self.plant_robot.source), "tool.shape") from None
        try:
            return ContactModel(plant.surface, shape, plant.obstacles)
        except ValueError as exc:
            raise ScenarioError(self.scenario.file, "plant.surface", str(exc)) from None

    def _build_disturbance(self):
        d = self.scenario.spec.plant.disturbance
        amp = np.broadcast_to(np.asarray(d.amplitude, float), (self.plant_robot.nv,)).copy()
        if not np.any(amp):
            return None
        phase = np.random.default_rng(self.scenario.spec.seed).uniform(0, 2 * np.pi, amp.size)
        omega = 2 * np.pi * d.frequency
        return lambda t: amp * np.sin(omega * t + phase)

    def _build_updaters(self):
        tasks = {t.name: t for t in self.stack.tasks}
        out = []
        for i, entry in enumerate(self.scenario.spec.controller.updaters):
            path = f"controller.updaters[{i}]"
            try:
                cls = UPDATERS.get(str(entry.get("type")))
            except UnknownName as exc:
                raise ScenarioError(self.scenario.file, f"{path}.type", str(exc)) from None
            try:
                params = cls.Params.model_validate(entry)
            except ValueError as exc:
                raise validation_error(exc, self.scenario.file, path) from None
            if params.task not in tasks:
                raise ScenarioError(
                    self.scenario.file, f"{path}.task", str(UnknownName("task", params.task, tasks))
                )
            try:
                out.append(cls(params, tasks[params.task], self.dt_control))
            except ScenarioError:
                raise
            except (WbcError, ValueError) as exc:
                raise ScenarioError(self.scenario.file, path, str(exc)) from None
        return out

    @property
    def n_ticks(self) -> int:
        """Number of control ticks in the scenario's duration."""
        return round(self.scenario.spec.duration / self.dt_control)

    def reset(self) -> None:
        """Back to the initial state (same seed, same run)."""
        self.controller.reset()
        self.plant.reset(self.q0, seed=self.scenario.spec.seed)
        self.sensor.reset(seed=self.scenario.spec.seed, initial_wrench=self._wrench_in_sensor())
        self.log = TimeSeriesLog()
        self.t = 0.0
        self.tick_index = 0
        self.stop_reason = None
        self.last = None

    def _wrench_in_sensor(self) -> np.ndarray:
        """The true contact wrench of the plant's state, in the sensor frame."""
        R, p = self._tool_to_sensor
        return wrench_transform(R, p, self.plant.state.wrench_contact_tool)

    def measure(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint measurements and the sensor's wrench expressed in the tool frame."""
        st = self.plant.state
        R, p = self._tool_to_sensor
        wrench_tool = wrench_transform(R.T, -R.T @ p, self.sensor.measurement)
        return st.q, st.v, wrench_tool

    def _check_safety(self) -> str | None:
        st = self.plant.state
        lim = self.scenario.spec.plant.safety
        if st.force_normal > lim.max_normal_force:
            return (
                f"normal force {st.force_normal:.1f} N above the limit {lim.max_normal_force:g} N"
            )
        lateral = float(np.hypot(*st.wrench_contact_tool[:2]))
        if lateral > lim.max_lateral_force:
            return f"lateral force {lateral:.1f} N above the limit {lim.max_lateral_force:g} N"
        return None

    def step(self) -> bool:
        """One control tick and the plant steps until the next; False once stopped."""
        if self.stop_reason is not None:
            return False
        q, v, wrench = self.measure()
        t = self.tick_index * self.dt_control
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(wrench))):
            return self._stop(t, "NaN or inf in the measurements")
        try:
            out = self.controller.tick(t, q, v, wrench)
        except (WbcError, ValueError, np.linalg.LinAlgError) as exc:
            return self._stop(t, f"controller error: {exc}")
        if not out.result.ok:
            return self._stop(t, f"solver {self.solver_name}: {out.result.status}")
        self.last = out
        self._record(out)
        t0 = time.perf_counter_ns()
        try:
            for _ in range(self.steps_per_tick):
                self.plant.step(out.command)
                self.sensor.step(self._wrench_in_sensor())
                if self.contact is not None:
                    unsafe = self._check_safety()
                    if unsafe:
                        return self._stop(self.plant.t, unsafe)
        except (WbcError, ValueError, RuntimeError) as exc:
            return self._stop(self.plant.t, f"plant: {exc}")
        self.log.set_last(
            "plant_step_us", (time.perf_counter_ns() - t0) * 1e-3 / self.steps_per_tick
        )
        if not np.all(np.isfinite(self.plant.state.q)):
            return self._stop(self.plant.t, "the plant diverged (NaN state)")
        self.tick_index += 1
        self.t = self.tick_index * self.dt_control
        return True

    def _stop(self, t: float, reason: str) -> bool:
        self.stop_reason = str(SafetyStop(t, reason))
        return False

    def _record(self, out: TickOutput) -> None:
        snap, res, tim = out.snapshot, out.result, out.timings
        st = self.plant.state
        row: dict[str, float] = {"t": snap.t}
        pose = snap.pose_tool
        for i, k in enumerate(("x", "y", "z", "roll", "pitch", "yaw")):
            row[f"tool_{k}"] = pose[i]
        ref = self.references.get("path")
        p_ref = ref.evaluate(snap.t)[0] if isinstance(ref, PoseReference) else pose
        for i, k in enumerate(("x", "y", "z", "roll", "pitch", "yaw")):
            row[f"ref_{k}"] = p_ref[i]
        row["force_n"] = st.force_normal
        wt = st.wrench_contact_tool
        for i, k in enumerate(("fx", "fy", "fz", "tx", "ty", "tz")):
            row[f"true_{k}"] = wt[i]
        row["force_n_ref"] = 0.0
        w = snap.wrench_in_tool
        for i, k in enumerate(("fx", "fy", "fz", "tx", "ty", "tz")):
            row[f"wrench_{k}"] = w[i]
        for i in range(self.robot.nv):
            row[f"q{i + 1}"] = snap.q[i]
            row[f"qd{i + 1}"] = snap.v[i]
            row[f"cmd{i + 1}"] = out.command[i]
        for k in range(len(res.residual_eq)):
            row[f"res_eq_{k + 1}"] = res.residual_eq[k]
            row[f"res_in_{k + 1}"] = res.residual_in[k]
        row["hard_violation"] = res.hard_violation
        row["snapshot_us"] = tim.snapshot_us
        row["tasks_us"] = tim.tasks_us
        row["solve_us"] = tim.solve_us
        row["tick_us"] = tim.tick_us
        row["solver_ok"] = float(res.ok)
        row.update(self.controller.log())
        self.log.append(row)


def run(
    scenario: Scenario,
    out_dir: str | Path | None = None,
    solver: str | None = None,
    progress: bool | None = None,
    on_step: Callable[[Session], None] | None = None,
    artifacts: bool = True,
) -> RunResult:
    """Run a scenario to its end (or a safety stop); write the run directory if ``out_dir``.

    Args:
        scenario: the loaded scenario.
        out_dir: the run directory (created); None writes nothing.
        solver: overrides the scenario's solver.
        progress: show a progress bar (default: when stderr is a terminal).
        on_step: called with the session after every control tick (a live viewer).
        artifacts: also write the figures and ``replay.html``.
    """
    session = Session(scenario, solver)
    session.reset()
    n = session.n_ticks
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=n, desc=scenario.name, unit="tick", file=sys.stderr)
    wall0 = time.perf_counter()
    for _ in range(n):
        if not session.step():
            break
        if on_step is not None:
            on_step(session)
        if bar is not None:
            bar.update(1)
    wall = time.perf_counter() - wall0
    if bar is not None:
        bar.close()
    columns = session.log.columns()
    m = metrics_mod.compute(columns, scenario, session, wall)
    result = RunResult(columns, m, session.stop_reason)
    if out_dir is not None:
        result.out_dir = write_run(Path(out_dir), scenario, session, result, artifacts)
    return result


def write_run(
    out: Path, scenario: Scenario, session: Session, result: RunResult, artifacts: bool = True
) -> Path:
    """Write the resolved scenario, ``timeseries.parquet``, ``metrics.json`` and the artifacts."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.yaml").write_text(scenario.to_yaml())
    session.log.write_parquet(out / "timeseries.parquet", result.columns)
    (out / "metrics.json").write_text(json.dumps(result.metrics, indent=2, sort_keys=False) + "\n")
    if artifacts:
        from wbc.figures import write_figures
        from wbc.viz.replay import write_replay

        write_figures(out, session, result)
        write_replay(out, session, result)
    return out
