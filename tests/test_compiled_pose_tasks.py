"""The compiled rows of pose_tracking and posture against their laws and their errors.

``pose_tracking`` (``src/pose_tracking.cpp``, Solanes eq. 37) and ``posture`` (eq. 38): the rows
equal the law written below in NumPy, in the same operations, so the tolerance is zero (bit for
bit), over seeded random states, references whose angles wrap across ``+-pi``, every combination
of the switching term and the drift compensation, and subsets of the axes. The rows are then
checked against the meaning of the error: along ``q(t) = q (+) (v t + a t^2 / 2)`` the error's
central differences give its rate and its second derivative, ``e'' = p_ref'' - (J a + J'q')``
for the pose and ``e'' = -a`` for the posture (``A_3 = I``). With the step ``h = 1e-4 s`` the
truncation is ``h^2 e'''' / 12 ~ 1e-9`` and the round-off of the second difference
``4 eps |e| / h^2 ~ 1e-7``: tolerances ``1e-6`` (rates) and ``1e-5`` (second derivatives).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from wbc._core import PoseTrackingCore, PostureCore

from wbc.control.formulation import build_formulation
from wbc.control.references import Circle, FixedPose
from wbc.control.stack import StackSpec, build_stack
from wbc.control.tasks import TaskContext
from wbc.control.tasks.posture import Posture, PostureParams, is_vector_space
from wbc.model.robot import load_robot

DT = 0.02  # [s] control period
AXES = ["x", "y", "z", "roll", "pitch", "yaw"]
H = 1e-4  # [s] step of the central differences


def build_task(robot, task: dict, references: dict, formulation: str = "acceleration"):
    """The stack's first task, bound to the stack's buffers."""
    ctx = TaskContext(robot, build_formulation(formulation, robot.nv), DT, references)
    spec = StackSpec.model_validate({"formulation": formulation, "levels": [{"tasks": [task]}]})
    return build_stack(spec, ctx, "<test>").tasks[0]


def circle_through(pose: np.ndarray, rpy) -> Circle:
    """A circle of radius 0.05 m starting at ``pose``'s position, at the angles ``rpy`` [rad]."""
    center = pose[:3] - np.array([0.05, 0.0, 0.0])
    return Circle(center, 0.05, 4.0, rpy, start_time=0.0, ramp_time=1.0)


def pose_law(params: dict, rows: np.ndarray, reference, snap):
    """Eq. (37) in NumPy: the rows A, b, the error and its rate."""
    kp, kv = params.get("kp", 3.0), params.get("kv", 5.0)
    u = params.get("switching_gain", 0.0)
    ref, ref_d, ref_dd = reference.evaluate(snap.t)
    angular = rows >= 3
    e = ref[rows] - snap.pose_tool[rows]
    e[angular] = (e[angular] + np.pi) % (2.0 * np.pi) - np.pi
    ed = ref_d[rows] - snap.pose_rate_tool[rows]
    b = ref_dd[rows] + kv * ed + kp * e
    if u > 0.0:
        b += np.sign(ed + (kp / kv) * e) * u
    if params.get("drift_compensation", True):
        b -= snap.drift_analytic[rows]
    return snap.jacobian_analytic[rows], b, e, ed


def random_states(robot, n, seed, spread=1.0):
    """Configurations about the home (``spread`` of the joint range), velocities, times [s]."""
    rng = np.random.default_rng(seed)
    span = robot.q_max - robot.q_min
    for _ in range(n):
        q = np.clip(
            robot.q_home + spread * rng.uniform(-0.5, 0.5, robot.nv) * span,
            robot.q_min,
            robot.q_max,
        )
        yield q, rng.uniform(-1.0, 1.0, robot.nv), rng.uniform(0.0, 3.0)


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"switching_gain": 0.05},
        {"switching_gain": 0.05, "drift_compensation": False, "kp": 7.0, "kv": 2.5},
        {"drift_compensation": False, "axes": ["yaw", "x", "pitch"]},
        {"axes": ["roll"], "switching_gain": 0.02},
    ],
)
def test_pose_tracking_rows_are_the_law(panda, params):
    """Bit for bit over random states, with angle errors that wrap (reference near +-pi)."""
    home = panda.tool_pose(panda.q_home)
    reference = circle_through(home, [np.pi - 0.01, 0.3, -np.pi + 0.02])
    task = build_task(panda, {"type": "pose_tracking", **params}, {"path": reference})
    rows = np.array([AXES.index(a) for a in params.get("axes", AXES)])
    wrapped = 0
    for q, v, t in random_states(panda, 60, seed=len(params)):
        snap = panda.snapshot(q, v, t)
        task.compute(snap)
        A, b, e, ed = pose_law(params, rows, reference, snap)
        np.testing.assert_array_equal(task.A[:, : panda.nv], A)
        np.testing.assert_array_equal(task.b, b)
        np.testing.assert_array_equal(task.error, e)
        np.testing.assert_array_equal(task.error_rate, ed)
        raw = reference.evaluate(t)[0][rows] - snap.pose_tool[rows]
        wrapped += int(np.sum(raw[rows >= 3] != e[rows >= 3]))
        assert np.all(np.abs(e[rows >= 3]) <= np.pi)
    assert wrapped > 0  # the wrapping was reached


