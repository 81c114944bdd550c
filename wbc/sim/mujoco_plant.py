r"""The plant on MuJoCo (``plant.engine: mujoco``): a second simulator behind the plant's interface.

:class:`MujocoPlant` is built with the arguments of :class:`wbc.sim.plant.Plant` and gives the
:class:`~wbc.sim.simulator.Simulator` what it reads of a plant: ``reset``, ``check_command``,
``run`` (a control period of steps, with the sensor's filter and the safety limits), ``state``
and the sensor and safety set-up of the compiled plant's ``core``. The simulator, its sensor
model (delay, noise, faults), its observation and its columns are the same for both engines.

The MuJoCo model (:mod:`wbc.sim.mujoco.model`) is the robot read from its URDF by MuJoCo, the
surface and obstacles as geoms, and the contact's stiffness and damping mapped from ``K_e`` (its
docstring gives the mapping and what is refused). The servo (:mod:`wbc.model.servos`) is not a
MuJoCo actuator: its laws are computed torque on an integrated reference, so each MuJoCo step
computes them from *MuJoCo's* mass matrix and bias forces at the step's start and applies the
torque, clipped to the robot's torque limits, through ``qfrc_applied`` (with the disturbance).
The command delay is :class:`wbc.sim.actuation.CommandDelay`.

One plant step is ``mj_step1`` (kinematics, mass matrix, bias forces, collisions at the start
state), the servo's torque, ``mj_step2`` (the constraint forces of that state, MuJoCo's
semi-implicit Euler step). The contact wrench of a step is MuJoCo's contact force of that step,
solved at its start state: the sensor's filter, the safety limits and the truth read it, where
the compiled plant evaluates its penalty law at the step's end state, one plant step later. The
external torque ``J^T F`` that the ``computed_torque`` and ``velocity`` servos feed forward is
that of the previous step's contact. MuJoCo's own reset of a diverged state (``BADQACC``) is a
non-finite state here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wbc._core import PeriodStop, PlantCore
from wbc._core import Servo as CompiledServo
from wbc.core.errors import ScenarioError, WbcError
from wbc.model.robot import RobotModel
from wbc.model.servos import ServoSpec
from wbc.sim.actuation import CommandDelay, CommandTiming
from wbc.sim.contact import ContactModel
from wbc.sim.mujoco.model import ENGINE, build_scene, check_supported, import_mujoco
from wbc.sim.plant import JointDisturbance, PlantBase, PlantState

__all__ = ["MujocoContact", "MujocoPlant"]


@dataclass(frozen=True)
class MujocoContact:
    """The contact of the current state, as MuJoCo solved it.

    Attributes:
        penetration: signed penetration of the face points [m] (> 0 in contact), from the
            tool's pose (the geometry of :class:`~wbc.sim.contact.ContactResult`).
        force_normal: sum of the normal forces at the face points [N].
        wrench_tool: the contact wrench on the tool about its origin, tool axes [N, N m].
        obstacle_touched: one bool per obstacle, in the scenario's order.
    """

    penetration: np.ndarray
    force_normal: float
    wrench_tool: np.ndarray
    obstacle_touched: tuple[bool, ...]


class MujocoPlant(PlantBase):
    """The simulated arm stepped by MuJoCo; the arguments are those of :class:`Plant`.

    Args:
        robot: the plant's robot model.
        dt: integration step [s] (MuJoCo's timestep).
        actuation: ``acceleration`` (the servo tracks a commanded acceleration) or ``torque``.
        contact: the scenario's contact model (what it declares is checked for MuJoCo), or None.
        friction: apply the robot's joint friction (MuJoCo's damping and frictionloss).
        disturbance: optional joint torque disturbance.
        servo: the servo model; None: the robot's ``joint_controller``.
        command_delay_steps: the command is applied this many plant steps late [-].

    Raises:
        ValueError: the servo is unstable at ``dt``, or the delay is negative.
        ScenarioError: a declaration MuJoCo is not given (the field is named), or no mujoco.
    """

    def __init__(
        self,
        robot: RobotModel,
        dt: float = 1e-3,
        actuation: str = "acceleration",
        contact: ContactModel | None = None,
        friction: bool = True,
        disturbance: JointDisturbance | None = None,
        servo: ServoSpec | None = None,
        command_delay_steps: int = 0,
        command_timing: CommandTiming | None = None,
    ):
        if command_timing is not None:  # the jittered link steps the compiled plant's core
            raise ScenarioError(
                "",
                "plant.command_delay",
                f"{ENGINE} takes a fixed command delay only: remove jitter and drop_probability, "
                "or use plant.engine: pinocchio",
            )
        # the Pinocchio model stays the plant's `model` (the controller's side reads it)
        super().__init__(
            robot, dt, actuation, contact, friction, disturbance, servo, command_delay_steps
        )
        check_supported(contact)
        self._mj = import_mujoco()
        if actuation == "acceleration":
            self._servo, self._kp, self._kd, self._gain = self.joint_controller.compiled_gains()
        else:
            self._servo, self._kp, self._kd, self._gain = CompiledServo.TORQUE, 0.0, 0.0, 0.0
        self.scene = build_scene(robot, dt, contact, friction)
        self.mj_model = self.scene.model
        self.mj_data = self._mj.MjData(self.mj_model)
        nv = robot.nv
        self._tau_max = np.broadcast_to(np.asarray(robot.tau_max, float), (nv,)).copy()
        self._delay = CommandDelay(self._delay_steps, nv) if self._delay_steps else None
        self._q_ref, self._v_ref = np.zeros(nv), np.zeros(nv)
        self._tau, self._acc = np.zeros(nv), np.zeros(nv)
        self._applied: np.ndarray | None = None
        # the contact of the last step: world force and torque about the tool origin
        self._force_world, self._torque_world = np.zeros(3), np.zeros(3)
        self._wrench_tool = np.zeros(6)
        self._force_normal = 0.0
        self._world_geoms = np.zeros(0, dtype=int)  # what each contact of the last step touched
        self._evaluated = False
        model = self.mj_model
        self._is_tool_geom = np.zeros(model.ngeom, dtype=bool)
        self._is_tool_geom[self.scene.tool_geoms] = True
        self._tool_body = int(model.site_bodyid[self.scene.tool_site])
        self._tool_root = int(model.body_rootid[self._tool_body])
        # what the compiled plant's core is given by the simulator (see `core`)
        self._alpha, self._to_sensor = 1.0, np.eye(6)
        self._y, self._u = np.zeros(6), np.zeros(6)
        self._max_normal = self._max_lateral = math.inf
        self._v_diverged: np.ndarray | None = None
        self._bad_warnings = 0
        self._steps = 0

    # -- the compiled plant's face that the simulator uses -------------------------------------
    @property
    def core(self) -> MujocoPlant:
        """The sensor, safety and divergence set-up the simulator gives a plant's core."""
        return self

    def set_sensor(self, alpha: float, wrench_tool_to_sensor: np.ndarray) -> None:
        """The sensor filter's gain per step [-] and the (6, 6) map of a tool wrench to it."""
        self._alpha = float(alpha)
        self._to_sensor = np.array(wrench_tool_to_sensor, float).reshape(6, 6)

    def set_safety(self, max_normal_force: float, max_lateral_force: float) -> None:
        """The normal and lateral force limits [N] checked at every step of a checked period."""
        self._max_normal, self._max_lateral = float(max_normal_force), float(max_lateral_force)

    def set_divergence_speeds(self, v_diverged: np.ndarray) -> None:
        """Joint speeds [rad/s] beyond which the state has diverged (checked at a period's end)."""
        self._v_diverged = np.array(v_diverged, float)

    def reset_sensor(self, wrench_in_sensor: np.ndarray) -> None:
        """The sensor filter's state [N, N m], sensor frame."""
        self._y[:] = wrench_in_sensor
        self._u[:] = wrench_in_sensor

    @property
    def sensor_filtered(self) -> np.ndarray:
        """The sensor filter's output [N, N m] (a copy)."""
        return self._y.copy()

    @property
    def sensor_input(self) -> np.ndarray:
        """The wrench the filter took at the last step [N, N m] (a copy)."""
        return self._u.copy()

    # -- the plant's interface -----------------------------------------------------------------
    @property
    def applied_command(self) -> np.ndarray | None:
        """The command the servo (or the torque actuation) applied in the last step."""
        return self._applied

    def reset(
        self,
        q0: np.ndarray,
        v0: np.ndarray | None = None,
        seed: int | None = None,
        evaluate_contact: bool = True,
    ) -> PlantState:
        """Start at ``q0`` [rad] (and ``v0`` [rad/s]); ``seed`` is unused (no noise here).

        ``evaluate_contact=False`` leaves the initial contact unevaluated (no load).
        """
        mj, m, d = self._mj, self.mj_model, self.mj_data
        nv = self.robot.nv
        q0 = np.asarray(q0, float)
        if q0.shape != (nv,):
            raise WbcError(f"q0 needs shape ({nv},), got {q0.shape}")
        v0 = np.zeros(nv) if v0 is None else np.asarray(v0, float)
        mj.mj_resetData(m, d)
        self._steps = 0
        d.qpos[:], d.qvel[:] = q0, v0
        self._q_ref[:], self._v_ref[:] = q0, v0  # the servos start at the measured state
        mj.mj_forward(m, d)
        hold = d.qfrc_bias.copy()  # the torque that holds the state with no acceleration
        if self._delay is not None:
            self._delay.reset(hold if self._servo == CompiledServo.TORQUE else np.zeros(nv))
        self._applied = None
        self._clear_contact()
        if evaluate_contact and self.contact is not None:
            d.qfrc_applied[:] = hold  # the contact the first step meets
            mj.mj_forward(m, d)
            self._read_contact()
            self._evaluated = True
        d.qfrc_applied[:] = 0.0
        self._bad_warnings = int(d.warning[mj.mjtWarning.mjWARN_BADQACC].number)
        self.state = self._read_state()
        return self.state

    def run(
        self, command: np.ndarray, n_steps: int, with_sensor: bool = False,
        check_safety: bool = False,
    ) -> tuple[int, PeriodStop, float, int]:  # fmt: skip
        """Hold a checked command over ``n_steps`` plant steps (as :meth:`Plant.run`).

        Returns:
            ``(steps taken, PeriodStop, the value that crossed its limit [N] or [rad/s], the
            joint that diverged or -1)``; the state is :attr:`state` after the last step taken.
        """
        stop, value, joint, steps = PeriodStop.NONE, 0.0, -1, 0
        try:
            for _ in range(n_steps):
                self._advance(command)
                steps += 1
                w = self._wrench_tool
                if with_sensor:
                    self._u[:] = self._to_sensor @ w
                    PlantCore.low_pass_step(self._y, self._u, self._alpha)
                if not check_safety:
                    continue
                if self._force_normal > self._max_normal:
                    stop, value = PeriodStop.NORMAL_FORCE, self._force_normal
                    break
                lateral = math.hypot(w[0], w[1])
                if lateral > self._max_lateral:
                    stop, value = PeriodStop.LATERAL_FORCE, lateral
                    break
            if check_safety and stop == PeriodStop.NONE and self._v_diverged is not None:
                stop, value, joint = self._divergence()
        finally:
            self.state = self._read_state()
        return steps, stop, value, joint

    def external_torque(self) -> np.ndarray:
        """The contact's joint torque ``J^T F`` [N m] of the last contact (zero without load)."""
        mj, m, d = self._mj, self.mj_model, self.mj_data
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        return self._joint_torque_of_contact()

    # -- one step ------------------------------------------------------------------------------
    def _advance(self, command: np.ndarray) -> None:
        mj, m, d = self._mj, self.mj_model, self.mj_data
        t_start = self._steps * self._dt  # [s] as the compiled plant counts it
        cmd = command if self._delay is None else self._delay.push(command)
        self._applied = cmd
        mj.mj_step1(m, d)
        tau = self._servo_torque(cmd)
        np.clip(tau, -self._tau_max, self._tau_max, out=tau)
        d.qfrc_applied[:] = tau
        if self.disturbance is not None:
            d.qfrc_applied[:] += self.disturbance.torque(t_start)
        mj.mj_step2(m, d)
        self._steps += 1
        self._read_contact()
        self._evaluated = self.contact is not None

    def _servo_torque(self, cmd: np.ndarray) -> np.ndarray:
        """The servo's torque at the step start [N m] (:mod:`wbc.model.servos`); steps its refs."""
        kind, d = self._servo, self.mj_data
        if kind == CompiledServo.TORQUE:
            self._tau[:] = cmd
            return self._tau
        acc = self._acc
        if kind == CompiledServo.VELOCITY:
            np.multiply(self._gain, self._v_ref - d.qvel, out=acc)
            self._v_ref += cmd * self._dt
        else:  # PD, COMPUTED_TORQUE: computed torque on the integrated reference
            acc[:] = cmd + self._kd * (self._v_ref - d.qvel) + self._kp * (self._q_ref - d.qpos)
            self._v_ref += cmd * self._dt
            self._q_ref += self._v_ref * self._dt
        self._mj.mj_mulM(self.mj_model, d, self._tau, acc)
        self._tau += d.qfrc_bias
        if kind != CompiledServo.PD and self._loaded():
            self._tau -= self._joint_torque_of_contact()
        return self._tau

    def _loaded(self) -> bool:
        return self._evaluated and bool(np.any(self._wrench_tool != 0.0))

    def _joint_torque_of_contact(self) -> np.ndarray:
        """``J^T [F; tau]`` [N m] of the last contact wrench (world axes, about the tool)."""
        m, d = self.mj_model, self.mj_data
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        self._mj.mj_jacSite(m, d, jacp, jacr, self.scene.tool_site)
        return jacp.T @ self._force_world + jacr.T @ self._torque_world

    def _clear_contact(self) -> None:
        self._force_world[:] = 0.0
        self._torque_world[:] = 0.0
        self._wrench_tool[:] = 0.0
        self._force_normal = 0.0
        self._world_geoms = np.zeros(0, dtype=int)
        self._evaluated = False

    def _read_contact(self) -> None:
        """The wrench of MuJoCo's contact forces on the tool, about the tool origin.

        MuJoCo sums them itself: ``mj_rnePostConstraint`` gives the external wrench on the
        tool's body (only the tool's geoms touch anything), ``[torque; force]`` in world axes
        about the centre of mass of its tree, carried here to the tool origin.
        """
        mj, m, d, scene = self._mj, self.mj_model, self.mj_data, self.scene
        n = d.ncon
        if n == 0:
            self._clear_contact()
            self._evaluated = self.contact is not None
            return
        con = d.contact
        geom1, geom2 = con.geom[:n, 0], con.geom[:n, 1]
        # MuJoCo orders a pair's geoms by type: the tool's sphere is geom2 against the plane
        # and geom1 against a box
        self._world_geoms = np.where(self._is_tool_geom[geom2], geom1, geom2)
        normal = d.efc_force[con.efc_address[:n]]
        self._force_normal = float(normal[self._world_geoms == scene.surface_geom].sum())
        mj.mj_rnePostConstraint(m, d)
        wrench = d.cfrc_ext[self._tool_body]
        torque_c, force = wrench[:3], wrench[3:]
        site = scene.tool_site
        lever = d.subtree_com[self._tool_root] - d.site_xpos[site]  # the tool origin -> c
        self._force_world[:] = force
        self._torque_world[:] = torque_c + _cross(lever, force)
        R = d.site_xmat[site].reshape(3, 3)
        self._wrench_tool[:3] = R.T @ self._force_world
        self._wrench_tool[3:] = R.T @ self._torque_world

    def _divergence(self) -> tuple[PeriodStop, float, int]:
        """A non-finite state (or MuJoCo's reset of one), or the fastest joint beyond its limit."""
        d = self.mj_data
        bad = int(d.warning[self._mj.mjtWarning.mjWARN_BADQACC].number)
        if bad > self._bad_warnings or not np.all(np.isfinite(d.qpos)):
            self._bad_warnings = bad
            return PeriodStop.NON_FINITE_STATE, 0.0, -1
        ratio = np.abs(d.qvel) / self._v_diverged
        if np.any(np.isnan(ratio)):
            return PeriodStop.NONE, 0.0, -1
        joint = int(np.argmax(ratio))
        if ratio[joint] > 1.0:
            return PeriodStop.DIVERGED, float(abs(d.qvel[joint])), joint
        return PeriodStop.NONE, 0.0, -1

    # -- reading -------------------------------------------------------------------------------
    def _read_state(self) -> PlantState:
        d = self.mj_data
        st = PlantState(
            self._steps * self._dt, d.qpos.copy(), d.qvel.copy(), d.qacc.copy(), self._tau.copy()
        )
        if self._evaluated:
            st.wrench_contact_tool = self._wrench_tool.copy()
            st.force_normal = self._force_normal
            touched = tuple(bool(np.any(self._world_geoms == g)) for g in self.scene.obstacle_geoms)
            st.contact = MujocoContact(
                self._penetration(), self._force_normal, st.wrench_contact_tool, touched
            )
        return st

    def _penetration(self) -> np.ndarray:
        """Signed depth of the face points below the surface plane [m], at the current pose."""
        mj, m, d, scene = self._mj, self.mj_model, self.mj_data, self.scene
        mj.mj_kinematics(m, d)
        site = scene.tool_site
        R, p = d.site_xmat[site].reshape(3, 3), d.site_xpos[site]
        points = scene.face_in_tool @ R.T + p
        normal = scene.R_surface_to_world[:, 2]
        return -(points - scene.p_surface_in_world) @ normal


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors (NumPy's cross costs more than the step it is in)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
