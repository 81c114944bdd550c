r"""The compiled rows of the admittance task against its law and against its error's kinematics.

``admittance`` (``src/admittance_task.cpp``, Solanes eq. 39-44): the rows ``A = M_d J_n``, ``b``
and the error ``e_n = (LR)^-1 e`` equal the law written below in NumPy over seeded random states,
gains, wrenches and references whose angles wrap across ``+-pi``: ``A`` bit for bit, ``b`` and
``e_n`` to ``1e-12`` of their terms' size (the compiled 3 x 3 and 6 x nv products are sums in
index order, NumPy's go through BLAS, which may sum in another order).

The rows are then checked against the kinematics of the pose error ``e = p_ref - p`` (world
positions and Solanes' angles) along ``q(t) = q (+) (v t + a t^2 / 2)``, by central differences,
with ``(LR)^-1 = diag(R^T, R^T E)`` (eq. 4) at ``t = 0``:

- ``C_d = I`` alone, ``b = p'_n,ref - J_n q'``: on x, y, gamma (kept, eq. 41) ``(LR)^-1 e'``;
- ``M_d = I`` alone, ``A a - b = J_n a + J_n' q' - p''_n,ref``: on x, y, gamma (kept, eq. 42)
  ``-(LR)^-1 e'' - [R^T R' v_n; 0]`` (the text under eq. 43, whose ``L'`` term is the rate of
  ``E^-1`` along the tool's own angles; ``R^T R' v_n`` is the turn of the tool frame under its
  linear velocity ``v_n``), on z, alpha, beta the rate of the tool's twist ``d/dt (J_n q')``
  (``J_n' q'`` is the spatial drift).

With the step ``h = 1e-4 s`` the truncation is ``h^2 e'''' / 12 ~ 1e-9`` and the round-off of the
second difference ``4 eps |p| / h^2 ~ 1e-7``: tolerances ``1e-6`` (rates) and ``1e-5`` (second
derivatives), in [m/s, rad/s] and [m/s^2, rad/s^2].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from wbc._core import AdmittanceCore

from wbc.control.formulation import build_formulation
from wbc.control.references import Circle, PoseReference
from wbc.control.stack import StackSpec, build_stack
from wbc.control.tasks import TaskContext
from wbc.control.tasks.admittance import AdmittanceParams
from wbc.model import rpy

DT = 0.02  # [s] control period
H = 1e-4  # [s] step of the central differences
KEEP = np.array([True, True, False, False, False, True])  # x, y, gamma (eq. 41-42)
ANGLES = slice(3, 6)


def build_task(robot, task: dict, references: dict, formulation: str = "acceleration"):
    """The stack's first task, bound to the stack's buffers."""
    ctx = TaskContext(robot, build_formulation(formulation, robot.nv), DT, references)
    spec = StackSpec.model_validate({"formulation": formulation, "levels": [{"tasks": [task]}]})
    return build_stack(spec, ctx, "<test>").tasks[0]


def to_tool_matrix(snap) -> np.ndarray:
    """``(LR)^-1 = diag(R^T, R^T E)`` (6, 6) at the snapshot's tool pose (eq. 4)."""
    R = snap.rotation_tool_to_world
    out = np.zeros((6, 6))
    out[:3, :3] = R.T
    out[3:, 3:] = R.T @ rpy.rates_matrix(snap.pose_tool[ANGLES])
    return out


def admittance_law(p: AdmittanceParams, reference, snap):
    """Eq. (39)-(44) in NumPy: the rows A, b, the error e_n and the size of b's terms."""
    Md, Cd, Kd = (np.array(g, float) for g in (p.mass, p.damping, p.stiffness))
    keep = KEEP.astype(float)
    ref, ref_d, ref_dd = reference.evaluate(snap.t)
    R = snap.rotation_tool_to_world
    to_tool = to_tool_matrix(snap)
    e = ref - snap.pose_tool
    e[ANGLES] = (e[ANGLES] + np.pi) % (2.0 * np.pi) - np.pi
    e_n = to_tool @ e
    pd_n = keep * (to_tool @ ref_d)
    rho, rho_rate = snap.pose_tool[ANGLES], snap.pose_rate_tool[ANGLES]
    L_dot_term = np.concatenate([np.zeros(3), R.T @ rpy.rates_matrix_dot(rho, rho_rate) @ rho_rate])
    pdd_n = keep * (to_tool @ ref_dd + L_dot_term)
    twist = snap.jacobian_tool_local @ snap.v
    turn = np.concatenate([np.cross(twist[3:], twist[:3]), np.zeros(3)])
    drift_spatial = snap.drift_tool_local - turn
    dF = snap.wrench_in_tool - np.array([0.0, 0.0, p.force_z, 0.0, 0.0, 0.0])
    if not p.use_lateral_forces:
        dF[:2] = 0.0
    terms = [dF, Kd * e_n, -Cd * (twist - pd_n), -Md * (drift_spatial - pdd_n)]
    b = np.sum(terms, axis=0)
    size = np.sum(np.abs(terms), axis=0)
    return Md[:, None] * snap.jacobian_tool_local, b, e_n, size


