"""Shared helpers of the tests."""

import os
import signal

import numpy as np

from wbc.sim.obstacle import ObstacleSpec


def random_configurations(robot, n, seed=0, margin=0.2):
    """Seeded random configurations inside the joint limits."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.q_min + margin, robot.q_max - margin
    return [lo + (hi - lo) * rng.random(robot.nq) for _ in range(n)]


def configuration_at_angles(robot, angles) -> np.ndarray:
    """A configuration with the tool at the roll-pitch-yaw ``angles`` [rad] of Solanes eq. (4).

    Orientation-only Newton steps from the home configuration (world frame), to 1e-12 rad.
    """
    import pinocchio as pin

    from wbc.model import rpy

    model, fid = robot.model, robot.tool_frame_id
    data = model.createData()
    target = rpy.rotation_from_rpy(np.asarray(angles, dtype=float))
    q = robot.q_home.copy()
    for _ in range(50):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        err = pin.log3(target @ data.oMf[fid].rotation.T)
        if np.linalg.norm(err) < 1e-13:
            break
        J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[3:]
        q = pin.integrate(model, q, np.linalg.pinv(J) @ err)
    assert np.linalg.norm(err) < 1e-12
    return q


def process_alive(pid: int) -> bool:
    """Whether a process with this id exists."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def default_sigint() -> None:
    """``preexec_fn`` of a child a test interrupts: Ctrl-C's default action in the child.

    A shell starts background jobs with SIGINT ignored and children inherit that, so a test run
    in the background would interrupt a child that never hears it.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


OBSTACLE_SCHEDULE = [{"t": 0.0, "value": [0.09, 0.0]}, {"t": 1.0, "value": [0.03, 0.02]}]
# The contact tests' boxes: yawed and damped; moving, appearing and disappearing; low; stacked
# on another
CONTACT_OBSTACLES = [
    ObstacleSpec(center=(0.06, 0.0), size=(0.05, 0.08), height=0.01, yaw=0.4, damping=50.0),
    ObstacleSpec(
        center=(0.0, 0.0),
        size=(0.04, 0.04),
        height=0.015,
        position_schedule=OBSTACLE_SCHEDULE,
        damping=80.0,
        appear_at=0.2,
        disappear_at=0.9,
    ),
    ObstacleSpec(center=(-0.05, 0.02), size=(0.06, 0.03), height=0.004),
    ObstacleSpec(center=(-0.04, 0.02), size=(0.06, 0.05), height=0.008, yaw=-1.1, stiffness=5e3),
]
