r"""The plant: Pinocchio forward dynamics at a fixed step, with friction and (optional) contact.

Contract of a simulator: :meth:`Plant.reset` (with a seed) before :meth:`Plant.step`; ``dt`` is
a property; the command's shape is checked. Semi-implicit Euler on the configuration manifold,
``v_{k+1} = v_k + a\,dt``, ``q_{k+1} = integrate(q_k, v_{k+1} dt)``, with the joint friction
:math:`f(\dot q) = -(b\dot q + c\tanh(\dot q/v_s))` taken *implicitly*: written as a damper
:math:`f = -D\dot q` with the secant coefficient
:math:`D = \mathrm{diag}(b + c\tanh(\dot q/v_s)/\dot q) \ge 0` (exact at the current
velocity), evaluated at the next velocity. With :math:`a_e` the explicit forward dynamics (ABA,
friction at the current velocity),

.. math::  (M + dt\,D)\,a = M\,a_e ,

so that a stiff friction (a smoothed Coulomb term on a light wrist: :math:`c/(v_s I)\,dt \gg 2`)
damps instead of exploding, for any non-negative friction, link inertia and step. Joints whose
friction is mild at the step (:data:`EXPLICIT_FRICTION_LIMIT`) keep the explicit step, which is
then accurate and cheaper (no mass matrix per step).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from wbc.errors import WbcError
from wbc.robot import RobotModel
from wbc.sim.actuation import CommandDelay
from wbc.sim.servos import ServoSpec, build_servo

EXPLICIT_FRICTION_LIMIT = 1.8
"""Largest ``dt (b + c / v_s) / M_jj`` [-] of a joint whose friction is stepped explicitly (the
explicit step is stable below 2); stiffer joints are stepped implicitly."""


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
        servo: the servo model of the acceleration actuation (:mod:`wbc.sim.servos`); None: the
            robot's ``joint_controller``.
        command_delay_steps: the command is applied this many plant steps late
            (:mod:`wbc.sim.actuation`) [-].

    Raises:
        ValueError: the servo is unstable at ``dt``, or the delay is negative.
    """

    def __init__(
        self,
        robot: RobotModel,
        dt: float = 1e-3,
        actuation: str = "acceleration",
        contact: ContactLike | None = None,
        friction: bool = True,
        disturbance=None,
        servo: ServoSpec | None = None,
        command_delay_steps: int = 0,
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
        spec = robot.spec.joint_controller if servo is None else servo
        self.joint_controller = build_servo(self.model, spec, dt)
        self._servo_external = self.joint_controller.uses_external_torque
        self._data_external = self.model.createData()
        if command_delay_steps < 0:
            raise ValueError(f"command_delay_steps must be >= 0, got {command_delay_steps}")
        self._delay = (
            CommandDelay(command_delay_steps, self.model.nv) if command_delay_steps else None
        )
        self.applied_command: np.ndarray | None = None
        """The command the servo (or the torque actuation) applied in the last step."""
        self.tool_frame_id = robot.tool_frame_id
        frame = self.model.frames[self.tool_frame_id]
        self._tool_joint = frame.parentJoint
        # a wrench about the tool origin, tool axes -> about the joint, joint axes (fixed)
        self._wrench_tool_to_joint = frame.placement.toDualActionMatrix()
        self._friction_b = robot.friction_viscous
        self._friction_c = robot.friction_coulomb
        self._friction_vs = robot.friction_smoothing
        self._friction_inv_vs = 1.0 / robot.friction_smoothing
        self._tau_max = np.asarray(robot.tau_max, float)
        self._tau_min = -self._tau_max
        self._has_friction = bool(np.any(self._friction_b > 0) or np.any(self._friction_c > 0))
        self.implicit_friction = self._stiff_friction_joints(robot.q_home)
        self._implicit = bool(np.any(self.implicit_friction))
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        # the tool joint's entry, written in place each contact step (a new pin.Force costs about
        # as much as the ABA it feeds)
        self._fext_tool = self._fext[self._tool_joint]
        self.state: PlantState | None = None
        self._step_index = 0

    @property
    def dt(self) -> float:
        """Integration step [s]."""
        return self._dt

    @property
    def command_delay_steps(self) -> int:
        """How many plant steps late a command is applied [-]."""
        return 0 if self._delay is None else self._delay.steps

    @property
    def t(self) -> float:
        """Current time [s]."""
        return self.state.t if self.state else 0.0

    def reset(
        self,
        q0: np.ndarray,
        v0: np.ndarray | None = None,
        seed: int | None = None,
        evaluate_contact: bool = True,
    ):
        """Start at ``q0`` [rad] (and ``v0`` [rad/s]); ``seed`` seeds the contact/sensor noise.

        ``evaluate_contact=False`` leaves the initial state's contact unevaluated (no load, as in
        free space; the first step evaluates it): a check of the set-up that does not load the
        compiled contact law.
        """
        q0 = np.asarray(q0, float)
        if q0.shape != (self.model.nq,):
            raise WbcError(f"q0 needs shape ({self.model.nq},), got {q0.shape}")
        v0 = np.zeros(self.model.nv) if v0 is None else np.asarray(v0, float)
        self.implicit_friction = self._stiff_friction_joints(q0)
        self._implicit = bool(np.any(self.implicit_friction))
        self.joint_controller.reset(q0, v0)
        if self._delay is not None:
            self._delay.reset(self._hold_command(q0, v0))
        self.applied_command = None
        self._step_index = 0
        self.state = PlantState(0.0, q0.copy(), v0.copy(), np.zeros(self.model.nv),
                                np.zeros(self.model.nv))  # fmt: skip
        if evaluate_contact:
            self.state = self._contact_state(self.state)
        return self.state

    def _hold_command(self, q0: np.ndarray, v0: np.ndarray) -> np.ndarray:
        """What a delayed actuation applies before the first command [rad/s^2 or N m].

        No acceleration, or the torque that holds the initial state, ``RNEA(q0, v0, 0)``.
        """
        if self.actuation == "acceleration":
            return np.zeros(self.model.nv)
        return np.array(pin.rnea(self.model, self._data_external, q0, v0, np.zeros(self.model.nv)))

    def external_torque(self, st: PlantState) -> np.ndarray | None:
        """The contact's joint torque ``J^T F`` [N m] at the state ``st`` (None without load).

        What a torque-sensing arm measures of the contact: the wrench on the tool, carried to its
        parent joint, through that joint's local Jacobian (the torque ABA applies for it).
        """
        if st.contact is None or not np.any(st.wrench_contact_tool):
            return None
        f_joint = self._wrench_tool_to_joint @ st.wrench_contact_tool
        J = pin.computeJointJacobian(self.model, self._data_external, st.q, self._tool_joint)
        return J.T @ f_joint

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """Joint friction ``-(b v + c tanh(v / v_s))`` [N m]."""
        return -(self._friction_b * v + self._friction_c * np.tanh(v / self._friction_vs))

    def _stiff_friction_joints(self, q: np.ndarray) -> np.ndarray:
        """Joints whose friction is too stiff for an explicit step at ``q`` (taken implicitly).

        The friction's steepest slope ``b + c / v_s`` [N m s/rad] over the joint's own inertia
        ``M_jj`` [kg m^2], times ``dt``, is the explicit Euler factor of that joint's friction
        mode: the explicit step is stable below 2. Joints above :data:`EXPLICIT_FRICTION_LIMIT`
        are integrated implicitly; the others keep the explicit step.
        """
        if not self._has_friction:
            return np.zeros(self.model.nv, dtype=bool)
        M = pin.crba(self.model, self.model.createData(), q)
        steepest = self._friction_b + self._friction_c * self._friction_inv_vs
        return self._dt * steepest / np.diag(M) > EXPLICIT_FRICTION_LIMIT

    def _friction(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The friction torque ``f(v)`` [N m] and its secant damping ``D = -f(v) / v >= 0``.

        ``D = b + c tanh(v / v_s) / v`` (``b + c / v_s`` at rest) makes ``f(v) = -D v`` exact at
        the current velocity; taken at the next velocity, ``-D v_{k+1}``, it is a damper
        integrated implicitly, which can slow a joint to rest but never reverse it.
        """
        x = v / self._friction_vs
        th = np.tanh(x)
        torque = -(self._friction_b * v + self._friction_c * th)
        ratio = np.ones_like(x)  # tanh(x) / x, 1 at x = 0
        moving = np.abs(x) > 1e-8
        ratio[moving] = th[moving] / x[moving]
        slope = self._friction_b + self._friction_c * self._friction_inv_vs * ratio
        return torque, np.where(self.implicit_friction, slope, 0.0)

    def _contact_state(self, st: PlantState) -> PlantState:
        """Evaluate the contact at the state ``st`` (fills the true contact quantities)."""
        if self.contact is None:
            return st
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, st.q, st.v)
        oMf = pin.updateFramePlacement(model, data, self.tool_frame_id)
        vel = pin.getFrameVelocity(model, data, self.tool_frame_id, pin.ReferenceFrame.LOCAL).vector
        R = oMf.rotation
        dot = np.dot  # R @ x is the same gemv, behind a slower dispatch
        res = self.contact.compute(st.t, R, oMf.translation, dot(R, vel[:3]), dot(R, vel[3:]))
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
        if self._delay is not None:
            command = self._delay.push(command)
        self.applied_command = command
        if self.actuation == "acceleration":
            if self._servo_external:
                tau = self.joint_controller.torque(q, v, command, self.external_torque(st))
            else:
                tau = self.joint_controller.torque(q, v, command)
        else:
            tau = command
        # the limits are finite or inf: min(max(.)) is np.clip's value, without its dispatch
        tau = np.minimum(np.maximum(tau, self._tau_min), self._tau_max)
        slope = None
        if self.friction and self._implicit:
            friction, slope = self._friction(v)
            total = tau + friction
        elif self.friction:
            total = tau + self.friction_torque(v)
        else:
            total = tau.copy()
        if self.disturbance is not None:
            total += self.disturbance(st.t)
        if st.contact is not None and np.count_nonzero(st.wrench_contact_tool):  # any(), sooner
            # only the tool's joint is loaded, and _fext is read by this call alone: the next
            # contact step overwrites the entry, a step without contact does not pass _fext
            self._fext_tool.vector = np.dot(self._wrench_tool_to_joint, st.wrench_contact_tool)
            a = pin.aba(self.model, self.data, q, v, total, self._fext)
        else:
            a = pin.aba(self.model, self.data, q, v, total)
        a = np.array(a)
        if slope is not None:  # implicit friction: (M + dt D) a = M a_explicit
            M = pin.crba(self.model, self.data, q)
            M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
            K = M.copy()
            K.flat[:: self.model.nv + 1] += self._dt * slope
            a = np.linalg.solve(K, M @ a)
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