def random_states(robot, n, seed):
    """Configurations about the home, velocities [rad/s], times [s] and wrenches [N, N m]."""
    rng = np.random.default_rng(seed)
    span = robot.q_max - robot.q_min
    for _ in range(n):
        q = np.clip(
            robot.q_home + rng.uniform(-0.5, 0.5, robot.nv) * span, robot.q_min, robot.q_max
        )
        wrench = np.concatenate([rng.uniform(-30.0, 30.0, 3), rng.uniform(-2.0, 2.0, 3)])
        yield q, rng.uniform(-1.0, 1.0, robot.nv), rng.uniform(0.0, 3.0), wrench


def random_gains(seed: int) -> dict:
    rng = np.random.default_rng(100 + seed)
    return {
        "mass": rng.uniform(0.5, 50.0, 6).tolist(),
        "damping": rng.uniform(0.0, 250.0, 6).tolist(),
        "stiffness": rng.uniform(0.0, 300.0, 6).tolist(),
    }


class Parabola(PoseReference):
    """``p(t) = p0 + p1 t + p2 t^2 / 2`` on every row, the angles included [m, rad, s]."""

    def __init__(self, p0: np.ndarray, p1: np.ndarray, p2: np.ndarray):
        self.p0, self.p1, self.p2 = p0, p1, p2

    def evaluate(self, t: float):
        return self.p0 + self.p1 * t + 0.5 * self.p2 * t * t, self.p1 + self.p2 * t, self.p2.copy()


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"force_z": 7.5, "use_lateral_forces": False},
        {**random_gains(1), "force_z": -22.0},
        {**random_gains(2), "use_lateral_forces": False},
    ],
)
def test_admittance_rows_are_the_law(panda, params):
    """A bit for bit, b and e_n to round-off, with angle errors that wrap (reference near +-pi)."""
    home = panda.tool_pose(panda.q_home)
    reference = Circle(home[:3] - [0.05, 0.0, 0.0], 0.05, 4.0, [np.pi - 0.01, 0.3, -np.pi + 0.02])
    task = build_task(panda, {"type": "admittance", **params}, {"path": reference})
    p = AdmittanceParams(type="admittance", **params)
    wrapped = 0
    for q, v, t, wrench in random_states(panda, 60, seed=len(params)):
        snap = panda.snapshot(q, v, t, wrench)
        task.compute(snap)
        A, b, e_n, size = admittance_law(p, reference, snap)
        np.testing.assert_array_equal(task.A[:, : panda.nv], A)
        assert np.all(np.abs(task.b - b) <= 1e-12 * size), (task.b - b) / size
        np.testing.assert_allclose(task.error, e_n, rtol=0, atol=1e-12 * np.max(np.abs(e_n)))
        raw = reference.evaluate(t)[0][ANGLES] - snap.pose_tool[ANGLES]
        wrapped += int(np.sum(np.abs(raw) > np.pi))
    assert wrapped > 0  # the wrapping was reached


def test_admittance_writes_only_the_acceleration_columns(panda):
    """In the torque formulation the rows' qdd columns are M_d J_n and its tau columns stay 0."""
    home = panda.tool_pose(panda.q_home)
    reference = Circle(home[:3] - [0.05, 0.0, 0.0], 0.05, 4.0, home[ANGLES])
    task = build_task(panda, {"type": "admittance"}, {"path": reference}, "torque")
    assert task.A.shape == (6, 2 * panda.nv)
    Md = np.array(AdmittanceParams(type="admittance").mass, float)
    for q, v, t, wrench in random_states(panda, 5, seed=3):
        snap = panda.snapshot(q, v, t, wrench)
        task.compute(snap)
        np.testing.assert_array_equal(task.A[:, : panda.nv], Md[:, None] * snap.jacobian_tool_local)
        np.testing.assert_array_equal(task.A[:, panda.nv :], 0.0)


