r"""A home configuration: the tool's Z axis pointing down at a reachable point in front of the base.

Inverse kinematics with Pinocchio, by damped least squares on five task rows (the tool origin's
position, three rows, and the direction of its Z axis, two rows: the rotation about the tool's own
Z axis is left free), from several seeded starting configurations and towards several target
points in front of the base (along the base's +X axis, at a few distances and heights scaled by
the arm's reach), every joint far enough from its limits. The best are then moved in the null
space of those rows up the gradient of their manipulability.

A home must also let the arm run the free-space circle that starts there (:func:`trace_circle`):
every point of the whole circle is reached with the home's orientation, by continuation from the
home as the controller's tracking level moves (least-norm steps, the redundancy pulled back
towards the home as its posture task does), every joint staying :data:`PATH_LIMIT_MARGIN` of its
range from its limits and no step jumping between solution branches. Among the homes that pass,
the one whose least manipulability along the circle is largest wins, preferring, on a redundant
arm with friction, those whose self-motion the servo holds against that friction
(:func:`self_motion_error`): where two joint axes line up (the xArm7's joints 1 and 3 with its
upper arm upright) the self-motion is the two joints spinning against each other, of almost no
inertia, and the friction throws it about by radians. Everything is seeded: the same robot gives
the same home.

Manipulability (Yoshikawa) of the tool's 6 x n Jacobian, its linear rows divided by the reach
:math:`L` so that metres and radians weigh alike:

.. math::  w(q) = \sqrt{\det\big(\bar J(q) \bar J(q)^T\big)},\qquad
    \bar J = \mathrm{diag}(I_3 / L, I_3)\, J_{tool}(q) .
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.core.errors import WbcError
from wbc.model.robot import RobotModel
from wbc.onboarding.limits import FRICTION_ERROR_MAX

DOWN = np.array([0.0, 0.0, -1.0])
"""The tool's Z axis at home, in the world frame: pointing down."""

LIMIT_MARGIN = 0.15
"""Smallest distance of a home joint from either of its limits, as a fraction of its range [-]."""

DISTANCES = (0.3, 0.4, 0.5, 0.6)
"""Distances of the target points along the base's X axis, as fractions of the reach [-]."""

HEIGHTS = (0.0, 0.15, 0.3)
"""Heights of the target points above the shoulder, as fractions of the reach."""

MIN_HEIGHT = 0.05
"""Lowest height above the base's mounting plane [m] of a target point, and of the tool and the
joints after the shoulder at home (or the shoulder's height, if lower): clear of the table."""

N_SEEDS = 8
"""Starting configurations per target point (the first is the middle of the joint ranges)."""

N_REACH_SAMPLES = 512
"""Random configurations that estimate the arm's reach."""

POSITION_TOL = 1e-6
"""Largest position error of a converged solution [m]."""

STALL_ITERATIONS = 20
"""Iterations over which a solve that does not reduce its error by a tenth gives up."""

AXIS_TOL = 1e-6
"""Largest ``|z_tool - down|`` of a converged solution [-]."""

PATH_POINTS = 72
"""Points of the circle checked from a home, evenly spaced (5 degrees apart)."""

PATH_LIMIT_MARGIN = 0.05
"""Smallest distance of a joint from either of its limits along the circle, as a fraction of its
range [-]: the hard joint limits' look-ahead stays clear of it."""

PATH_MAX_STEP = 0.25
"""Largest joint motion between two neighbouring points of the circle [rad]: a larger one jumps
between solution branches (a singularity on the way)."""

POSTURE_PULL = 0.2
"""Fraction of the distance to the home that each continuation step of a redundant arm moves in
the null space of the pose rows [-] (the posture task's pull)."""


@dataclass(frozen=True)
class Home:
    """The chosen home configuration and why.

    Attributes:
        q: the configuration [rad].
        target: the tool position reached, world frame [m].
        reach: the arm's estimated reach from the shoulder [m].
        shoulder: the shoulder's position, world frame [m].
        manipulability: ``w(q)`` (module docstring) [-].
        min_singular_value: the smallest singular value of the scaled Jacobian [-].
        limit_margin: the smallest distance of a joint from its limits over its range [-].
        candidates: solutions found (converged and away from the limits).
        tried: IK problems solved (targets x seeds).
        circle: the check of the circle from this home, or None when none was asked.
    """

    q: np.ndarray
    target: np.ndarray
    reach: float
    shoulder: np.ndarray
    manipulability: float
    min_singular_value: float
    limit_margin: float
    candidates: int
    tried: int
    circle: CircleCheck | None = None


