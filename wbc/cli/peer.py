"""Cost of a peer's control tick (Pink's differential IK) on our robot model and state.

The comparison is made in the same process, on the same Pinocchio model (fingers locked for the
panda, same tool frame) and the same configuration as our controller's tick, and is meant to be
read as ratios: the machine is noisy, absolute microseconds are not. The peer's tick is what it
does from a measured configuration to a command:

1. ``pink.Configuration(model, data, q)``: joint Jacobians and frame placements (Pink's
   forward kinematics; our tick's counterpart is the snapshot);
2. ``pink.solve_ik``: limit check, QP build and solve, returning a joint velocity [rad/s].

Pink's problem is its own usual arm setup: a ``FrameTask`` on the tool frame (position and
orientation cost 1.0, Levenberg-Marquardt damping 1.0), a ``PostureTask`` (cost 1e-3) and its
default limits, the configuration limit (gain 0.5) and the velocity limit, set to our robot's
position and velocity limits. The targets are set once from the home pose, offset by
:data:`TARGET_OFFSET` and :data:`TARGET_ROTATION` so that the QP is not trivial.

One ``pinocchio.aba`` on the same model and state is timed alongside, the plant's reference
cost. The parts are timed round-robin (one sample of each per round) so that a slow stretch of
the machine weighs on all of them alike. Nothing here is asserted on speed in the tests.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.core.errors import WbcError
from wbc.model.robot import RobotModel

#: offset of the tool target from the home pose, in the world frame [m]; small enough that the
#: first step saturates no velocity limit (the QP is not trivial, its limits inactive)
TARGET_OFFSET = np.array([0.005, 0.003, -0.004])
#: rotation of the tool target from the home pose, about world X [rad]
TARGET_ROTATION = 0.01
#: ticks timed before the measured ones (workspaces, caches), excluded from the statistics
WARMUP_TICKS = 20


def _import_pink() -> Any:
    try:
        import pink
    except ImportError:
        raise WbcError(
            "the peer benchmark needs Pink (distribution pin-pink): pip install 'wbc[bench]'"
        ) from None
    return pink


def _check_backend(backend: str) -> None:
    import qpsolvers

    if backend not in qpsolvers.available_solvers:
        raise WbcError(
            f"QP backend {backend!r} is not installed for Pink (qpsolvers); "
            f"pip install 'qpsolvers[{backend}]' (available: "
            f"{', '.join(sorted(qpsolvers.available_solvers)) or 'none'})"
        )


@dataclass
class PinkProblem:
    """Pink's IK problem on a copy of our robot model: tasks, limits and one tick.

    Attributes:
        model: copy of the robot's Pinocchio model (Pink caches its limits on the model, so the
            robot's own model is left untouched), with the robot's position and velocity limits.
        data: the data Pink's configurations work in (reused, not copied, at each tick, as our
            controller reuses its own).
        frame_task: the tool pose task.
        tasks: ``[frame_task, posture_task]``.
        limits: configuration limit then velocity limit.
        dt: control period [s] (Pink turns the velocity limit into a displacement bound with it
            and returns displacement / dt).
    """

    model: pin.Model
    data: pin.Data
    frame_task: Any
    tasks: list[Any]
    limits: list[Any]
    dt: float
    _pink: Any = field(repr=False, default=None)

    def configuration(self, q: np.ndarray) -> Any:
        """Pink's configuration at ``q`` [rad] (runs its forward kinematics into ``data``)."""
        return self._pink.Configuration(self.model, self.data, q, copy_data=False)

    def tick(self, q: np.ndarray, backend: str) -> np.ndarray:
        """Pink's whole control tick from a configuration ``q`` [rad].

        Args:
            q: measured configuration (nq,) [rad].
            backend: qpsolvers backend name, e.g. ``daqp``.

        Returns:
            The commanded joint velocity (nv,) [rad/s].
        """
        configuration = self.configuration(q)
        return self._pink.solve_ik(
            configuration, self.tasks, self.dt, solver=backend, limits=self.limits
        )

    def frame_error(self, q: np.ndarray) -> np.ndarray:
        """Pink's tool pose error at ``q``: (6,) [m, rad], zero on the target."""
        return self.frame_task.compute_error(self.configuration(q))


