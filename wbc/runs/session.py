"""A scenario built into its three parts, a simulator, a controller and a recorder, ready to step.

:class:`Session` steps what :func:`wbc.runs.assembly.assemble` builds (errors name the file and
the place): one control tick per :meth:`Session.step`, so that a notebook or a live viewer
steps the same object as :func:`wbc.runs.runner.run` and may change task parameters between
steps. One step is the whole loop::

    out = controller.tick(observation)      # snapshot -> updaters -> rows -> solve -> command
    recorder.write(k)                       # every declared column of this tick
    observation = simulator.step(out.command)   # one control period of the plant
"""

from __future__ import annotations

import numpy as np

from wbc.control.controller import Controller, TickOutput
from wbc.control.stack import Stack
from wbc.core.errors import WbcError
from wbc.core.stop import Stop
from wbc.core.timeseries import ColumnWriter, Recorder
from wbc.model.robot import RobotModel
from wbc.runs.assembly import assemble
from wbc.runs.scenario import Scenario
from wbc.sim.simulator import Observation, Simulator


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
        built = assemble(scenario, solver)
        self.plant_robot: RobotModel = built.plant_robot
        self.robot: RobotModel = built.robot
        self.dt_control = scenario.spec.controller.period_s
        self.q0 = built.q0
        self.controller: Controller = built.controller
        self.references = self.controller.references
        self.stack: Stack = self.controller.stack
        self.solver = self.controller.solver
        self.solver_name = solver or scenario.spec.controller.solver
        self.sim: Simulator = built.sim
        self.recorder = self._recorder()
        self.obs: Observation | None = None
        self.stop: Stop | None = None
        self.tick_index = 0

    def _recorder(self) -> Recorder:
        writers: list[tuple[str, ColumnWriter]] = [
            ("the controller", self.controller),
            ("the simulator", self.sim),
        ]
        writers += [(f"task {t.name!r}", t) for t in self.stack.tasks]
        writers += [(f"updater {u.name!r}", u) for u in self.controller.updaters]
        return Recorder(writers, self.n_ticks)

    @property
    def n_ticks(self) -> int:
        """Number of control ticks in the scenario's duration."""
        return self.scenario.spec.n_ticks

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
        many ticks to run, as :func:`wbc.runs.runner.run` does.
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
        assert out.command is not None  # a tick that did not stop gave its command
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