def test_pose_tracking_wraps_to_minus_pi(panda):
    """An angle error of exactly pi is -pi, as NumPy's floor modulo gives."""
    q = panda.q_home
    snap = panda.snapshot(q, np.zeros(panda.nv))
    pose = snap.pose_tool.copy()
    pose[3:] = pose[3:] + np.array([np.pi, -np.pi, 3.0 * np.pi])
    task = build_task(panda, {"type": "pose_tracking"}, {"path": FixedPose(pose)})
    task.compute(snap)
    _, b, e, _ = pose_law({}, np.arange(6), FixedPose(pose), snap)
    np.testing.assert_array_equal(task.error, e)
    np.testing.assert_array_equal(task.b, b)
    np.testing.assert_allclose(np.abs(task.error[3:]), np.pi, rtol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_pose_tracking_rows_are_the_errors_derivatives(panda, seed):
    """e' = error_rate and e'' = p_ref'' - (A a + J'q') along the motion (central differences)."""
    rng = np.random.default_rng(10 + seed)
    home = panda.tool_pose(panda.q_home)
    reference = circle_through(home, home[3:])
    task = build_task(panda, {"type": "pose_tracking"}, {"path": reference})
    q0 = panda.q_home + rng.uniform(-0.2, 0.2, panda.nv)
    v0 = rng.uniform(-0.5, 0.5, panda.nv)
    a = rng.uniform(-2.0, 2.0, panda.nv)
    t0 = 0.5  # [s] in the reference's ramp: p_ref'' is not zero

    def error_at(dt: float):
        q = pin.integrate(panda.model, q0, v0 * dt + 0.5 * a * dt * dt)
        task.compute(panda.snapshot(q, v0 + a * dt, t0 + dt))
        return task.error.copy()

    e_minus, e_plus = error_at(-H), error_at(H)
    snap = panda.snapshot(q0, v0, t0)
    task.compute(snap)
    rate_fd = (e_plus - e_minus) / (2.0 * H)
    second_fd = (e_plus - 2.0 * task.error + e_minus) / H**2
    np.testing.assert_allclose(task.error_rate, rate_fd, atol=1e-6)
    ref_dd = reference.evaluate(t0)[2]
    A = task.A[:, : panda.nv]
    np.testing.assert_allclose(A @ a + snap.drift_analytic, ref_dd - second_fd, atol=1e-5)
    assert np.linalg.norm(ref_dd) > 1e-3 and np.linalg.norm(snap.drift_analytic) > 1e-3


def test_pose_tracking_writes_only_the_acceleration_columns(panda):
    """In the torque formulation the rows' qdd columns are J and its tau columns stay zero."""
    home = panda.tool_pose(panda.q_home)
    reference = circle_through(home, home[3:])
    task = build_task(panda, {"type": "pose_tracking"}, {"path": reference}, "torque")
    assert task.A.shape == (6, 2 * panda.nv)
    for q, v, t in random_states(panda, 5, seed=3, spread=0.3):
        snap = panda.snapshot(q, v, t)
        task.compute(snap)
        np.testing.assert_array_equal(task.A[:, : panda.nv], snap.jacobian_analytic)
        np.testing.assert_array_equal(task.A[:, panda.nv :], 0.0)


def test_posture_rows_are_the_law(panda):
    """Bit for bit: error = pin.difference(q, q0) = q0 - q and b = K_3p e - K_3v v."""
    task = build_task(panda, {"type": "posture", "kp": 2.0, "kv": 0.7}, {})
    for q, v, _ in random_states(panda, 50, seed=5):
        task.compute(panda.snapshot(q, v))
        e = pin.difference(panda.model, q, task.q0)
        np.testing.assert_array_equal(task.error, e)
        np.testing.assert_array_equal(task.b, 2.0 * e - 0.7 * v)
        np.testing.assert_array_equal(task.A[:, : panda.nv], np.eye(panda.nv))


def test_posture_rows_are_the_errors_derivatives(panda):
    """e' = -v and e'' = -A a along the motion (A_3 = I), by central differences."""
    rng = np.random.default_rng(7)
    task = build_task(panda, {"type": "posture"}, {})
    q0 = panda.q_home + rng.uniform(-0.3, 0.3, panda.nv)
    v0, a = rng.uniform(-0.5, 0.5, panda.nv), rng.uniform(-2.0, 2.0, panda.nv)

    def error_at(dt: float):
        q = pin.integrate(panda.model, q0, v0 * dt + 0.5 * a * dt * dt)
        task.compute(panda.snapshot(q, v0 + a * dt))
        return task.error.copy()

    e_minus, e_zero, e_plus = error_at(-H), error_at(0.0), error_at(H)
    np.testing.assert_allclose((e_plus - e_minus) / (2.0 * H), -v0, atol=1e-6)
    second_fd = (e_plus - 2.0 * e_zero + e_minus) / H**2
    np.testing.assert_allclose(task.A[:, : panda.nv] @ a, -second_fd, atol=1e-5)


@pytest.mark.parametrize("name", ["panda", "ur5", "gierlak3dof"])
def test_bundled_arms_are_vector_spaces(name):
    assert is_vector_space(load_robot(name).model)


def continuous_arm():
    """Two joints: a continuous revolute (q = cos, sin) and a bounded one."""
    model = pin.Model()
    inertia = pin.Inertia.FromBox(1.0, 0.1, 0.1, 0.3)
    j1 = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "continuous")
    model.appendBodyToJoint(j1, inertia, pin.SE3.Identity())
    offset = pin.SE3(np.eye(3), np.array([0.3, 0.0, 0.0]))
    j2 = model.addJoint(j1, pin.JointModelRY(), offset, "bounded")
    model.appendBodyToJoint(j2, inertia, pin.SE3.Identity())
    q_home = np.array([np.cos(0.4), np.sin(0.4), 0.2])
    return SimpleNamespace(model=model, nq=model.nq, nv=model.nv, q_home=q_home)


