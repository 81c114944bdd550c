"""The plant: Pinocchio forward dynamics at a fixed step, with friction and (optional) contact.

Contract of a simulator: :meth:`Plant.reset` (with a seed) before :meth:`Plant.step`; ``dt`` is
a property; the command's shape is checked. Semi-implicit Euler on the configuration manifold:
``v += a dt``, ``q = integrate(q, v dt)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from wbc.errors import WbcError
from wbc.robot import RobotModel
from wbc.sim.joint_controller import JointController

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ContactLike(Protocol):
    """What the plant needs of a contact model (see :mod:`wbc.sim.contact`)."""

    def compute(self, t, R_tool_to_world, p_tool_in_world, v_tool_origin_world, w_tool_world):
        """Contact result with ``wrench_tool``, ``force_normal`` and ``elastic_energy``."""


@dataclass
class PlantState:
    """The true state after a step, with the true contact quantities.

    Attributes:
        t: time [s]; q: configuration [rad]; v: velocity [rad/s]; a: acceleration [rad/s^2].
        tau: joint torque applied by the actuators [N m].
        wrench_contact_tool: true contact wrench on the tool, tool frame [N, N m].
        force_normal: true normal contact force [N] (0 in free space).
        contact: the contact model's full result of this step (or None).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    wrench_contact_tool: np.ndarray = field(default_factory=lambda: np.zeros(6))
    force_normal: float = 0.0
    contact: Any = None


class Plant:
    """The simulated arm.

    Args:
        robot: the plant's robot model (the controller may hold a perturbed one).
        dt: integration step [s].
        actuation: ``acceleration`` (the joint controller tracks a commanded acceleration) or
            ``torque`` (the command is the joint torque).
        contact: optional contact model; None means free space.
        friction: apply the robot's joint friction.
        disturbance: optional function ``t -> joint torque [N m]`` added to the actuation.
    """

    def __init__(
        self,
        robot: RobotModel,
        dt: float = 1e-3,
        actuation: str = "acceleration",
        contact: ContactLike | None = None,
        friction: bool = True,
        disturbance=None,
    ):
        if dt <= 0:
            raise WbcError(f"plant dt must be > 0 s, got {dt}")
        if actuation not in ("acceleration", "torque"):
            raise WbcError(f"actuation must be 'acceleration' or 'torque', got {actuation!r}")
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self._dt = float(dt)
        self.actuation = actuation
        self.contact = contact
        self.friction = friction
        self.disturbance = disturbance
        jc = robot.spec.joint_controller
        self.joint_controller = JointController(self.model, jc.kp, jc.kd, dt)
        self.tool_frame_id = robot.tool_frame_id
        frame = self.model.frames[self.tool_frame_id]
        self._tool_joint = frame.parentJoint
        # a wrench about the tool origin, tool axes -> about the joint, joint axes (fixed)
        self._wrench_tool_to_joint = frame.placement.toDualActionMatrix()
        self._friction_b = robot.friction_viscous
        self._friction_c = robot.friction_coulomb
        self._friction_inv_vs = 1.0 / robot.friction_smoothing
        self._tau_max = robot.tau_max
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        self.state: PlantState | None = None
        self._step_index = 0

    @property
    def dt(self) -> float:
        """Integration step [s]."""
        return self._dt

    @property
    def t(self) -> float:
        """Current time [s]."""
        return self.state.t if self.state else 0.0

    def reset(self, q0: np.ndarray, v0: np.ndarray | None = None, seed: int | None = None):
        """Start at ``q0`` [rad] (and ``v0`` [rad/s]); ``seed`` seeds the contact/sensor noise."""
        q0 = np.asarray(q0, float)
        if q0.shape != (self.model.nq,):
            raise WbcError(f"q0 needs shape ({self.model.nq},), got {q0.shape}")
        v0 = np.zeros(self.model.nv) if v0 is None else np.asarray(v0, float)
        self.joint_controller.reset(q0, v0)
        self._step_index = 0
        self.state = PlantState(0.0, q0.copy(), v0.copy(), np.zeros(self.model.nv),
                                np.zeros(self.model.nv))  # fmt: skip
        self.state = self._contact_state(self.state)
        return self.state

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """Joint friction ``-(b v + c tanh(v / v_s))`` [N m]."""
        return -(self._friction_b * v + self._friction_c * np.tanh(v * self._friction_inv_vs))

    def _contact_state(self, st: PlantState) -> PlantState:
        """Evaluate the contact at the state ``st`` (fills the true contact quantities)."""
        if self.contact is None:
            return st
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, st.q, st.v)
        oMf = pin.updateFramePlacement(model, data, self.tool_frame_id)
        vel = pin.getFrameVelocity(model, data, self.tool_frame_id, _WORLD_ALIGNED)  # world axes
        res = self.contact.compute(st.t, oMf.rotation, oMf.translation, vel.linear, vel.angular)
        st.contact = res
        st.wrench_contact_tool = np.asarray(res.wrench_tool)
        st.force_normal = float(res.force_normal)
        return st

    def check_command(self, command: np.ndarray) -> np.ndarray:
        """The command as a float array of one value per joint, all finite; else WbcError."""
        if self.state is None:
            raise WbcError("Plant.step called before reset()")
        command = np.asarray(command, float)
        if command.shape != (self.model.nv,):
            raise WbcError(f"command needs shape ({self.model.nv},), got {command.shape}")
        if not np.all(np.isfinite(command)):
            raise WbcError("command contains NaN or inf")
        return command

    def step(self, command: np.ndarray) -> PlantState:
        """Advance one step with the command held (acceleration [rad/s^2] or torque [N m])."""
        return self.advance(self.check_command(command))

    def advance(self, command: np.ndarray) -> PlantState:
        """:meth:`step` without checking the command (checked once per control period)."""
        st = self.state
        q, v = st.q, st.v
        if self.actuation == "acceleration":
            tau = self.joint_controller.torque(q, v, command)
        else:
            tau = command.copy()
        tau = np.clip(tau, -self._tau_max, self._tau_max)
        total = tau + self.friction_torque(v) if self.friction else tau.copy()
        if self.disturbance is not None:
            total += self.disturbance(st.t)
        if st.contact is not None and np.any(st.wrench_contact_tool):
            f_joint = self._wrench_tool_to_joint @ st.wrench_contact_tool
            self._fext[self._tool_joint] = pin.Force(f_joint)
            a = pin.aba(self.model, self.data, q, v, total, self._fext)
            self._fext[self._tool_joint] = pin.Force.Zero()
        else:
            a = pin.aba(self.model, self.data, q, v, total)
        a = np.array(a)
        v_next = v + a * self._dt
        q_next = pin.integrate(self.model, q, v_next * self._dt)
        self._step_index += 1
        new = PlantState(self._step_index * self._dt, q_next, v_next, a, tau)
        self.state = self._contact_state(new)
        return self.state

    def energy(self) -> tuple[float, float, float]:
        """``(kinetic, gravitational, contact elastic)`` energy [J] of the current state."""
        st = self.state
        kin = pin.computeKineticEnergy(self.model, self.data, st.q, st.v)
        pot = pin.computePotentialEnergy(self.model, self.data, st.q)
        el = float(st.contact.elastic_energy) if st.contact is not None else 0.0
        return float(kin), float(pot), el
