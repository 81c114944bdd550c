"""A scenario built into its three parts, a simulator, a controller and a recorder, ready to step.

:class:`Session` builds everything a scenario declares (errors name the file and the place) and
advances the closed loop one control tick per :meth:`Session.step`, so that a notebook or a live
viewer steps the same object as :func:`wbc.runner.run` and may change task parameters between
steps. One step is the whole loop::

    out = controller.tick(observation)      # snapshot -> updaters -> rows -> solve -> command
    recorder.write(k)                       # every declared column of this tick
    observation = simulator.step(out.command)   # one control period of the plant
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wbc.controller import Controller, TickOutput
from wbc.errors import ScenarioError, UnknownName, WbcError
from wbc.formulation import build_formulation
from wbc.references import PoseReference, build_reference
from wbc.robot import RobotModel, load_robot
from wbc.scenario import Scenario
from wbc.sim.simulator import Observation, Simulator
from wbc.solvers import build_solver
from wbc.stack import Stack, build_stack
from wbc.stop import Stop
from wbc.tasks import TaskContext
from wbc.timeseries import Recorder
from wbc.updaters import Updater, build_updaters


class Session:
    """A scenario built and ready to step.

    Args:
        scenario: the loaded scenario.
        solver: overrides the scenario's solver name.

    Attributes:
        robot: the controller's robot model (with the scenario's model error).
        plant_robot: the plant's robot model.
        references: the scenario's references by name.
        stack: the task stack; controller: the controller; sim: the simulator.
        recorder: the time series of the current run (after :meth:`reset`).
        stop: the safety stop that ended the run, or None.
    """

    def __init__(self, scenario: Scenario, solver: str | None = None):
        self.scenario = scenario
        spec, file = scenario.spec, scenario.file
        try:
            self.plant_robot: RobotModel = load_robot(spec.robot, Path(file).parent)
        except UnknownName as exc:
            raise ScenarioError(file, "robot", str(exc)) from None
        err = spec.plant.model_error
        self.robot = self.plant_robot
        if err.inertia_scale != 1.0:
            self.robot = self.plant_robot.with_inertia_scale(err.inertia_scale)
        jacobian_error = None
        if err.jacobian_error > 0.0:
            signs = np.random.default_rng(err.jacobian_sign_seed).choice(
                [-1.0, 1.0], (6, self.robot.nv)
            )
            jacobian_error = err.jacobian_error * signs
        self.dt_control = 1.0 / spec.controller.rate_hz
        if spec.initial.q is None:
            q0 = self.robot.q_home
        else:
            q0 = self.robot.check_configuration(spec.initial.q, file, "initial.q")
        self.q0 = q0
        home_pose = self.robot.tool_pose(q0)
        self.references = {
            name: build_reference(r, home_pose) for name, r in spec.references.items()
        }
        self.stack = self._build_stack()
        self.solver_name = solver or spec.controller.solver
        self.solver = build_solver(self.solver_name, spec.controller.solver_options, file)
        path = self.references.get("path")
        self.controller = Controller(
            self.robot,
            self.stack,
            self.solver,
            self._build_updaters(),
            jacobian_error,
            path if isinstance(path, PoseReference) else None,
        )
        try:
            self.sim = Simulator(
                self.plant_robot,
                spec.plant,
                spec.controller.rate_hz,
                self.stack.formulation.name,
                q0,
                spec.seed,
            )
        except ScenarioError as exc:
            raise ScenarioError(exc.file or file, exc.path, exc.cause, exc.more) from None
        self.recorder = self._recorder()
        self.obs: Observation | None = None
        self.stop: Stop | None = None
        self.tick_index = 0

    def _build_stack(self) -> Stack:
        scenario = self.scenario
        stack_file = scenario.stack_file
        prefix = "controller.stack" if stack_file == scenario.file else ""
        try:
            formulation = build_formulation(scenario.stack.formulation, self.robot.nv)
        except UnknownName as exc:
            where = f"{prefix}.formulation" if prefix else "formulation"
            raise ScenarioError(stack_file, where, str(exc)) from None
        ctx = TaskContext(self.robot, formulation, self.dt_control, self.references)
        return build_stack(scenario.stack, ctx, stack_file, prefix)

    def _build_updaters(self) -> list[Updater]:
        entries = self.scenario.spec.controller.updaters
        return build_updaters(
            entries, self.stack.tasks, self.dt_control, self.scenario.file, "controller.updaters"
        )

    def _recorder(self) -> Recorder:
        writers = [("the controller", self.controller), ("the simulator", self.sim)]
        writers += [(f"task {t.name!r}", t) for t in self.stack.tasks]
        writers += [(f"updater {u.name!r}", u) for u in self.controller.updaters]
        return Recorder(writers, self.n_ticks)

    @property
    def n_ticks(self) -> int:
        """Number of control ticks in the scenario's duration."""
        return round(self.scenario.spec.duration / self.dt_control)

    # -- stepping ------------------------------------------------------------------------------
    def reset(self, evaluate_contact: bool = True) -> Observation:
        """Back to the initial state (same seed, same run); a new, empty time series.

        ``evaluate_contact=False`` checks the set-up without evaluating the initial contact
        (:meth:`~wbc.sim.simulator.Simulator.reset`); a run needs the default.
        """
        self.controller.reset()
        self.obs = self.sim.reset(seed=self.scenario.spec.seed, evaluate_contact=evaluate_contact)
        self.recorder = self._recorder()
        self.stop = None
        self.tick_index = 0
        return self.obs

    def step(self) -> bool:
        """One control tick and the plant's period that follows; False once stopped.

        It does not stop at the scenario's duration (:attr:`n_ticks`): the caller decides how
        many ticks to run, as :func:`wbc.runner.run` does.
        """
        if self.obs is None:
            raise WbcError("Session.step called before reset()")
        if self.stop is not None:
            return False
        out = self.controller.tick(self.obs)
        if out.stop is not None:
            if out.result is not None:  # a solver failure: the failing tick is recorded
                self.recorder.write(self.tick_index)
            self.stop = out.stop
            return False
        self.recorder.write(self.tick_index)
        self.obs = self.sim.step(out.command)
        if self.obs.stop is not None:
            self.stop = self.obs.stop
            return False
        self.tick_index += 1
        return True

    # -- reading -------------------------------------------------------------------------------
    @property
    def stop_reason(self) -> str | None:
        """The safety stop as text, or None."""
        return None if self.stop is None else str(self.stop)

    @property
    def last(self) -> TickOutput | None:
        """The controller's last tick."""
        return self.controller.last

    @property
    def plant(self):
        """The simulator's plant (its state is the truth)."""
        return self.sim.plant

    @property
    def log(self) -> Recorder:
        """The recorder of the current run (``log.columns()`` gives the time series)."""
        return self.recorder

    def measure(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The last observation: joints [rad, rad/s] and the wrench in the tool frame [N, N m]."""
        if self.obs is None:
            raise WbcError("Session.measure called before reset()")
        return self.obs.q, self.obs.v, self.obs.wrench_in_tool
