"""Every Jacobian of the snapshot against finite differences on the manifold."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import random_configurations

from wbc.model.rpy import wrap_angle

EPS = 1e-6


def _configs(robot):
    return random_configurations(robot, 8, seed=1)


@pytest.mark.parametrize("k", range(8))
def test_tool_local_jacobian_matches_finite_differences(panda, k):
    q = _configs(panda)[k]
    snap = panda.snapshot(q, np.zeros(panda.nv))
    T0 = pin.SE3(snap.transform_tool_to_world)
    J_fd = np.zeros((6, panda.nv))
    for i in range(panda.nv):
        dq = np.zeros(panda.nv)
        dq[i] = EPS
        q1 = pin.integrate(panda.model, q, dq)
        T1 = pin.SE3(panda.snapshot(q1, np.zeros(panda.nv)).transform_tool_to_world)
        J_fd[:, i] = pin.log6(T0.inverse() * T1).vector / EPS
    np.testing.assert_allclose(snap.jacobian_tool_local, J_fd, atol=1e-5)
    R = snap.rotation_tool_to_world
    np.testing.assert_allclose(snap.jacobian_tool_world[:3], R @ J_fd[:3], atol=1e-5)
    np.testing.assert_allclose(snap.jacobian_tool_world[3:], R @ J_fd[3:], atol=1e-5)


@pytest.mark.parametrize("k", range(8))
def test_analytic_jacobian_is_derivative_of_pose(panda, k):
    q = _configs(panda)[k]
    snap = panda.snapshot(q, np.zeros(panda.nv))
    J_fd = np.zeros((6, panda.nv))
    for i in range(panda.nv):
        dq = np.zeros(panda.nv)
        dq[i] = EPS
        plus = panda.tool_pose(pin.integrate(panda.model, q, dq))
        minus = panda.tool_pose(pin.integrate(panda.model, q, -dq))
        d = plus - minus
        d[3:] = wrap_angle(d[3:])
        J_fd[:, i] = d / (2 * EPS)
    np.testing.assert_allclose(snap.jacobian_analytic, J_fd, atol=1e-6)


@pytest.mark.parametrize("k", range(8))
def test_drifts_are_time_derivatives_along_the_motion(panda, k):
    """J'q' = d/dt (J(q(t)) v) with q(t) = q (+) v t and v constant."""
    rng = np.random.default_rng(100 + k)
    q = _configs(panda)[k]
    v = rng.uniform(-1.0, 1.0, panda.nv)
    snap = panda.snapshot(q, v)
    h = 1e-6
    sp = panda.snapshot(pin.integrate(panda.model, q, v * h), v)
    sm = panda.snapshot(pin.integrate(panda.model, q, -v * h), v)
    fd_analytic = (sp.jacobian_analytic @ v - sm.jacobian_analytic @ v) / (2 * h)
    np.testing.assert_allclose(snap.drift_analytic, fd_analytic, atol=2e-5)
    fd_world = (sp.jacobian_tool_world @ v - sm.jacobian_tool_world @ v) / (2 * h)
    R = snap.rotation_tool_to_world
    drift_world = np.concatenate([R @ snap.drift_tool_local[:3], R @ snap.drift_tool_local[3:]])
    np.testing.assert_allclose(drift_world, fd_world, atol=2e-5)
    # the pose rate is J v
    np.testing.assert_allclose(snap.pose_rate_tool, snap.jacobian_analytic @ v, atol=1e-12)


def test_snapshot_is_read_only(panda):
    snap = panda.snapshot(panda.q_home, np.zeros(panda.nv))
    with pytest.raises(ValueError, match="read-only"):
        snap.jacobian_tool_local[0, 0] = 1.0
    M = snap.mass_matrix
    np.testing.assert_allclose(M, M.T, atol=0)
    assert np.all(np.linalg.eigvalsh(M) > 0)