@dataclass(frozen=True)
class CircleCheck:
    """The free-space circle from a home, point by point (:func:`trace_circle`).

    Attributes:
        radius: of the circle [m].
        points: points checked.
        reached: points reached before the first failure (``points`` when all were).
        failure: why the trace stopped, or None when every point was reached within the margins.
        manipulability: the least ``w(q)`` along the points reached [-].
        min_singular_value: the least smallest singular value along them [-].
        limit_margin: the least distance of a joint from its limits along them, over its range.
        joint_travel: the largest excursion of each joint from the home [rad].
        self_motion_error: the largest :func:`self_motion_error` along them [rad] (0 without
            redundancy or friction).
    """

    radius: float
    points: int
    reached: int
    failure: str | None
    manipulability: float
    min_singular_value: float
    limit_margin: float
    joint_travel: np.ndarray
    self_motion_error: float = 0.0

    @property
    def held(self) -> bool:
        """Whether the servo holds the self-motion within :data:`FRICTION_ERROR_MAX`."""
        return self.self_motion_error <= FRICTION_ERROR_MAX

    @property
    def passed(self) -> bool:
        """Whether every point was reached within the margins."""
        return self.failure is None


class _Kinematics:
    """Forward kinematics, scaled Jacobian and task error of the tool of one robot."""

    def __init__(self, robot: RobotModel, length: float):
        self.model = robot.model
        self.data = robot.model.createData()
        self.fid = robot.tool_frame_id
        self.scale = np.diag([1.0 / length] * 3 + [1.0] * 3)

    def pose(self, q: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.fid]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """World-aligned 6 x n Jacobian of the tool at ``q`` (after :meth:`pose` at ``q``)."""
        pin.computeJointJacobians(self.model, self.data, q)
        return pin.getFrameJacobian(self.model, self.data, self.fid, pin.LOCAL_WORLD_ALIGNED)

    def manipulability(self, q: np.ndarray) -> tuple[float, float]:
        """``(w, sigma_min)`` of the scaled Jacobian at ``q``."""
        self.pose(q)
        s = np.linalg.svd(self.scale @ self.jacobian(q), compute_uv=False)
        return float(np.prod(s)), float(s[-1])

    def rows(self, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The five task rows ``(A, e)``: position (world) and the tool Z axis towards down.

        The axis rows are the angular rows projected on the plane normal to the tool's Z axis
        (a rotation about that axis does not move it); their error is ``z x down``, the rotation
        vector that brings ``z`` onto ``down`` to first order.
        """
        oMf = self.pose(q)
        J = self.jacobian(q)
        z = oMf.rotation[:, 2]
        # an orthonormal basis (a, b) of the plane normal to z
        a = _cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = _cross(z, a)
        P = np.vstack([a, b])
        A = np.vstack([J[:3], P @ J[3:]])
        e = np.concatenate([target - oMf.translation, P @ _cross(z, DOWN)])
        return A, e

    def pose_rows(self, q: np.ndarray, target: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
        """The six pose rows ``(J, e)``: world position error and world rotation error."""
        oMf = self.pose(q)
        J = self.jacobian(q)
        e_rot = oMf.rotation @ pin.log3(oMf.rotation.T @ target.rotation)
        return J, np.concatenate([target.translation - oMf.translation, e_rot])


def _cross(a: np.ndarray, b) -> np.ndarray:
    """``a x b`` of two 3-vectors (``numpy.cross`` costs more than the kinematics here)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _clear_of_mount(kin: _Kinematics, q: np.ndarray, height: float) -> bool:
    """Whether every joint after the shoulder, and the tool, is at least at ``height`` [m]."""
    kin.pose(q)
    joints = [kin.data.oMi[j].translation[2] for j in range(3, kin.model.njoints)]
    return min([*joints, kin.data.oMf[kin.fid].translation[2]]) >= height - 1e-9


def _limit_margin(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    return float(np.min(np.minimum(q - lo, hi - q) / (hi - lo)))


def _wrap(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Each joint moved by whole turns towards zero while it stays inside its limits."""
    out = q.copy()
    turns = np.round(q / (2 * np.pi))
    wrapped = q - 2 * np.pi * turns
    ok = (wrapped >= lo) & (wrapped <= hi)
    out[ok] = wrapped[ok]
    return out


def _solve(kin: _Kinematics, q0, target, lo, hi, iterations: int = 200) -> np.ndarray | None:
    """Damped least squares on the five task rows from ``q0``; None if it does not converge.

    It gives up early when the error has not fallen by a tenth over :data:`STALL_ITERATIONS`
    (a target out of reach, or a joint held at a limit).
    """
    q = q0.copy()
    damping = 1e-4
    history = []
    for k in range(iterations):
        A, e = kin.rows(q, target)
        if np.linalg.norm(e[:3]) < POSITION_TOL and np.linalg.norm(e[3:]) < AXIS_TOL:
            return q
        history.append(float(np.linalg.norm(e)))
        if k >= STALL_ITERATIONS and history[-1] > 0.9 * history[-1 - STALL_ITERATIONS]:
            return None
        dq = A.T @ np.linalg.solve(A @ A.T + damping * np.eye(5), e)
        step = np.max(np.abs(dq))
        if step > 0.5:  # [rad] a trust region: large steps jump between solution branches
            dq *= 0.5 / step
        q = np.clip(q + dq, lo, hi)
    return None


def _climb(kin: _Kinematics, q, target, lo, hi, steps: int = 40) -> np.ndarray:
    """Move ``q`` in the null space of the task rows up the gradient of ``log w``.

    Fixed steps of 0.05 rad, each projected back onto the task rows, while ``w`` increases;
    the limits are kept.
    """
    h = 1e-6
    n = q.size
    for _ in range(steps):
        w0 = np.log(max(kin.manipulability(q)[0], 1e-300))
        grad = np.empty(n)
        for j in range(n):
            dq = np.zeros(n)
            dq[j] = h
            grad[j] = (np.log(max(kin.manipulability(q + dq)[0], 1e-300)) - w0) / h
        A, _ = kin.rows(q, target)
        N = np.eye(n) - np.linalg.pinv(A) @ A
        step = N @ grad
        norm = np.linalg.norm(step)
        if norm < 1e-6:
            break
        moved = _solve(kin, np.clip(q + 0.05 * step / norm, lo, hi), target, lo, hi, 50)
        if moved is None or np.log(max(kin.manipulability(moved)[0], 1e-300)) <= w0:
            break
        q = moved
    return q


def self_motion_error(robot: RobotModel, q: np.ndarray, jacobian: np.ndarray) -> float:
    r"""The servo error the joints' Coulomb friction needs to move the arm's self-motion [rad].

    For each unit direction :math:`n` of the null space of the tool's Jacobian (the motions that
    leave the tool still), the friction's generalised force :math:`\sum_j |n_j| c_j` against its
    inertia :math:`n^T M n`, over the servo's :math:`K_p`, as
    :func:`wbc.onboarding.limits.friction_errors` for one joint; the largest. 0 for an arm
    without redundancy or friction.
    """
    c = robot.friction_coulomb
    extra = q.size - jacobian.shape[0]
    if extra <= 0 or not np.any(c > 0):
        return 0.0
    null = np.linalg.svd(jacobian)[2][-extra:]
    mass = pin.crba(robot.model, robot.model.createData(), q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    kp = robot.spec.joint_controller.kp
    return float(max((np.abs(n) @ c) / (n @ mass @ n) / kp for n in null))


def _follow(kin: _Kinematics, q, target: pin.SE3, home, lo, hi, iterations: int = 30):
    """Least-norm steps onto the pose ``target`` from ``q``, after a pull towards ``home``.

    The pull moves :data:`POSTURE_PULL` of the way to the home in the null space of the pose
    rows at ``q`` (nothing for an arm without redundancy); the steps then converge on the pose.

    Returns:
        The configuration, or None when it does not converge.
    """
    J, _ = kin.pose_rows(q, target)
    q = np.clip(q + POSTURE_PULL * (np.eye(q.size) - np.linalg.pinv(J) @ J) @ (home - q), lo, hi)
    for _ in range(iterations):
        J, e = kin.pose_rows(q, target)
        if np.linalg.norm(e[:3]) < POSITION_TOL and np.linalg.norm(e[3:]) < AXIS_TOL:
            return q
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-10 * np.eye(6), e), lo, hi)
    return None


def trace_circle(
    robot: RobotModel, home: np.ndarray, radius: float, length: float, points: int = PATH_POINTS
) -> CircleCheck:
    """Follow the free-space circle from ``home`` through ``points`` points of one revolution.

    The circle is that of the bundled ``free_space_circle`` (:class:`wbc.control.references.Circle`
    without a centre): horizontal, of ``radius`` [m], starting at the home tool position and
    centred ``radius`` behind it along the world's -X axis, the tool keeping the home's
    orientation. Each point is solved from the previous one (least-norm steps, a redundant
    arm's null space pulled towards the home).

    Args:
        robot: the robot with its tool frame.
        home: the configuration the circle starts from [rad].
        radius: of the circle [m].
        length: the arm's reach [m] (scales the Jacobian's linear rows, as for ``w``).
        points: points checked, evenly spaced over the revolution.

    Returns:
        The check; its ``failure`` names the first point that is out of reach, too close to a
        limit, or reached only by a jump between branches.
    """
    kin = _Kinematics(robot, length)
    lo, hi = robot.q_min, robot.q_max
    start = kin.pose(home).copy()
    center = start.translation - np.array([radius, 0.0, 0.0])
    q = np.array(home, float)
    w, s_min = kin.manipulability(q)
    margin = _limit_margin(q, lo, hi)
    travel = np.zeros(q.size)
    spin = self_motion_error(robot, q, kin.jacobian(q))
    failure = None
    reached = 0
    for k in range(1, points + 1):
        angle = 2.0 * np.pi * k / points
        target = pin.SE3(
            start.rotation, center + radius * np.array([np.cos(angle), np.sin(angle), 0.0])
        )
        moved = _follow(kin, q, target, home, lo, hi)
        where = f"at {np.degrees(angle):.0f} deg of the circle"
        if moved is None:
            failure = f"the tool cannot reach the point {where} with the home's orientation"
            break
        step = np.abs(moved - q)
        if np.max(step) > PATH_MAX_STEP:
            j = int(np.argmax(step))
            failure = (
                f"joint {robot.joint_names[j]} jumps by {step[j]:.2f} rad {where} (a "
                "singularity on the way)"
            )
            break
        q = moved
        at = _limit_margin(q, lo, hi)
        if at < PATH_LIMIT_MARGIN:
            ratio = np.minimum(q - lo, hi - q) / (hi - lo)
            j = int(np.argmin(ratio))
            failure = (
                f"joint {robot.joint_names[j]} comes within {at:.1%} of its range of a limit "
                f"{where} ({PATH_LIMIT_MARGIN:.0%} required)"
            )
            break
        reached = k
        wk, sk = kin.manipulability(q)
        w, s_min, margin = min(w, wk), min(s_min, sk), min(margin, at)
        travel = np.maximum(travel, np.abs(q - home))
        spin = max(spin, self_motion_error(robot, q, kin.jacobian(q)))
    return CircleCheck(radius, points, reached, failure, w, s_min, margin, travel, spin)


def reach(robot: RobotModel, seed: int = 0) -> tuple[float, np.ndarray]:
    """The arm's reach ``L`` [m] and its shoulder [m], world frame.

    ``L`` is the farthest tool distance from the shoulder over seeded random configurations;
    the shoulder is the origin of the second joint at the neutral configuration (of the first
    one for a one-joint arm).
    """
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    shoulder = data.oMi[min(2, model.njoints - 1)].translation.copy()
    rng = np.random.default_rng(seed)
    lo, hi = robot.q_min, robot.q_max
    far = 0.0
    for _ in range(N_REACH_SAMPLES):
        q = lo + (hi - lo) * rng.random(robot.nq)
        pin.framesForwardKinematics(model, data, q)
        far = max(far, float(np.linalg.norm(data.oMf[robot.tool_frame_id].translation - shoulder)))
    return far, shoulder


def find_home(robot: RobotModel, seed: int = 0, circle_radius: float | None = None) -> Home:
    """The most manipulable configuration with the tool's Z axis down in front of the base.

    Args:
        robot: the robot with its tool frame (its ``home`` is not used).
        seed: seed of the starting configurations and of the reach estimate.
        circle_radius: the radius of the free-space circle the home must allow [m]: the
            candidates are ranked by the least manipulability along the whole circle
            (:func:`trace_circle`), and one that fails it is not a home. None ranks them by
            the manipulability at the home alone.

    Returns:
        The home and the numbers that chose it.

    Raises:
        WbcError: no target point in front of the base could be reached with the tool down and
            every joint at least :data:`LIMIT_MARGIN` of its range from its limits, or no such
            home lets the tool go round the circle (the best attempt's failure is named).
    """
    lo, hi = robot.q_min.copy(), robot.q_max.copy()
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise WbcError("every joint needs finite position limits to choose a home")
    length, shoulder = reach(robot, seed)
    if not length > 0:
        raise WbcError("the tool does not move with the joints: is the flange on the arm?")
    kin = _Kinematics(robot, length)
    rng = np.random.default_rng(seed)
    inner_lo = lo + LIMIT_MARGIN * (hi - lo)
    inner_hi = hi - LIMIT_MARGIN * (hi - lo)
    # seeds inside the margins, and within one turn of zero for joints that turn more
    s_lo, s_hi = np.maximum(inner_lo, -np.pi), np.minimum(inner_hi, np.pi)
    s_lo, s_hi = np.where(s_lo < s_hi, s_lo, inner_lo), np.where(s_lo < s_hi, s_hi, inner_hi)
    seeds = [0.5 * (s_lo + s_hi)] + [s_lo + (s_hi - s_lo) * rng.random(robot.nq)
                                     for _ in range(N_SEEDS - 1)]  # fmt: skip
    targets = []
    for d in DISTANCES:
        for h in HEIGHTS:
            z = shoulder[2] + h * length
            if z >= MIN_HEIGHT:
                targets.append(np.array([d * length, 0.0, z]))
    floor = min(shoulder[2], MIN_HEIGHT)
    found = []
    for target in targets:
        for q0 in seeds:
            q = _solve(kin, q0, target, lo, hi)
            if q is None:
                continue
            q = _wrap(q, lo, hi)
            if _limit_margin(q, lo, hi) < LIMIT_MARGIN or not _clear_of_mount(kin, q, floor):
                continue
            found.append((kin.manipulability(q)[0], target, q))
    tried = len(targets) * len(seeds)
    if not found:
        raise WbcError(
            "no configuration puts the tool's Z axis down in front of the base with every joint "
            f"at least {LIMIT_MARGIN:.0%} of its range from its limits (tried "
            f"{tried} target points and seeds): is the flange the right link?"
        )
    found.sort(key=lambda c: -c[0])

    def check(q: np.ndarray) -> CircleCheck | None:
        if circle_radius is None:
            return None
        return trace_circle(robot, q, circle_radius, length)

    def score(q: np.ndarray, circle: CircleCheck | None) -> float:
        """The least manipulability along the circle (at the home without one); -1 fails.

        A home whose self-motion the servo does not hold against the friction ranks below every
        home that it holds, by that error (in (-1, 0)).
        """
        if circle is None:
            return kin.manipulability(q)[0]
        if not circle.passed:
            return -1.0
        if not circle.held:
            return -circle.self_motion_error / (1.0 + circle.self_motion_error)
        return circle.manipulability

    checked = [(target, q, check(q)) for _, target, q in found]
    passing = [c for c in checked if c[2] is None or c[2].passed]
    if not passing:  # every home was traced round the circle, and none went round
        closest = max((c[2] for c in checked if c[2] is not None), key=lambda c: c.reached)
        assert circle_radius is not None  # without a circle every home passes
        raise WbcError(
            f"none of the {len(found)} homes with the tool's Z axis down lets the tool go round "
            f"the free-space circle of radius {circle_radius * 1000:g} mm: the best reached "
            f"{closest.reached} of its {closest.points} points, then {closest.failure}"
        )
    passing.sort(key=lambda c: -score(c[1], c[2]))
    best = None
    for target, q, circle in passing[:3]:  # refine the best three by climbing w
        climbed = _climb(kin, q, target, np.maximum(lo, inner_lo), np.minimum(hi, inner_hi))
        climbed_circle = check(climbed)
        if score(climbed, climbed_circle) >= score(q, circle):
            q, circle = climbed, climbed_circle
        if best is None or score(q, circle) > score(best[1], best[2]):
            best = (target, q, circle)
    assert best is not None  # passing is not empty
    target, q, circle = best
    w, s_min = kin.manipulability(q)
    return Home(
        q=q,
        target=target,
        reach=length,
        shoulder=shoulder,
        manipulability=w,
        min_singular_value=s_min,
        limit_margin=_limit_margin(q, lo, hi),
        candidates=len(found),
        tried=tried,
        circle=circle,
    )
