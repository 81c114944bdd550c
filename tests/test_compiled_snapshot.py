"""The compiled snapshot (``src/snapshot.cpp``) against finite differences and small references.

Along the motion ``q(t) = q0 (+) v t`` (no joint acceleration) the snapshot's Jacobians give the
tool's velocities, and its drift terms their time derivatives (Solanes eq. 3-4): both are checked
by central differences of the tool pose computed here with Pinocchio's Python bindings.
Central differences at ``eps`` are exact to ``O(eps^2)``: tolerances ``1e-6`` relative at
``eps = 1e-5`` s for first derivatives and ``1e-4`` at ``eps = 1e-4`` s for second ones.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import configuration_at_angles

from wbc.model import rpy
from wbc.model.robot import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def tool_pose(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    oMf = data.oMf[robot.tool_frame_id]
    return oMf.translation.copy(), oMf.rotation.copy()


def state(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.q_home + rng.uniform(-0.3, 0.3, robot.nv)
    v = rng.uniform(-0.5, 0.5, robot.nv)  # [rad/s]
    return q, v


@pytest.mark.parametrize("seed", range(4))
def test_velocities_are_the_time_derivatives_of_the_pose(panda, seed):
    q, v = state(panda, seed)
    snap = panda.snapshot(q, v)
    eps = 1e-5  # [s]
    (p_up, R_up), (p_dn, R_dn) = (
        tool_pose(panda, pin.integrate(panda.model, q, s * eps * v)) for s in (1, -1)
    )
    p_dot = (p_up - p_dn) / (2 * eps)
    w_world = pin.log3(R_up @ R_dn.T) / (2 * eps)
    rpy_dot = (rpy.rpy_from_rotation(R_up) - rpy.rpy_from_rotation(R_dn)) / (2 * eps)
    np.testing.assert_allclose(
        snap.jacobian_tool_world @ v, np.r_[p_dot, w_world], rtol=1e-6, atol=1e-9
    )
    np.testing.assert_allclose(snap.jacobian_analytic @ v, np.r_[p_dot, rpy_dot], rtol=1e-6,
                               atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(snap.pose_rate_tool, np.r_[p_dot, rpy_dot], rtol=1e-6, atol=1e-9)
    p, R = tool_pose(panda, q)
    np.testing.assert_allclose(
        snap.pose_tool, np.r_[p, rpy.rpy_from_rotation(R)], rtol=0, atol=1e-14
    )
    R_blocks = np.kron(np.eye(2), R)
    np.testing.assert_allclose(snap.jacobian_tool_world, R_blocks @ snap.jacobian_tool_local,
                               rtol=0, atol=1e-14)  # fmt: skip


@pytest.mark.parametrize("seed", range(4))
def test_drift_is_the_time_derivative_of_the_analytic_velocity(panda, seed):
    """``J_A-dot v`` at ``qdd = 0``: the derivative of ``J_A(q(t)) v`` along ``q(t)``."""
    q, v = state(panda, seed)
    snap = panda.snapshot(q, v)
    eps = 1e-4  # [s]
    up, dn = (panda.snapshot(pin.integrate(panda.model, q, s * eps * v), v) for s in (1, -1))
    derivative = (up.jacobian_analytic @ v - dn.jacobian_analytic @ v) / (2 * eps)
    np.testing.assert_allclose(snap.drift_analytic, derivative, rtol=1e-4, atol=1e-7)


def test_mass_matrix_and_bias_are_the_dynamics(panda):
    q, v = state(panda, 7)
    snap = panda.snapshot(q, v)
    data = panda.model.createData()
    M = pin.crba(panda.model, data, q)
    np.testing.assert_allclose(snap.mass_matrix, np.triu(M) + np.triu(M, 1).T, rtol=0, atol=1e-14)
    h = pin.rnea(panda.model, data, q, v, np.zeros(panda.nv))
    np.testing.assert_allclose(snap.nonlinear_effects, h, rtol=1e-12, atol=1e-12)


def test_jacobian_error_scales_each_entry(panda):
    q, v = state(panda, 3)
    err = np.random.default_rng(0).uniform(-0.2, 0.2, (6, panda.nv))
    exact, wrong = panda.snapshot(q, v), panda.snapshot(q, v, jacobian_error=err)
    np.testing.assert_array_equal(wrong.jacobian_tool_local, exact.jacobian_tool_local * (1 + err))


def test_snapshot_is_deterministic_and_owns_fresh_arrays(panda):
    q, v = state(panda, 1)
    a, b = panda.snapshot(q, v), panda.snapshot(q, v)
    assert a.jacobian_tool_world is not b.jacobian_tool_world
    for name in ("jacobian_tool_world", "jacobian_analytic", "drift_analytic", "mass_matrix"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert not getattr(a, name).flags.writeable


def test_singular_angles_raise_a_named_error(panda):
    """At pitch = +-pi/2 the angle rates are undefined: RpySingularity, no garbage."""
    q = configuration_at_angles(panda, [0.3, np.pi / 2, -0.2])  # pitch exactly pi/2
    with pytest.raises(rpy.RpySingularity):
        panda.snapshot(q, np.zeros(panda.nv))
