"""The admittance row (Solanes 2018 eq. 44) against the paper's formula, computed independently.

With unit ``M_d``, zero ``C_d``, ``K_d``, ``F_z,ref`` and no wrench, eq. (44) reads
``J_n q'' = p''_n,ref - J_n' q'`` with ``p''_n,ref = (LR)^-1 (p''_ref - L' R J_n q')`` (text under
eq. 43) kept on x, y, gamma (eq. 42). Here ``L'`` is a central finite difference of ``L(rho(t))``
along the tool's actual motion ``q(t) = q (+) v t``, and ``(LR)^-1`` a numerical inverse.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wbc.model import rpy
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

KEEP = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 1.0])  # eq. (41)-(42)


def _blocks(a, b):
    out = np.zeros((6, 6))
    out[:3, :3], out[3:, 3:] = a, b
    return out


def _L_and_R(robot, q):
    R = robot.snapshot(q, np.zeros(robot.nv), 0.0).rotation_tool_to_world
    E = rpy.rates_matrix(rpy.rpy_from_rotation(R))
    return _blocks(np.eye(3), np.linalg.inv(E)), _blocks(R, R)


@pytest.fixture(scope="module")
def cac():
    overrides = [
        "controller.stack.levels[0].tasks[0].mass=[1, 1, 1, 1, 1, 1]",
        "controller.stack.levels[0].tasks[0].damping=[0, 0, 0, 0, 0, 0]",
        "controller.stack.levels[0].tasks[0].stiffness=[0, 0, 0, 0, 0, 0]",
        "controller.stack.levels[0].tasks[0].force_z=0.0",
    ]
    session = Session(load_scenario("solanes2018_cac_obstacles", overrides))
    (task,) = [t for t in session.stack.tasks if t.name == "admittance"]
    return session, task


def test_eq44_reference_acceleration_uses_the_tools_actual_angle_rates(cac):
    session, task = cac
    robot = session.robot
    rng = np.random.default_rng(1)
    q = pin.integrate(robot.model, session.q0, 0.3 * rng.standard_normal(robot.nv))
    v = 0.8 * rng.standard_normal(robot.nv)  # [rad/s] the tool turns about all three axes
    t = 5.0  # [s] on the circle: a non-zero reference acceleration
    snap = robot.snapshot(q, v, t, np.zeros(6))
    task.compute(snap)

    h = 1e-6  # [s]
    Lp, _ = _L_and_R(robot, pin.integrate(robot.model, q, v * h))
    Lm, _ = _L_and_R(robot, pin.integrate(robot.model, q, -v * h))
    L, R6 = _L_and_R(robot, q)
    L_dot = (Lp - Lm) / (2 * h)
    twist_world = R6 @ (snap.jacobian_tool_local @ v)  # R J_n q'
    ref_dd = task.reference.evaluate(t)[2]
    pdd_n = KEEP * (np.linalg.inv(L @ R6) @ (ref_dd - L_dot @ twist_world))
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v, np.zeros(robot.nv))
    fid = robot.tool_frame_id
    drift = pin.getFrameAcceleration(robot.model, data, fid, pin.ReferenceFrame.LOCAL).vector
    expected = pdd_n - drift  # eq. (44) with M_d = I, C_d = K_d = 0, Delta F = 0
    atol = 1e-7  # [m/s^2, rad/s^2]: the finite difference's O(h^2) and round-off, well inside
    np.testing.assert_allclose(task.b, expected, rtol=0, atol=atol)
    # the L' term is resolved by the test: leaving it out (the former approximation) would miss
    # the kept gamma row by a thousand times the tolerance
    without = KEEP * (np.linalg.inv(L @ R6) @ ref_dd) - drift
    assert abs(without[5] - expected[5]) > 1e3 * atol
