"""Checks of a new robot: the plant's stability margin and the free-space circle per solver."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wbc.errors import WbcError
from wbc.robot import RobotModel
from wbc.runner import run
from wbc.scenario import load_scenario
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


def plant_step() -> float:
    """The plant step of :data:`CIRCLE_SCENARIO` [s]."""
    return float(load_scenario(CIRCLE_SCENARIO).spec.plant.dt)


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
    """

    solver: str
    duration: float
    rms: float
    max: float
    stop: str | None


def circle(robot_file: Path, duration: float, solvers: list[str] | None = None) -> list[Tracking]:
    """Run the free-space circle on the robot file for ``duration`` [s] with each solver.

    The errors count from the start (the circle ramps up from rest at home).
    """
    overrides = [
        f"robot={json.dumps(str(robot_file.resolve()))}",
        f"duration={duration!r}",
        "metrics.tracking_start=0",
    ]
    scenario = load_scenario(CIRCLE_SCENARIO, overrides)
    out = []
    for solver in solvers or SOLVERS.names():
        record = run(scenario, solver=solver, progress=False)
        c = record.columns
        err = np.sqrt(sum((c[f"tool_{a}"] - c[f"ref_{a}"]) ** 2 for a in "xyz"))
        rms = float(np.sqrt(np.mean(err**2))) if err.size else float("nan")
        biggest = float(np.max(err)) if err.size else float("nan")
        out.append(Tracking(solver, float(record.metrics["duration_s"]), rms, biggest,
                            record.stop_reason))  # fmt: skip
    return out
