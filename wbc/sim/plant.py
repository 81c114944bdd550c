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

Implementation: the steps run in compiled C++ (``src/plant.cpp``, ``wbc._core.PlantCore``), a
whole control period per call (:meth:`Plant.run`): the servo (:mod:`wbc.model.servos`), the
command delay, friction, the disturbance, the contact (:mod:`wbc.sim.contact`), Pinocchio's
``aba`` and the integration, and, for the simulator, the sensor's filter and the safety limits.
This class configures it from the robot and the scenario and reads its state back. A contact
model written in Python (any object with :meth:`ContactLike.compute`) is called back at every
step: the slower path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from wbc._core import PeriodStop, PlantCore, Servo
from wbc.core.errors import WbcError
from wbc.model.robot import RobotModel
from wbc.model.servos import ServoSpec, build_servo
from wbc.sim.actuation import CommandLink, CommandTiming
from wbc.sim.contact import ContactModel

__all__ = ["EXPLICIT_FRICTION_LIMIT", "JointDisturbance", "PeriodStop", "Plant", "PlantState"]

EXPLICIT_FRICTION_LIMIT = 1.8
"""Largest ``dt (b + c / v_s) / M_jj`` [-] of a joint whose friction is stepped explicitly (the
explicit step is stable below 2); stiffer joints are stepped implicitly."""


def _joint_values(values, nv: int) -> np.ndarray:
    """One float64 per joint (a scalar is broadcast), C-contiguous, for the compiled plant."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=float), (nv,)))


class ContactLike(Protocol):
    """What the plant needs of a contact model (see :mod:`wbc.sim.contact`)."""

    def compute(self, t, R_tool_to_world, p_tool_in_world, v_tool_origin_world, w_tool_world):
        """Contact result with ``wrench_tool``, ``force_normal`` and ``elastic_energy``."""


@dataclass(frozen=True)
class JointDisturbance:
    """A torque ``amplitude sin(omega t + phase)`` on each joint [N m].

    Attributes:
        amplitude: (nv,) [N m]; omega: [rad/s]; phase: (nv,) [rad].
    """

    amplitude: np.ndarray
    omega: float
    phase: np.ndarray

    def torque(self, t: float) -> np.ndarray:
        """The disturbance at time ``t`` [s] [N m] (the plant applies it at each step's start)."""
        return self.amplitude * np.sin(self.omega * t + self.phase)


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


class PlantBase:
    """What every plant engine shares (:class:`Plant`, :class:`wbc.sim.mujoco_plant.MujocoPlant`).

    The arguments' checks, the servo built from the robot's ``joint_controller`` (or ``servo``),
    the step, the time and the delay, and the check of a command; an engine adds ``reset``,
    ``run`` (a checked command held over plant steps) and the state it reads back. The arguments
    are those of :class:`Plant`.

    Raises:
        WbcError: ``dt`` not positive, or an unknown ``actuation``.
        ValueError: the servo is unstable at ``dt``, or the delay is negative.
    """

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        actuation: str,
        contact: ContactLike | None,
        friction: bool,
        disturbance: JointDisturbance | None,
        servo: ServoSpec | None,
        command_delay_steps: int,
    ):
        if dt <= 0:
            raise WbcError(f"plant dt must be > 0 s, got {dt}")
        if actuation not in ("acceleration", "torque"):
            raise WbcError(f"actuation must be 'acceleration' or 'torque', got {actuation!r}")
        if command_delay_steps < 0:
            raise ValueError(f"command_delay_steps must be >= 0, got {command_delay_steps}")
        self.robot = robot
        self.model = robot.model
        self._dt = float(dt)
        self.actuation = actuation
        self.contact = contact
        self.friction = friction
        self.disturbance = disturbance
        spec = robot.spec.joint_controller if servo is None else servo
        self.joint_controller = build_servo(self.model, spec, dt)
        self._delay_steps = int(command_delay_steps)
        self.state: PlantState | None = None

    @property
    def dt(self) -> float:
        """Integration step [s]."""
        return self._dt

    @property
    def command_delay_steps(self) -> int:
        """How many plant steps late a command is applied [-]."""
        return self._delay_steps

    @property
    def t(self) -> float:
        """Current time [s]."""
        return self.state.t if self.state else 0.0

    def check_command(self, command: np.ndarray) -> np.ndarray:
        """The command as a float array of one value per joint, all finite; else WbcError."""
        if self.state is None:
            raise WbcError("Plant.step called before reset()")
        command = np.asarray(command, float)
        if command.shape != (self.model.nv,):
            raise WbcError(f"command needs shape ({self.model.nv},), got {command.shape}")
        if not np.all(np.isfinite(command)):
            raise WbcError("command contains NaN or inf")
        return np.ascontiguousarray(command)

    def step(self, command: np.ndarray) -> PlantState:
        """Advance one step with the command held (acceleration [rad/s^2] or torque [N m])."""
        self.run(self.check_command(command), 1)
        assert self.state is not None  # run() has just read it
        return self.state

    def run(self, command: np.ndarray, n_steps: int, with_sensor: bool = False,
            check_safety: bool = False) -> tuple:  # fmt: skip
        """Hold a checked command over ``n_steps`` plant steps (each engine's own)."""
        raise NotImplementedError


