"""Checks of a new robot: the plant's stability margin and the free-space circle per solver.

The circle check runs the bundled :data:`CIRCLE_SCENARIO` as a user runs it (``wbc run
free_space_circle --set robot=FILE``), over its full length by default, and judges each run as
``wbc run`` does (a safety stop, a degraded task) and by the tool position error against
:func:`tolerance`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.control.references import CircleSpec
from wbc.core.errors import WbcError
from wbc.model.robot import RobotModel
from wbc.runs.runner import run
from wbc.runs.scenario import ScenarioSpec, load_scenario
from wbc.sim.joint_controller import servo_spectral_radius
from wbc.sim.plant import Plant
from wbc.solvers import SOLVERS

CIRCLE_SCENARIO = "free_space_circle"
"""The bundled scenario the new robot runs: a horizontal circle from home (its stack is
``tasks/free_space.yaml``)."""


@dataclass(frozen=True)
class Stability:
    """The plant's margins at its step for the servo and friction of a robot.

    Attributes:
        dt: the plant step [s].
        servo_radius: spectral radius of the servo's error loop [-] (stable below 1).
        implicit_joints: joints whose friction the plant steps implicitly.
    """

    dt: float
    servo_radius: float
    implicit_joints: list[str]

    @property
    def stable(self) -> bool:
        """Whether the servo's discrete loop is stable (friction is, stepped either way)."""
        return self.servo_radius < 1.0


TOLERANCE_PERIODS = 2.0
"""The largest tool position error of a circle run that passes, in control periods of the
reference's travel along the circle [-] (:func:`tolerance`)."""


def plant_step() -> float:
    """The plant step of :data:`CIRCLE_SCENARIO` [s]."""
    return float(load_scenario(CIRCLE_SCENARIO).spec.plant.dt)


def _circle_of(spec: ScenarioSpec) -> CircleSpec:
    """The ``path`` reference of :data:`CIRCLE_SCENARIO`, a circle."""
    path = spec.references["path"]
    if not isinstance(path, CircleSpec):
        raise WbcError(f"{CIRCLE_SCENARIO}: its 'path' reference is not a circle")
    return path


def circle_radius() -> float:
    """The radius of :data:`CIRCLE_SCENARIO`'s circle [m] (the home must allow it)."""
    return float(_circle_of(load_scenario(CIRCLE_SCENARIO).spec).radius)


def circle_duration() -> float:
    """The full length of :data:`CIRCLE_SCENARIO` [s]: what ``wbc run`` runs."""
    return float(load_scenario(CIRCLE_SCENARIO).spec.duration)


def tolerance() -> float:
    r"""The largest tool position error of a circle run that passes [m].

    :data:`TOLERANCE_PERIODS` control periods of the reference's travel,
    :math:`n\,r\,\omega\,T_s` with :math:`\omega = 2\pi/T`: for the bundled circle
    (80 mm, 10 s, 50 Hz) 2 x 1.005 mm = 2.01 mm. A controller sampling at :math:`T_s` that
    keeps up with the reference lags it by about one period's travel; two leave room for the
    servo's lag under friction, and a run that falls further behind does not keep up.
    """
    spec = load_scenario(CIRCLE_SCENARIO).spec
    path = _circle_of(spec)
    speed = float(path.radius) * 2.0 * np.pi / float(path.period)
    return TOLERANCE_PERIODS * speed / float(spec.controller.rate_hz)


def stability(robot: RobotModel, dt: float) -> Stability:
    """The servo's spectral radius and the joints with implicit friction, on ``robot``'s home.

    Building the plant runs its own checks (the joint controller refuses unstable gains).

    Raises:
        WbcError: the servo's gains are unstable at the step.
    """
    jc = robot.spec.joint_controller
    radius = servo_spectral_radius(jc.kp, jc.kd, dt)
    if not radius < 1.0:
        raise WbcError(
            f"the servo kp = {jc.kp:g} 1/s^2, kd = {jc.kd:g} 1/s is unstable at the plant step "
            f"{dt:g} s (spectral radius {radius:.4f} >= 1)"
        )
    plant = Plant(robot, dt=dt)
    implicit = [n for n, s in zip(robot.joint_names, plant.implicit_friction, strict=True) if s]
    return Stability(dt, radius, implicit)


@dataclass(frozen=True)
class Tracking:
    """One solver's run of the circle.

    Attributes:
        solver: the solver's name.
        duration: simulated time [s].
        rms: RMS of the tool position error over the run [m].
        max: largest tool position error [m].
        stop: the safety stop that ended it, or None.
        degraded: the run's warning that a task stayed beyond its tolerance
            (:func:`wbc.runs.metrics.degraded`), or None.
        angle_max: largest tool orientation error [rad].
        warnings: every warning of the run, as ``wbc run`` prints them.
    """

    solver: str
    duration: float
    rms: float
    max: float
    stop: str | None
    degraded: str | None = None
    angle_max: float = float("nan")
    warnings: tuple[str, ...] = ()

    def failure(self, bound: float) -> str | None:
        """Why the run fails the check with the position ``bound`` [m], or None if it passes."""
        if self.stop is not None:
            return f"stopped: {self.stop}"
        if self.degraded is not None:
            return self.degraded
        if not self.max <= bound:
            return (
                f"the tool position error reached {self.max * 1000:.2f} mm (above "
                f"{bound * 1000:.2f} mm)"
            )
        return None


def circle(
    robot_file: Path, duration: float | None = None, solvers: list[str] | None = None
) -> list[Tracking]:
    """Run the free-space circle on the robot file with each solver.

    Args:
        robot_file: the robot file.
        duration: simulated time [s]; None runs the scenario's full length, as ``wbc run``.
        solvers: the solvers (default: every registered one).

    The errors count from the start (the circle ramps up from rest at home).
    """
    overrides = [f"robot={json.dumps(str(robot_file.resolve()))}", "metrics.tracking_start=0"]
    if duration is not None:
        overrides.append(f"duration={duration!r}")
    scenario = load_scenario(CIRCLE_SCENARIO, overrides)
    out = []
    for solver in solvers or SOLVERS.names():
        record = run(scenario, solver=solver, progress=False)
        c = record.columns
        err = np.sqrt(sum((c[f"tool_{a}"] - c[f"ref_{a}"]) ** 2 for a in "xyz"))
        rms = float(np.sqrt(np.mean(err**2))) if err.size else float("nan")
        biggest = float(np.max(err)) if err.size else float("nan")
        warnings = tuple(record.metrics.get("warnings", []))
        degraded = next((w for w in warnings if w.startswith("degraded:")), None)
        out.append(Tracking(solver, float(record.metrics["duration_s"]), rms, biggest,
                            record.stop_reason, degraded, _angle_max(c), warnings))  # fmt: skip
    return out


def _angle_max(c) -> float:
    """The largest angle between the tool's and the reference's orientations [rad]."""
    if c["t"].size == 0:
        return float("nan")
    worst = 0.0
    for k in range(c["t"].size):
        tool = pin.rpy.rpyToMatrix(*(float(c[f"tool_{a}"][k]) for a in ("roll", "pitch", "yaw")))
        ref = pin.rpy.rpyToMatrix(*(float(c[f"ref_{a}"][k]) for a in ("roll", "pitch", "yaw")))
        worst = max(worst, float(np.linalg.norm(pin.log3(ref.T @ tool))))
    return worst
