"""The simulated world behind one interface with the contract of a Gymnasium environment.

:class:`Simulator` owns the plant (rigid-body dynamics, the arm's joint controller, friction,
disturbances), the contact with the surface and its obstacles, the force/torque sensor and the
cell's safety limits. ``reset(seed)`` returns the first :class:`Observation`; ``step(command)``
advances one *control period* (every plant substep, the sensor's filtering, sampling and delay,
the safety checks) and returns the next one. What the controller may read is the observation
(time, measured joints, the sensor's wrench in the tool frame); the truth (the contact wrench,
the normal force, the penetration) is :attr:`Simulator.truth`, read by the recorder and the
metrics only. A safety stop is a typed :class:`~wbc.core.stop.Stop` carried by the observation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError

from wbc.core.errors import WbcError, placed
from wbc.core.spec import validation_error
from wbc.core.stop import Stop, StopKind
from wbc.core.timeseries import Column
from wbc.core.timing import control_period, plant_steps_per_period
from wbc.model.robot import RobotModel
from wbc.model.tool_shape import ToolShapeSpec
from wbc.sim.contact import ContactModel
from wbc.sim.plant import JointDisturbance, PeriodStop, Plant
from wbc.sim.sensor import ForceTorqueSensor, wrench_transform_matrix

_AXES = ("fx", "fy", "fz", "tx", "ty", "tz")

DIVERGENCE_FACTOR = 10.0
"""A joint faster than this many times its velocity limit (100 rad/s without one) means the
integration diverged: the run stops with a named reason instead of computing garbage."""

SIMULATOR_COLUMNS = (
    Column("force_n", "N", "true normal contact force (0 in free space)"),
    *(
        Column(f"true_{k}", "N" if k[0] == "f" else "N m", "true contact wrench, tool frame")
        for k in _AXES
    ),
    *(
        Column(f"wrench_{k}", "N" if k[0] == "f" else "N m", "measured wrench, tool frame")
        for k in _AXES
    ),
    Column(
        "plant_step_us",
        "us",
        "mean cost of one plant step (dynamics, contact, sensor) of the control period that "
        "ended at this tick (NaN at the first tick)",
    ),
)
"""The columns the simulator writes (truth about the tool's origin, measurement as read)."""


@dataclass(frozen=True)
class Observation:
    """What the controller may read at a control tick.

    Attributes:
        t: time of the tick [s].
        q: measured joint positions (nq,) [rad].
        v: measured joint velocities (nv,) [rad/s].
        wrench_in_tool: the sensor's wrench exerted on the tool, tool frame [N, N m].
        stop: the safety stop that ended the run at this observation, or None.
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    wrench_in_tool: np.ndarray
    stop: Stop | None = None

    @property
    def stopped(self) -> bool:
        """Whether the run must end here."""
        return self.stop is not None


@dataclass(frozen=True)
class Truth:
    """The world as it is, which no controller can read.

    Attributes:
        wrench_in_tool: true contact wrench on the tool, tool frame [N, N m].
        force_normal: true normal contact force [N] (0 in free space).
        penetration_max: deepest penetration of the tool into the surface [m] (<= 0: no
            contact).
    """

    wrench_in_tool: np.ndarray
    force_normal: float
    penetration_max: float


class Simulator:
    """The plant, the contact, the sensor and the safety limits, stepped a control period at once.

    Args:
        robot: the plant's robot model (the controller may hold a perturbed one).
        plant: the scenario's ``plant`` section (:class:`wbc.runs.scenario.PlantSpec`).
        control_rate_hz: the controller's rate [Hz]; a whole number of plant steps per period.
        actuation: ``acceleration`` (the arm's joint controller tracks a commanded acceleration)
            or ``torque``.
        q0: initial configuration [rad].
        seed: default seed of :meth:`reset` (sensor noise) and of the disturbance's phases.

    Raises:
        ScenarioError: a tool shape or a surface that cannot be built (the place is named).
    """

    def __init__(
        self,
        robot: RobotModel,
        plant,
        control_rate_hz: float,
        actuation: str,
        q0: np.ndarray,
        seed: int = 0,
    ):
        self.robot = robot
        self.spec = plant
        self.seed = seed
        self.q0 = np.array(q0, float)
        self._dt = control_period(control_rate_hz)
        self.steps_per_tick = plant_steps_per_period(control_rate_hz, plant.dt)
        self.contact = self._build_contact()
        plant_class: type = Plant
        if plant.engine == "mujoco":  # the optional extra, imported only when asked for
            from wbc.sim.mujoco_plant import MujocoPlant

            plant_class = MujocoPlant
        try:
            self.plant = plant_class(
                robot,
                dt=plant.dt,
                actuation=actuation,
                contact=self.contact,
                friction=plant.friction,
                disturbance=self._build_disturbance(),
                servo=plant.servo,
                command_delay_steps=plant.command_delay.plant_steps(self.steps_per_tick),
                command_timing=plant.command_delay.timing(self.steps_per_tick, plant.dt),
            )
        except ValueError as exc:  # the servo's gains at this step
            if plant.servo is not None:
                raise placed("", "plant.servo", exc) from exc
            raise placed(str(robot.source), "joint_controller", exc) from exc
        # far beyond any limit a real joint reaches: the integration has diverged [rad/s]
        v_max = np.where(np.isfinite(robot.v_max) & (robot.v_max > 0), robot.v_max, 100.0)
        self._v_diverged = DIVERGENCE_FACTOR * v_max
        try:
            self.sensor = ForceTorqueSensor(plant.sensor, plant.dt, control_rate_hz)
        except ValueError as exc:
            raise placed("", "plant.sensor", exc) from exc
        R, p = robot.tool_in_sensor()  # fixed: the tool is mounted on the sensor
        self._wrench_tool_to_sensor = wrench_transform_matrix(R, p)
        self._wrench_sensor_to_tool = wrench_transform_matrix(R.T, -R.T @ p)
        core = self.plant.core
        core.set_sensor(self.sensor.alpha, np.ascontiguousarray(self._wrench_tool_to_sensor))
        safety, inf = plant.safety, float("inf")  # the force limits apply with a contact only
        contact = self.contact is not None
        core.set_safety(
            float(safety.max_normal_force) if contact else inf,
            float(safety.max_lateral_force) if contact else inf,
        )
        core.set_divergence_speeds(np.ascontiguousarray(self._v_diverged, dtype=float))
        self._ticks = 0
        self._step_us = float("nan")
        self._last: Observation | None = None

    def _build_contact(self) -> ContactModel | None:
        spec = self.spec
        if spec.surface is None:
            return None
        try:
            shape = ToolShapeSpec.model_validate(self.robot.spec.tool.shape)
        except ValidationError as exc:
            raise validation_error(exc, str(self.robot.source), "tool.shape") from exc
        try:
            return ContactModel(spec.surface, shape, spec.obstacles)
        except ValueError as exc:
            raise placed("", "plant.surface", exc) from exc

    def _build_disturbance(self) -> JointDisturbance | None:
        d = self.spec.disturbance
        amp = np.broadcast_to(np.asarray(d.amplitude, float), (self.robot.nv,)).copy()
        if not np.any(amp):
            return None
        phase = np.random.default_rng(self.seed).uniform(0, 2 * np.pi, amp.size)
        return JointDisturbance(amp, 2 * np.pi * d.frequency, phase)

    @property
    def dt(self) -> float:
        """The control period [s]: the time one :meth:`step` advances."""
        return self._dt

    @property
    def t(self) -> float:
        """Time of the plant [s]."""
        return self.plant.t

    @property
    def truth(self) -> Truth:
        """The true contact quantities of the current state."""
        st = self.plant.state
        pen = st.contact.penetration if st.contact is not None else None
        depth = float(np.max(pen)) if pen is not None and len(pen) else 0.0
        return Truth(st.wrench_contact_tool, st.force_normal, depth)

    @property
    def step_us(self) -> float:
        """Mean cost [us] of one plant step in the last control period (NaN before one)."""
        return self._step_us

    @property
    def last_observation(self) -> Observation | None:
        """The observation returned by the last :meth:`reset` or :meth:`step`."""
        return self._last

    def reset(self, seed: int | None = None, evaluate_contact: bool = True) -> Observation:
        """Back to the initial state at rest; ``seed`` (default: the scenario's) seeds the noise.

        ``evaluate_contact=False``: the initial contact is not evaluated
        (:meth:`~wbc.sim.plant.Plant.reset`), the sensor starts from no load.
        """
        seed = self.seed if seed is None else seed
        self.plant.reset(self.q0, seed=seed, evaluate_contact=evaluate_contact)
        self.sensor.reset(seed=seed, initial_wrench=self._wrench_in_sensor())
        self.plant.core.reset_sensor(np.ascontiguousarray(self.sensor.filtered))
        self._ticks = 0
        self._step_us = float("nan")
        return self._observe(None)

    def step(self, command: np.ndarray) -> Observation:
        """Hold ``command`` over one control period; the observation at its end.

        Args:
            command: joint accelerations [rad/s^2] or torques [N m] (nv,), per the actuation.

        Returns:
            The next observation; its ``stop`` is set when a safety limit was crossed, the plant
            refused the command or its state diverged (the period ends there).
        """
        if self._last is None:
            raise WbcError("Simulator.step called before reset()")
        if self._last.stop is not None:
            return self._last
        plant, sensor = self.plant, self.sensor
        t0 = time.perf_counter_ns()
        try:
            command = plant.check_command(command)  # held over the period: checked once
            steps, stop, value, joint = plant.run(
                command, self.steps_per_tick, with_sensor=True, check_safety=True
            )
        except (WbcError, ValueError, RuntimeError) as exc:
            return self._observe(Stop(StopKind.PLANT, plant.t, f"plant: {exc}"))
        core = plant.core
        sensor.advance_filtered(core.sensor_filtered, core.sensor_input, steps)
        if stop in (PeriodStop.NORMAL_FORCE, PeriodStop.LATERAL_FORCE):
            return self._observe(self._safety_stop(stop, value))
        self._step_us = (time.perf_counter_ns() - t0) * 1e-3 / self.steps_per_tick
        self._ticks += 1
        if stop == PeriodStop.NON_FINITE_STATE:
            return self._observe(Stop(StopKind.DIVERGED, plant.t, "the plant diverged (NaN state)"))
        if stop == PeriodStop.DIVERGED:
            detail = (
                f"the plant diverged: joint {joint + 1} moves at {value:.3g} rad/s, more than "
                f"{DIVERGENCE_FACTOR:g}x its velocity limit"
            )
            return self._observe(
                Stop(StopKind.DIVERGED, plant.t, detail, value, float(self._v_diverged[joint]))
            )
        return self._observe(None)

    def _observe(self, stop: Stop | None) -> Observation:
        """The sensor's wrench in the tool frame and the joints, at the current tick."""
        st = self.plant.state
        wrench_tool = self._wrench_sensor_to_tool @ self.sensor.measurement
        self._last = Observation(self._ticks * self._dt, st.q, st.v, wrench_tool, stop)
        return self._last

    def _wrench_in_sensor(self) -> np.ndarray:
        """The true contact wrench of the plant's state, in the sensor frame."""
        return self._wrench_tool_to_sensor @ self.plant.state.wrench_contact_tool

    def _safety_stop(self, stop: PeriodStop, value: float) -> Stop:
        """The typed stop of a safety limit the compiled plant saw crossed at its last step."""
        lim, t = self.spec.safety, self.plant.t
        if stop == PeriodStop.NORMAL_FORCE:
            limit = lim.max_normal_force
            return Stop(
                StopKind.NORMAL_FORCE,
                t,
                f"normal force {value:.1f} N above the limit {limit:g} N",
                value,
                limit,
            )
        limit = lim.max_lateral_force
        return Stop(
            StopKind.LATERAL_FORCE,
            t,
            f"lateral force {value:.1f} N above the limit {limit:g} N",
            value,
            limit,
        )

    # -- the columns it writes -----------------------------------------------------------------
    def columns(self) -> list[Column]:
        """Truth and measurement at the tick, and the cost of the period that led to it."""
        return list(SIMULATOR_COLUMNS) + self.sensor.columns()  # sensor_fault with faults

    def write_columns(self, row: np.ndarray) -> None:
        """The truth of the current state, the last observation's wrench, the period's cost."""
        st, last = self.plant.state, self._last
        if st is None or last is None:
            raise RuntimeError("write_columns needs a step (after reset())")
        row[0] = st.force_normal
        row[1:7] = st.wrench_contact_tool
        row[7:13] = last.wrench_in_tool
        row[13] = self._step_us
        self.sensor.write_columns(row[len(SIMULATOR_COLUMNS) :])
