"""One assembly path: a scenario built into its robot, controller and simulator.

:func:`assemble` is the only place a scenario's pieces are built: the plant's robot, the
controller's robot (with the scenario's model error), the controller through
:func:`wbc.control.assembly.build_controller` (which :meth:`Controller.from_files` uses too), and
the simulator. :class:`wbc.runs.session.Session` steps what it returns. Every error names the
file and the place.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wbc.control.assembly import build_controller
from wbc.control.controller import Controller
from wbc.core.errors import ScenarioError, UnknownName, placed
from wbc.model.robot import RobotModel, load_robot
from wbc.runs.scenario import ModelErrorSpec, Scenario
from wbc.sim.simulator import Simulator


@dataclass(frozen=True)
class Assembly:
    """A scenario's built pieces.

    Attributes:
        plant_robot: the plant's robot model (the truth).
        robot: the controller's robot model (with the scenario's model error).
        q0: the initial configuration [rad].
        controller: the controller (its stack, solver, updaters and references).
        sim: the simulator.
    """

    plant_robot: RobotModel
    robot: RobotModel
    q0: np.ndarray
    controller: Controller
    sim: Simulator


def jacobian_error_matrix(error: ModelErrorSpec, nv: int) -> np.ndarray | None:
    """The controller's elementwise relative Jacobian error (6 x nv) of a model error, or None.

    ``signs``: ``j_e S`` with the +-1 pattern ``S`` drawn from ``jacobian_sign_seed``;
    ``uniform``: ``-j_e`` everywhere, so the controller's Jacobian is ``(1 - j_e) J_n``. None
    without an error.
    """
    if error.jacobian_error <= 0.0:
        return None
    if error.jacobian_error_pattern == "uniform":
        return np.full((6, nv), -error.jacobian_error)
    signs = np.random.default_rng(error.jacobian_sign_seed).choice([-1.0, 1.0], (6, nv))
    matrix: np.ndarray = error.jacobian_error * signs
    return matrix


def assemble(scenario: Scenario, solver: str | None = None) -> Assembly:
    """Build a scenario's robot models, controller and simulator.

    Args:
        scenario: the loaded scenario.
        solver: a solver name that replaces the scenario's (``--solver``).

    Raises:
        ScenarioError: a piece cannot be built; the error names the file and the place.
    """
    spec, file = scenario.spec, scenario.file
    try:
        plant_robot = load_robot(spec.robot, Path(file).parent)
    except UnknownName as exc:
        raise placed(file, "robot", exc) from exc
    robot = plant_robot
    if spec.plant.model_error.inertia_scale != 1.0:
        robot = plant_robot.with_inertia_scale(spec.plant.model_error.inertia_scale)
    if spec.initial.q is None:
        q0 = robot.q_home
    else:
        q0 = robot.check_configuration(spec.initial.q, file, "initial.q")
    inline = scenario.stack_file == scenario.file
    parts = build_controller(
        robot,
        spec.controller,
        spec.references,
        scenario.stack,
        file=file,
        stack_file=scenario.stack_file,
        stack_place="controller.stack" if inline else "",
        anchor_q=q0,
        solver=solver,
        jacobian_error=jacobian_error_matrix(spec.plant.model_error, robot.nv),
    )
    controller = Controller.from_parts(parts)
    try:
        sim = Simulator(
            plant_robot,
            spec.plant,
            spec.controller.rate_hz,
            controller.stack.formulation.name,
            q0,
            spec.seed,
        )
    except ScenarioError as exc:
        raise placed(exc.file or file, exc.path, exc) from exc
    return Assembly(plant_robot, robot, q0, controller, sim)