def test_posture_of_a_continuous_joint_is_the_manifold_difference():
    """Another joint type keeps pin.difference: the angle between cos, sin pairs, not q0 - q."""
    robot = continuous_arm()
    assert not is_vector_space(robot.model)
    ctx = TaskContext(robot, build_formulation("acceleration", robot.nv), DT, {})
    task = Posture(PostureParams(type="posture", kp=1.5, kv=0.5), ctx)
    A, b = np.zeros((robot.nv, robot.nv)), np.zeros(robot.nv)
    task.bind(A, b)
    q = np.array([np.cos(-2.9), np.sin(-2.9), -0.1])  # 3.3 rad from the home: wraps to -2.98
    v = np.array([0.3, -0.2])
    task.compute(SimpleNamespace(q=q, v=v))
    np.testing.assert_allclose(task.error, [0.4 + 2.9 - 2.0 * np.pi, 0.3], atol=1e-12)
    np.testing.assert_array_equal(task.error, pin.difference(robot.model, q, robot.q_home))
    np.testing.assert_array_equal(b, 1.5 * task.error - 0.5 * v)


def test_compiled_rows_refuse_wrong_shapes(panda):
    with pytest.raises(ValueError, match=r"PoseTrackingCore: axes must be rows .* got 6"):
        PoseTrackingCore([0, 6])
    core = PoseTrackingCore([0, 1, 5])
    six, J = np.zeros(6), np.zeros((6, panda.nv))
    out = [np.zeros(3), np.zeros(3), np.zeros(3)]
    with pytest.raises(ValueError, match=r"PoseTrackingCore\.rows: A must have shape \(3, 7\)"):
        core.rows(six, six, six, six, six, six, J, 3.0, 5.0, 0.0, True, np.zeros((6, 7)), *out)
    with pytest.raises(ValueError, match=r"PoseTrackingCore\.rows: pose_tool must have 6 values"):
        core.rows(six, six, six, np.zeros(3), six, six, J, 3.0, 5.0, 0.0, True, J[:3], *out)
    posture = PostureCore(panda.q_home)
    with pytest.raises(ValueError, match=r"PostureCore\.compute: q must have 7 values, got 6"):
        posture.compute(np.zeros(6), np.zeros(7), 1.0, 0.5, np.zeros(7), np.zeros(7))
