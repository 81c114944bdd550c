"""Hard limits as inequalities on the decision vector; only the QP solvers can enforce them."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from wbc._core import JointLimitsCore
from wbc.control.tasks.task import TASKS, Task, TaskContext, TaskParams
from wbc.model.state import Snapshot


class JointLimitsParams(TaskParams):
    """Which joint limits to express on the joint accelerations."""

    position: bool = True
    velocity: bool = True
    acceleration: bool = True
    horizon: float = Field(
        0.2, gt=0, description="[s] look-ahead of the position limit (at least one control period)"
    )
    margin: float = Field(0.0, ge=0, description="[rad] kept away from the position limits")
    braking: float = Field(
        0.5, gt=0, le=1, description="fraction of the acceleration limit planned for braking"
    )


@TASKS.register("joint_limits")
class JointLimits(Task):
    r"""Joint position, velocity and acceleration limits as one box on :math:`\ddot q`.

    With look-ahead :math:`T = \max(T_h, \Delta t)` and control period :math:`\Delta t`:

    - position: :math:`q + \dot q T + \tfrac12 \ddot q T^2 \in [q_{min}, q_{max}]`, i.e.
      :math:`\ddot q \in 2(q_{min,max} - q - \dot q T)/T^2` (the arm brakes before the limit),
      and a braking (viability) bound: after the step the joint can still stop before the limit
      with the deceleration :math:`b\,\ddot q_{max}`,
      :math:`\dot q + \ddot q \Delta t \le \sqrt{2 b \ddot q_{max} (q_{max} - q - \dot q\Delta t)}`
      (and symmetrically at :math:`q_{min}`);
    - velocity: :math:`\dot q + \ddot q \Delta t \in [-\dot q_{max}, \dot q_{max}]`;
    - acceleration: :math:`|\ddot q| \le \ddot q_{max}`.

    The acceleration bounds are physical, so the position and velocity bounds are clipped into
    them; when the bounds cross (the arm cannot stop in time), the box collapses to the bound
    that brakes hardest, so the problem stays feasible. Error: distance to the nearest position
    limit [rad] (negative outside).
    """

    kind = "inequality"
    Params = JointLimitsParams
    params: JointLimitsParams
    error_unit = "rad"

    def __init__(self, params: JointLimitsParams, ctx: TaskContext):
        super().__init__(params, ctx)
        r = ctx.robot
        self.row_names = [f"q{i + 1}" for i in range(r.nv)]
        self.error = np.zeros(r.nv)
        self.T = max(params.horizon, ctx.dt)
        self.q_min = r.q_min + params.margin
        self.q_max = r.q_max - params.margin
        self.a_max = np.where(r.a_max > 0, r.a_max, np.inf)
        finite = np.isfinite(self.a_max)
        brake = np.where(finite, 2.0 * params.braking * np.where(finite, self.a_max, 0), 0.0)
        self._core = JointLimitsCore(
            q_min=_floats(self.q_min),
            q_max=_floats(self.q_max),
            v_max=_floats(r.v_max),
            a_max=_floats(self.a_max),
            brake=_floats(brake),
            T=float(self.T),
            dt=float(ctx.dt),
            position=params.position,
            velocity=params.velocity,
            acceleration=params.acceleration,
        )

    def bind(self, A, b, lower=None, upper=None) -> None:
        """``A = I`` on the joint accelerations, written once."""
        super().bind(A, b, lower, upper)
        A[:, self.ctx.formulation.qdd] = np.eye(self.ctx.robot.nv)

    def compute(self, snap: Snapshot) -> None:
        """Bounds from the current position and velocity (compiled: ``src/joint_limits.cpp``)."""
        self._core.bounds(snap.q, snap.v, self.lower, self.upper, self.error)


def _floats(values) -> np.ndarray:
    """A C-contiguous float64 copy, for the compiled bounds."""
    return np.ascontiguousarray(values, dtype=float)


class TorqueLimitsParams(TaskParams):
    """Torque limits; default to the robot's."""

    scale: float = Field(1.0, gt=0, le=1, description="fraction of the robot's torque limits")


@TASKS.register("torque_limits")
class TorqueLimits(Task):
    r"""Torque limits :math:`|\tau| \le s\,\tau_{max}` (torque formulation). Error: margin [N m]."""

    kind = "inequality"
    Params = TorqueLimitsParams
    params: TorqueLimitsParams
    error_unit = "N m"
    check_formulation = "torque"

    def __init__(self, params: TorqueLimitsParams, ctx: TaskContext):
        super().__init__(params, ctx)
        if ctx.formulation.name != "torque":
            raise ValueError("torque_limits needs the torque formulation")
        r = ctx.robot
        self.row_names = [f"tau{i + 1}" for i in range(r.nv)]
        self.error = np.zeros(r.nv)
        self.tau_max = params.scale * r.tau_max

    def bind(self, A, b, lower=None, upper=None) -> None:
        """Constant rows and bounds."""
        super().bind(A, b, lower, upper)
        A[:, self.ctx.formulation.tau] = np.eye(self.ctx.robot.nv)
        lower[:] = -self.tau_max
        upper[:] = self.tau_max

    def compute(self, snap: Snapshot) -> None:
        """Nothing changes with the state; the error is the full margin."""
        self.error[:] = self.tau_max
