"""Posture task: pull the arm to a home configuration (Solanes et al. 2018, eq. 38)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from pydantic import Field

from wbc._core import PostureCore
from wbc.control.tasks.task import TASKS, Task, TaskContext, TaskParams, tunable
from wbc.model.state import Snapshot

VECTOR_SPACE_JOINTS = frozenset(
    f"JointModel{kind}{axis}" for kind in ("R", "P") for axis in ("X", "Y", "Z")
) | {"JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"}
"""Pinocchio joint types whose configuration difference is the subtraction ``q1 - q0``."""


def is_vector_space(model: pin.Model) -> bool:
    """True when every joint of ``model`` is revolute or prismatic (bounded, one value each).

    Then :func:`pinocchio.difference` is ``q1 - q0`` per joint; a continuous revolute joint
    (``cos, sin``), a spherical or a free-flyer joint is not.
    """
    return all(joint.shortname() in VECTOR_SPACE_JOINTS for joint in model.joints[1:])


class PostureParams(TaskParams):
    """Gains of eq. (38); ``q0`` defaults to the robot's home configuration."""

    kp: float = Field(
        1.0, ge=0, description="K_3p [1/s^2]", json_schema_extra=tunable("1/s^2", 0.0, 20.0)
    )
    kv: float = Field(
        0.5, ge=0, description="K_3v [1/s]", json_schema_extra=tunable("1/s", 0.0, 10.0)
    )
    q0: list[float] | None = Field(None, description="target configuration [rad]")


@TASKS.register("posture")
class Posture(Task):
    r"""Level-3 posture: :math:`\ddot q = -K_{3v}\dot q + K_{3p}(q_0 - q)` (eq. 38, ``A_3 = I``).

    :math:`q_0 - q` is the difference on the configuration manifold: the subtraction for revolute
    and prismatic joints (compiled with the rows, ``src/pose_tracking.cpp``),
    :func:`pinocchio.difference` for other joints.
    """

    Params = PostureParams
    params: PostureParams
    error_unit = "rad"

    def __init__(self, params: PostureParams, ctx: TaskContext):
        super().__init__(params, ctx)
        robot = ctx.robot
        self.q0 = robot.q_home.copy() if params.q0 is None else np.array(params.q0, float)
        if self.q0.shape != (robot.nq,):
            raise ValueError(f"q0 needs {robot.nq} values, got {self.q0.size}")
        self.row_names = [f"q{i + 1}" for i in range(robot.nv)]
        self.error = np.zeros(robot.nv)
        self._model = robot.model
        self._vector_space = is_vector_space(robot.model)
        self._core = PostureCore(np.ascontiguousarray(self.q0, dtype=float))

    def bind(self, A, b, lower=None, upper=None) -> None:
        """Write the constant ``A_3 = I`` once."""
        super().bind(A, b, lower, upper)
        A[:, self.ctx.formulation.qdd] = np.eye(self.ctx.robot.nv)

    def compute(self, snap: Snapshot) -> None:
        """Eq. (38) with the configuration error on the manifold (compiled rows)."""
        p = self.params
        if self._vector_space:
            self._core.compute(snap.q, snap.v, p.kp, p.kv, self.b, self.error)
        else:
            self.error[:] = pin.difference(self._model, snap.q, self.q0)
            PostureCore.rows(self.error, snap.v, p.kp, p.kv, self.b)
