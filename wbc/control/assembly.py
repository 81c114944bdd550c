"""One assembly path for a controller: references, formulation, stack, solver, updaters.

:func:`build_controller` builds the parts of a :class:`~wbc.control.controller.Controller`
from the declarations of a scenario's ``controller`` and ``references`` sections and a built
robot. Both ways of getting a controller go through it: a scenario's session
(:func:`wbc.runs.assembly.assemble`, which adds the robot's model error and the simulator) and
:meth:`Controller.from_files` (a real robot's loop, without a scenario). The declarations it
reads, :class:`ControllerSpec`, live here too.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from pydantic import Field, field_validator

from wbc.control.references import PoseReference, Reference, ReferenceSpec
from wbc.core.errors import ScenarioError, UnknownName, placed
from wbc.core.spec import Spec, load_yaml, resolve_named_file
from wbc.core.timing import control_period
from wbc.model.robot import RobotModel

if TYPE_CHECKING:
    from wbc.control.stack import Stack, StackSpec
    from wbc.control.updaters import Updater
    from wbc.solvers.base import Solver

MAX_UPDATERS = 100
"""Most updaters of a controller."""


class ControllerSpec(Spec):
    """The controller: rate, solver, stack, updaters."""

    rate_hz: float = Field(50.0, gt=0, description="control rate [Hz]")
    solver: str = Field("hqp", description="nullspace | hqp | weighted")
    solver_options: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="options per solver name, e.g. {weighted: {backend: daqp}, hqp: {...}}",
    )
    stack: str | dict[str, Any] = Field(description="stack name in tasks/, a path, or inline")
    updaters: list[dict[str, Any]] = Field(default_factory=list, max_length=MAX_UPDATERS)

    @property
    def period_s(self) -> float:
        """The control period ``1 / rate_hz`` [s]."""
        return control_period(self.rate_hz)

    @field_validator("solver")
    @classmethod
    def _known_solver(cls, name: str) -> str:
        from wbc.solvers import SOLVERS

        if name not in SOLVERS:
            raise ValueError(str(UnknownName("solver", name, SOLVERS.names())))
        return name

    @field_validator("solver_options", mode="before")
    @classmethod
    def _per_solver(cls, value: Any) -> Any:
        from wbc.solvers import SOLVERS

        if not isinstance(value, dict):
            return value
        for key, opts in value.items():
            if str(key) not in SOLVERS or not isinstance(opts, dict):
                raise ValueError(
                    f"{UnknownName('solver', str(key), SOLVERS.names())}: solver_options holds "
                    "one mapping of options per solver name, e.g. {weighted: {backend: daqp}}"
                )
        return value


class ControllerFilesSpec(ControllerSpec):
    """A controller and its references, without a scenario (``Controller.from_files``)."""

    # a tagged union built from the registered references: a type to pydantic, not to mypy
    references: dict[str, ReferenceSpec] = Field(default_factory=dict)


def load_stack_mapping(
    ref: str | dict[str, Any], relative_to: Path | None
) -> tuple[dict[str, Any], str]:
    """The stack mapping and the file it came from (name, path or inline).

    A relative path is tried first against ``relative_to`` (None: the current folder).
    """
    if isinstance(ref, dict):
        return ref, ""
    try:
        path = resolve_named_file(ref, "tasks", relative_to)
    except UnknownName as exc:
        raise placed("", "controller.stack", exc) from exc
    return load_yaml(path), str(path)


class ControllerParts(NamedTuple):
    """The arguments of :class:`~wbc.control.controller.Controller`, built and checked."""

    robot: RobotModel
    stack: Stack
    solver: Solver
    updaters: list[Updater]
    jacobian_error: np.ndarray | None
    path: PoseReference | None
    references: dict[str, Reference]


def _dotted(outer: str, inner: str) -> str:
    return f"{outer}.{inner}" if outer else inner


def build_controller(
    robot: RobotModel,
    controller: ControllerSpec,
    references: Mapping[str, Any],
    stack: StackSpec,
    *,
    file: str,
    stack_file: str,
    stack_place: str = "",
    controller_place: str = "controller",
    anchor_q: np.ndarray | None = None,
    solver: str | None = None,
    jacobian_error: np.ndarray | None = None,
) -> ControllerParts:
    """A controller's parts from its declarations; every error names its file and place.

    Args:
        robot: the controller's robot model.
        controller: the ``controller`` declaration (rate, solver, options, updaters).
        references: the ``references`` declarations, name -> spec.
        stack: the validated stack (:class:`~wbc.control.stack.StackSpec`).
        file: the file the controller and references are declared in (for messages).
        stack_file: the file the stack is declared in (``file`` when inline).
        stack_place: the stack's place in ``stack_file`` (``controller.stack`` when inline).
        controller_place: the controller's place in ``file`` (``controller`` in a scenario,
            empty for :meth:`Controller.from_files`, whose arguments are the section itself).
        anchor_q: the configuration [rad] the references start from (default: home).
        solver: a solver name that replaces the declared one (``--solver``).
        jacobian_error: the model error of the controller's Jacobians (6 x nv), or None.

    Returns:
        The parts, for :meth:`Controller.from_parts`.
    """
    from wbc.control.formulation import build_formulation
    from wbc.control.references import build_reference
    from wbc.control.stack import build_stack
    from wbc.control.tasks import TaskContext
    from wbc.control.updaters import build_updaters
    from wbc.solvers import build_solver

    q_anchor = robot.q_home if anchor_q is None else anchor_q
    start = robot.tool_pose(q_anchor)
    refs: dict[str, Reference] = {name: build_reference(r, start) for name, r in references.items()}
    try:
        formulation = build_formulation(stack.formulation, robot.nv)
    except UnknownName as exc:
        raise placed(stack_file, _dotted(stack_place, "formulation"), exc) from exc
    dt = controller.period_s
    built = build_stack(stack, TaskContext(robot, formulation, dt, refs), stack_file, stack_place)
    try:
        solver_built = build_solver(solver or controller.solver, controller.solver_options, file)
    except ScenarioError as exc:  # build_solver names its places as in a scenario's controller
        where = _dotted(controller_place, exc.path.removeprefix("controller."))
        raise placed(file, where, exc) from exc
    updaters = build_updaters(
        controller.updaters, built.tasks, dt, file, _dotted(controller_place, "updaters")
    )
    path = refs.get("path")
    path = path if isinstance(path, PoseReference) else None
    return ControllerParts(robot, built, solver_built, updaters, jacobian_error, path, refs)