def pink_problem(robot: RobotModel, dt: float = 0.02) -> PinkProblem:
    """Build Pink's IK problem for ``robot``, targets from its home pose offset slightly.

    Args:
        robot: our robot model (its tool frame is the controlled frame).
        dt: control period [s].

    Returns:
        The problem, ready for :meth:`PinkProblem.tick`.

    Raises:
        WbcError: Pink is not installed.
    """
    pink = _import_pink()
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    model = pin.Model(robot.model)
    model.lowerPositionLimit = np.array(robot.q_min, dtype=float)
    model.upperPositionLimit = np.array(robot.q_max, dtype=float)
    model.velocityLimit = np.array(robot.v_max, dtype=float)
    data = model.createData()
    frame_task = FrameTask(
        robot.spec.tool.name, position_cost=1.0, orientation_cost=1.0, lm_damping=1.0
    )
    posture_task = PostureTask(cost=1e-3)
    home = pink.Configuration(model, data, robot.q_home, copy_data=False)
    posture_task.set_target_from_configuration(home)
    pose = home.get_transform_frame_to_world(robot.spec.tool.name)
    rotation = pin.utils.rotate("x", TARGET_ROTATION)
    frame_task.set_target(pin.SE3(rotation @ pose.rotation, pose.translation + TARGET_OFFSET))
    limits = [ConfigurationLimit(model), VelocityLimit(model)]
    return PinkProblem(
        model=model,
        data=data,
        frame_task=frame_task,
        tasks=[frame_task, posture_task],
        limits=limits,
        dt=float(dt),
        _pink=pink,
    )


def _stats(samples_ns: list[int]) -> dict[str, Any]:
    us = np.asarray(samples_ns, dtype=float) / 1e3
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "ticks": len(us),
    }


def peer_tick_us(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray | None = None,
    ticks: int = 500,
    backends: tuple[str, ...] | list[str] = ("daqp", "proxqp"),
    dt: float = 0.02,
) -> dict[str, dict[str, Any]]:
    """Time Pink's control tick on ``robot`` at state ``(q, v)``, per QP backend.

    Every tick starts from the same state, so each backend solves the same QP; :data:`WARMUP_TICKS`
    rounds run first and are not counted.

    Args:
        robot: our robot model.
        q: configuration (nq,) [rad].
        v: velocity (nv,) [rad/s], zero if None; Pink's IK is kinematic and ignores it, the
            reference ``aba`` uses it.
        ticks: measured ticks per backend.
        backends: qpsolvers backends for Pink's QP.
        dt: control period [s].

    Returns:
        ``{backend: {"median_us", "p99_us", "ticks", "aba_median_us"}}``: Pink's tick
        (configuration + ``solve_ik``) [us] and the cost of one ``pinocchio.aba`` on the same
        model and state [us], timed in the same rounds (so the same value in every row).

    Raises:
        WbcError: Pink or a backend is not installed, no backend is given, or ``q``/``v`` have
            the wrong size.
    """
    backends = list(backends)
    if not backends:
        raise WbcError("peer_tick_us: give at least one QP backend")
    if ticks < 1:
        raise WbcError(f"peer_tick_us: ticks must be >= 1, got {ticks}")
    q = np.asarray(q, dtype=float)
    v = np.zeros(robot.nv) if v is None else np.asarray(v, dtype=float)
    if q.shape != (robot.nq,) or v.shape != (robot.nv,):
        raise WbcError(
            f"peer_tick_us: q and v must have {robot.nq} and {robot.nv} values, "
            f"got shapes {q.shape} and {v.shape}"
        )
    problem = pink_problem(robot, dt)
    for backend in backends:
        _check_backend(backend)
    model = problem.model
    aba_data = model.createData()
    tau = pin.rnea(model, aba_data, q, v, np.zeros(robot.nv)).copy()  # holds the state
    clock = time.perf_counter_ns
    samples: dict[str, list[int]] = {b: [] for b in backends}
    aba: list[int] = []
    for i in range(WARMUP_TICKS + ticks):
        keep = i >= WARMUP_TICKS
        for backend in backends:
            t0 = clock()
            problem.tick(q, backend)
            t1 = clock()
            if keep:
                samples[backend].append(t1 - t0)
        t0 = clock()
        pin.aba(model, aba_data, q, v, tau)
        t1 = clock()
        if keep:
            aba.append(t1 - t0)
    aba_median = _stats(aba)["median_us"]
    return {b: {**_stats(samples[b]), "aba_median_us": aba_median} for b in backends}