class Plant(PlantBase):
    """The simulated arm.

    Args:
        robot: the plant's robot model (the controller may hold a perturbed one).
        dt: integration step [s].
        actuation: ``acceleration`` (the joint controller tracks a commanded acceleration) or
            ``torque`` (the command is the joint torque).
        contact: optional contact model; None means free space.
        friction: apply the robot's joint friction.
        disturbance: optional joint torque disturbance (:class:`JointDisturbance`).
        servo: the servo model of the acceleration actuation (:mod:`wbc.model.servos`); None: the
            robot's ``joint_controller``.
        command_delay_steps: the command is applied this many plant steps late
            (:mod:`wbc.sim.actuation`) [-].
        command_timing: a further delay of each period's command, drawn, and its losses
            (:class:`~wbc.sim.actuation.CommandTiming`); a call of :meth:`run` is a period.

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
        disturbance: JointDisturbance | None = None,
        servo: ServoSpec | None = None,
        command_delay_steps: int = 0,
        command_timing: CommandTiming | None = None,
    ):
        super().__init__(
            robot, dt, actuation, contact, friction, disturbance, servo, command_delay_steps
        )
        self.data = robot.model.createData()
        self._link = None if command_timing is None else CommandLink(command_timing)
        self._steps = 0  # plant steps since the reset
        self.tool_frame_id = robot.tool_frame_id
        nv = self.model.nv
        self._friction_b = _joint_values(robot.friction_viscous, nv)
        self._friction_c = _joint_values(robot.friction_coulomb, nv)
        self._friction_vs = _joint_values(robot.friction_smoothing, nv)
        self._friction_inv_vs = 1.0 / self._friction_vs
        self._has_friction = bool(np.any(self._friction_b > 0) or np.any(self._friction_c > 0))
        self.implicit_friction = self._stiff_friction_joints(robot.q_home)

        core = PlantCore(self.model, self.tool_frame_id, self._dt)
        if actuation == "acceleration":
            core.set_servo(*self.joint_controller.compiled_gains())
        else:
            core.set_servo(Servo.TORQUE, 0.0, 0.0, 0.0)
        core.set_friction(friction, self._friction_b, self._friction_c, self._friction_vs)
        core.set_tau_max(_joint_values(robot.tau_max, nv))
        if disturbance is not None:
            core.set_disturbance(
                np.ascontiguousarray(disturbance.amplitude, dtype=float),
                float(disturbance.omega),
                np.ascontiguousarray(disturbance.phase, dtype=float),
            )
        core.set_command_delay(self._delay_steps)
        if isinstance(contact, ContactModel):
            core.set_contact(contact.scene)
        elif contact is not None:
            core.set_contact_function(contact.compute)
        self.core = core

    @property
    def command_link(self) -> CommandLink | None:
        """The jitter and losses of the commands (their draws: ``extra_steps``), or None."""
        return self._link

    @property
    def applied_command(self) -> np.ndarray | None:
        """The command the servo (or the torque actuation) applied in the last step."""
        return self.core.applied_command

    def reset(
        self,
        q0: np.ndarray,
        v0: np.ndarray | None = None,
        seed: int | None = None,
        evaluate_contact: bool = True,
    ):
        """Start at ``q0`` [rad] (and ``v0`` [rad/s]); ``seed`` seeds the contact/sensor noise.

        ``evaluate_contact=False`` leaves the initial state's contact unevaluated (no load, as in
        free space; the first step evaluates it): a check of the set-up that does not evaluate
        the contact.
        """
        q0 = np.asarray(q0, float)
        if q0.shape != (self.model.nq,):
            raise WbcError(f"q0 needs shape ({self.model.nq},), got {q0.shape}")
        v0 = np.zeros(self.model.nv) if v0 is None else np.asarray(v0, float)
        self.implicit_friction = self._stiff_friction_joints(q0)
        self.core.reset(
            np.ascontiguousarray(q0),
            np.ascontiguousarray(v0),
            np.ascontiguousarray(self.implicit_friction & self.friction),
            evaluate_contact,
        )
        self._steps = 0
        if self._link is not None:
            self._link.reset(self._hold_command(q0, v0), seed)
        self.state = self._read_state()
        return self.state

    def _hold_command(self, q0: np.ndarray, v0: np.ndarray) -> np.ndarray:
        """The command entered before the first one arrives (the compiled delay line's too).

        Zero acceleration [rad/s^2], or the torque that holds the state ``(q0, v0)`` [N m].
        """
        nv = self.model.nv
        if self.actuation == "acceleration":
            return np.zeros(nv)
        return pin.rnea(self.model, self.model.createData(), q0, v0, np.zeros(nv))

    def external_torque(self) -> np.ndarray:
        """The contact's joint torque ``J^T F`` [N m] at the current state (zero without load).

        What a torque-sensing arm measures of the contact: the wrench on the tool, carried to its
        parent joint, through that joint's local Jacobian (the torque ABA applies for it).
        """
        return self.core.external_torque()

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

    def run(
        self, command: np.ndarray, n_steps: int, with_sensor: bool = False,
        check_safety: bool = False,
    ) -> tuple[int, PeriodStop, float, int]:  # fmt: skip
        """Hold a checked command (:meth:`check_command`) over ``n_steps`` plant steps.

        With a command link (``command_timing``) the call is one period: its command enters
        the link, and the steps apply the newest command that has arrived.

        Args:
            command: acceleration [rad/s^2] or torque [N m] (nv,), C-contiguous float64.
            n_steps: plant steps [-].
            with_sensor: run the compiled sensor filter at every step (the simulator's).
            check_safety: stop at the first step whose normal or lateral force crosses the
                limits given to the compiled plant, and check the state for divergence at the
                end (the simulator's).

        Returns:
            ``(steps taken, PeriodStop, the value that crossed its limit [N] or [rad/s], the
            joint that diverged or -1)``; the state is :attr:`state` after the last step taken.
            The divergence checks (a non-finite state, a joint beyond its divergence speed)
            run at the end of the period when ``check_safety`` and the speeds were given
            (``core.set_divergence_speeds``).
        """
        try:
            if self._link is None:
                result = self.core.run(command, n_steps, with_sensor, check_safety)
            else:
                result = self._run_linked(self._link, command, n_steps, with_sensor, check_safety)
        finally:
            self.state = self._read_state()
        self._steps += result[0]
        return result

    def _run_linked(
        self,
        link: CommandLink,
        command: np.ndarray,
        n_steps: int,
        with_sensor: bool,
        check_safety: bool,
    ) -> tuple[int, PeriodStop, float, int]:
        """One period through the command link: each run of steps with the command it enters.

        The compiled plant takes the runs one after another (its state, filter and delay line
        carry over, so the steps are those of one call); a stop ends the period there.
        """
        link.send(command, self._steps)
        taken, result = 0, (0, PeriodStop.NONE, 0.0, -1)
        for n, entered in link.segments(self._steps, n_steps):
            result = self.core.run(entered, n, with_sensor, check_safety)
            taken += result[0]
            if result[1] != PeriodStop.NONE or result[0] < n:
                break
        return (taken, *result[1:])

    def _read_state(self) -> PlantState:
        """The compiled plant's state as a :class:`PlantState` (views of fresh blocks)."""
        core = self.core
        block = core.state_block()  # t, q, v, a, tau, wrench, normal force, evaluated
        nq, nv = self.model.nq, self.model.nv
        i_v, i_a, i_tau, i_w = 1 + nq, 1 + nq + nv, 1 + nq + 2 * nv, 1 + nq + 3 * nv
        st = PlantState(
            float(block[0]), block[1:i_v], block[i_v:i_a], block[i_a:i_tau], block[i_tau:i_w]
        )
        if block[-1]:  # the contact was evaluated
            st.wrench_contact_tool = block[i_w : i_w + 6]
            st.force_normal = float(block[i_w + 6])
            if isinstance(self.contact, ContactModel):
                st.contact = self.contact.result(st.t, core.contact_block())
            else:
                st.contact = core.last_contact
        return st

    def energy(self) -> tuple[float, float, float]:
        """``(kinetic, gravitational, contact elastic)`` energy [J] of the current state."""
        st = self.state
        if st is None:
            raise WbcError("Plant.energy called before reset()")
        kin = pin.computeKineticEnergy(self.model, self.data, st.q, st.v)
        pot = pin.computePotentialEnergy(self.model, self.data, st.q)
        el = float(st.contact.elastic_energy) if st.contact is not None else 0.0
        return float(kin), float(pot), el