def angle_safe_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a - b`` with the angle rows wrapped into [-pi, pi) (the tool's roll is near +-pi)."""
    d = a - b
    d[ANGLES] = rpy.wrap_angle(d[ANGLES])
    return d


@pytest.mark.parametrize("seed", range(4))
def test_admittance_rows_are_the_errors_derivatives(panda, seed):
    """b = (LR)^-1 e' (C_d = I) and A a - b = -(LR)^-1 e'' - turn (M_d = I) along the motion."""
    rng = np.random.default_rng(20 + seed)
    q0 = panda.q_home + rng.uniform(-0.3, 0.3, panda.nv)
    v0 = rng.uniform(-0.5, 0.5, panda.nv)
    a = rng.uniform(-2.0, 2.0, panda.nv)
    t0 = 0.4  # [s]
    start = panda.tool_pose(q0) + rng.uniform(-0.1, 0.1, 6)
    reference = Parabola(start, rng.uniform(-0.3, 0.3, 6), rng.uniform(-1.0, 1.0, 6))
    zero, one = [0.0] * 6, [1.0] * 6
    only = {"type": "admittance", "force_z": 0.0}
    rate_task = build_task(
        panda, {**only, "mass": zero, "damping": one, "stiffness": zero}, {"path": reference}
    )
    acc_task = build_task(
        panda, {**only, "mass": one, "damping": zero, "stiffness": zero}, {"path": reference}
    )

    def along(dt: float):
        """Pose error [m, rad], rotation and tool twist at q(dt), v(dt), t0 + dt."""
        q = pin.integrate(panda.model, q0, v0 * dt + 0.5 * a * dt * dt)
        snap = panda.snapshot(q, v0 + a * dt, t0 + dt, np.zeros(6))
        e = reference.evaluate(t0 + dt)[0] - snap.pose_tool
        return e, snap.rotation_tool_to_world.copy(), snap.jacobian_tool_local @ snap.v

    (e_m, R_m, twist_m), (e_p, R_p, twist_p) = along(-H), along(H)
    snap = panda.snapshot(q0, v0, t0, np.zeros(6))
    e_0 = reference.evaluate(t0)[0] - snap.pose_tool
    e_rate = angle_safe_difference(e_p, e_m) / (2.0 * H)
    e_acc = (angle_safe_difference(e_p, e_0) - angle_safe_difference(e_0, e_m)) / H**2
    twist = snap.jacobian_tool_local @ v0
    twist_rate = (twist_p - twist_m) / (2.0 * H)
    R = snap.rotation_tool_to_world
    turn = np.concatenate([R.T @ ((R_p - R_m) / (2.0 * H)) @ twist[:3], np.zeros(3)])
    to_tool = to_tool_matrix(snap)

    rate_task.compute(snap)
    np.testing.assert_allclose(rate_task.b, np.where(KEEP, to_tool @ e_rate, -twist), atol=1e-6)

    acc_task.compute(snap)
    residual = acc_task.A[:, : panda.nv] @ a - acc_task.b
    expected = np.where(KEEP, -(to_tool @ e_acc) - turn, twist_rate)
    np.testing.assert_allclose(residual, expected, atol=1e-5)
    # the test resolves each part of the kept rows: the reference's and the tool's accelerations
    # and the tool frame's turn
    assert np.all(np.abs((to_tool @ e_acc)[KEEP]) > 1e-2) and np.linalg.norm(turn[KEEP]) > 1e-2


def test_compiled_admittance_refuses_wrong_shapes_and_gains(panda):
    gains = np.ones(6)
    with pytest.raises(ValueError, match=r"AdmittanceCore: damping must have 6 values, got 5"):
        AdmittanceCore(gains, np.ones(5), gains)
    with pytest.raises(ValueError, match=r"AdmittanceCore: stiffness must be >= 0 .* in row 2"):
        AdmittanceCore(gains, gains, np.array([1.0, 1.0, -1.0, 0.0, 0.0, 0.0]))
    core = AdmittanceCore(gains, gains, gains)
    six, T, J, v = np.zeros(6), np.eye(4), np.zeros((6, panda.nv)), np.zeros(panda.nv)
    out = (np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match=r"AdmittanceCore\.rows: A must have shape \(6, 7\), got"):
        core.rows(six, six, six, T, six, six, six, six, J, v, 0.0, True, np.zeros((6, 8)), *out)
    with pytest.raises(ValueError, match=r"AdmittanceCore\.rows: transform_tool_to_world must"):
        core.rows(six, six, six, T[:3], six, six, six, six, J, v, 0.0, True, J.copy(), *out)
    with pytest.raises(ValueError, match=r"AdmittanceCore\.rows: v must have 7 values, got 6"):
        core.rows(six, six, six, T, six, six, six, six, J, six, 0.0, True, J.copy(), *out)
