"""The base class of every task: a pure function of one snapshot that writes its rows.

A task is an equality ``A x = b`` or an inequality ``lower <= A x <= upper`` on the decision
vector ``x`` of the formulation. The stack allocates the rows once and hands each task views into
them (:meth:`Task.bind`); every tick the task overwrites its views and its error vector. Rows a
task does not use this tick (an inactive sliding-mode row) are zero with ``b = 0``, or with
infinite bounds for an inequality, so every solver sees problems of a fixed size.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from wbc.control.formulation import Formulation
from wbc.core.registry import Registry
from wbc.core.spec import Spec
from wbc.core.timeseries import Column
from wbc.model.robot import RobotModel
from wbc.model.state import Snapshot

TASKS: Registry[type[Task]] = Registry("task", packs=True)
"""YAML name -> task class."""

UNIT_KEY = "unit"
"""Key of a parameter's unit in its field's ``json_schema_extra`` (:func:`tunable`)."""
TUNING_RANGE_KEY = "tuning_range"
"""Key of a parameter's tuning range (the sliders of :mod:`wbc.control.tuning`)."""


def tunable(unit: str | None, lower: float | dict, upper: float | None = None) -> dict:
    """The ``json_schema_extra`` of a task parameter that may be changed between ticks.

    The task reads the parameter every tick, so a new value acts on the next command
    (:mod:`wbc.control.tuning` makes a slider of it). The range is where tuning is useful; it lies
    inside the field's validated bounds (``ge``, ``gt``, ``le``, ``lt``), which still decide
    what is accepted.

    Args:
        unit: the parameter's unit (``"1/s^2"``); None when it depends on the axis.
        lower: lowest tuned value, in the unit; or, for a per-axis parameter whose unit
            depends on the axis, unit -> ``[lower, upper]``.
        upper: highest tuned value (None with a per-unit mapping).
    """
    if isinstance(lower, dict):
        tuning_range: dict | list[float] = lower
    elif upper is None:
        raise TypeError("tunable: a scalar lower bound needs its upper bound")
    else:
        tuning_range = [float(lower), float(upper)]
    extra: dict = {TUNING_RANGE_KEY: tuning_range}
    if unit is not None:
        extra[UNIT_KEY] = unit
    return extra


class TaskParams(Spec):
    """Parameters every task accepts."""

    type: str = Field(description="registered task name")
    name: str | None = Field(None, description="instance name (defaults to the type)")
    weight: float = Field(1.0, gt=0, description="weight of the task's rows inside its level")


@dataclass
class TaskContext:
    """What a task may read at construction (never per tick).

    Attributes:
        robot: the controller's robot model.
        formulation: the decision-vector layout.
        dt: control period [s].
        references: named references of the scenario (``path``, ``force``...).
    """

    robot: RobotModel
    formulation: Formulation
    dt: float
    references: Mapping[str, object] = field(default_factory=dict)


class Task:
    """Base class. Subclasses set ``kind``, ``Params``, ``error_unit`` and implement ``compute``.

    Args:
        params: the validated parameters (an instance of ``Params``).
        ctx: construction context.
    """

    kind: Literal["equality", "inequality"] = "equality"
    """Equality rows ``A x = b`` or inequality rows ``lower <= A x <= upper`` (a class constant,
    or set by ``__init__`` when the parameters choose it)."""
    Params: ClassVar[type[TaskParams]] = TaskParams
    error_unit: ClassVar[str] = ""
    check_robot: ClassVar[str] = "panda"
    """The bundled robot the contract checker (:mod:`wbc.runs.checker`) builds this task on."""
    check_formulation: ClassVar[str] = "acceleration"
    """The formulation the contract checker builds it in."""
    tracked_position_axes: Sequence[str] = ()
    """Position axes (x y z) the task makes follow the path; read by ``tracking_rms`` (a class
    constant, or set by ``__init__`` when the parameters choose them)."""
    uses_angle_rates: bool = False
    """Its rows use the roll-pitch-yaw rates of Solanes eq. (4) (``E^-1``, the analytic Jacobian):
    the controller then stops where ``E^-1`` amplifies them beyond its bound
    (:func:`wbc.model.rpy.check_rates_amplification`)."""
    row_names: list[str]
    params: TaskParams
    A: np.ndarray
    """This task's rows of the constraint matrix, a view given by :meth:`bind` (no rows before)."""
    b: np.ndarray | None
    """Right-hand side of an equality's rows (None for an inequality, and before :meth:`bind`)."""
    lower: np.ndarray | None
    """Lower bounds of an inequality's rows (None for an equality, and before :meth:`bind`)."""
    upper: np.ndarray | None
    """Upper bounds of an inequality's rows (None for an equality, and before :meth:`bind`)."""

    def __init__(self, params: TaskParams, ctx: TaskContext):
        self.params = params
        self.ctx = ctx
        self.name = params.name or params.type
        self.n = ctx.formulation.n
        self.error = np.zeros(0)
        self.A = np.zeros((0, self.n))
        self.b = self.lower = self.upper = None

    @property
    def n_rows(self) -> int:
        """Maximum number of rows this task writes."""
        return len(self.row_names)

    def bind(
        self,
        A: np.ndarray,
        b: np.ndarray | None,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> None:
        """Receive the views to write into (called once by the stack)."""
        self.A, self.b, self.lower, self.upper = A, b, lower, upper
        A[:] = 0.0
        if b is not None:
            b[:] = 0.0
        if lower is not None:
            lower[:] = -np.inf
        if upper is not None:
            upper[:] = np.inf

    def reset(self) -> None:
        """Forget internal state (filters, previous values) before a run."""

    def compute(self, snap: Snapshot) -> None:
        """Overwrite the bound rows and ``self.error`` from the snapshot."""
        raise NotImplementedError

    @property
    def desired_normal_force(self) -> float | None:
        """The normal contact force [N] this task asks for (the ``force_n_ref`` column), if any."""
        return None

    @property
    def lateral_force_limit(self) -> float | None:
        """The lateral force limit [N] this task keeps (read by the metrics), if any."""
        return None

    @property
    def error_tolerance(self) -> np.ndarray | None:
        """Per row of ``error``, the error [error unit] the task may keep at the end of a run.

        An error beyond it that lasts marks the run *degraded* (:func:`wbc.runs.metrics.degraded`).
        None (the default): the task is not judged, as the posture, whose error is what the
        redundancy leaves, or a limit, whose error is a distance to its bound.
        """
        return None

    def columns(self) -> list[Column]:
        """The time-series columns this task writes (declared once, at build time)."""
        return []

    def write_columns(self, row: np.ndarray) -> None:
        """Write this tick's values into ``row``, in the order of :meth:`columns`."""

    def describe(self) -> str:
        """One line: name, kind, rows, error norm and unit."""
        err = float(np.linalg.norm(self.error)) if self.error.size else 0.0
        return (
            f"{self.name} ({self.params.type}, {self.kind}, {self.n_rows} rows, "
            f"weight {self.params.weight:g}): |error| = {err:.3g} {self.error_unit}"
        )
