"""The compiled rows of the built-in tasks against their laws, written here in NumPy.

``joint_limits`` (``src/joint_limits.cpp``): the box on the joint accelerations of
:class:`wbc.control.tasks.limits.JointLimits`, computed by the vectorised formulas below over seeded
random states that reach every branch (inside, near and beyond the limits, fast and at rest):
equal to round-off (the same operations, ``1e-12`` relative). A joint that moves by the bounds'
acceleration for one control period stays within its velocity limit and, with the look-ahead's
constant acceleration, within its position limits: checked by integrating the step.
"""

from __future__ import annotations

import numpy as np
import pytest

from wbc.control.formulation import build_formulation
from wbc.control.stack import StackSpec, build_stack
from wbc.control.tasks import TaskContext
from wbc.model.robot import load_robot

DT = 0.02  # [s] control period


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def joint_limits_task(robot, **params):
    ctx = TaskContext(robot, build_formulation("acceleration", robot.nv), DT, {})
    spec = StackSpec.model_validate(
        {
            "formulation": "acceleration",
            "hard": [{"type": "joint_limits", **params}],
            "levels": [{"tasks": [{"type": "posture"}]}],
        }
    )
    stack = build_stack(spec, ctx, "<test>")
    return stack.tasks[0]


def reference_bounds(robot, q, v, horizon=0.2, margin=0.0, braking=0.5):
    """The box of the JointLimits docstring, vectorised."""
    T = max(horizon, DT)
    q_min, q_max = robot.q_min + margin, robot.q_max - margin
    a_max = np.where(robot.a_max > 0, robot.a_max, np.inf)
    lo = 2.0 / T**2 * (q_min - q - v * T)
    hi = 2.0 / T**2 * (q_max - q - v * T)
    brake = 2.0 * braking * a_max
    v_up = np.sqrt(brake * np.maximum(q_max - q - v * DT, 0.0))
    v_lo = -np.sqrt(brake * np.maximum(q + v * DT - q_min, 0.0))
    hi = np.minimum(hi, (v_up - v) / DT)
    lo = np.maximum(lo, (v_lo - v) / DT)
    lo = np.maximum(lo, (-robot.v_max - v) / DT)
    hi = np.minimum(hi, (robot.v_max - v) / DT)
    lo = np.clip(lo, -a_max, a_max)
    hi = np.clip(hi, -a_max, a_max)
    crossed = lo > hi
    brake_hard = np.where(v > 0, hi, lo)
    lo, hi = np.where(crossed, brake_hard, lo), np.where(crossed, brake_hard, hi)
    return lo, hi, np.minimum(q - q_min, q_max - q)


def states(robot, n, seed):
    """Positions across and beyond the range, velocities up to twice the limit."""
    rng = np.random.default_rng(seed)
    span = robot.q_max - robot.q_min
    for _ in range(n):
        q = robot.q_min + rng.uniform(-0.05, 1.05, robot.nv) * span
        v = rng.uniform(-2.0, 2.0, robot.nv) * robot.v_max * rng.choice([0.0, 0.1, 1.0])
        yield q, v


@pytest.mark.parametrize("seed", range(3))
def test_joint_limit_bounds_are_the_law(panda, seed):
    task = joint_limits_task(panda)
    crossed = 0
    for q, v in states(panda, 300, seed):
        snap = panda.snapshot(q, v)
        task.compute(snap)
        lo, hi, err = reference_bounds(panda, q, v)
        np.testing.assert_allclose(task.lower, lo, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(task.upper, hi, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(task.error, err, rtol=1e-12, atol=1e-15)
        assert np.all(task.lower <= task.upper)
        crossed += int(np.sum(task.lower == task.upper))
    assert crossed > 0  # the collapsed box was reached


def test_one_period_inside_the_bounds_keeps_the_limits(panda):
    """From inside the limits, any qdd in the box keeps |v+| <= v_max and q+ within the range.

    After one period at the box's acceleration the velocity is ``v + qdd dt``; the position
    bound holds for the look-ahead's constant acceleration and the braking bound for the step.
    """
    task = joint_limits_task(panda)
    rng = np.random.default_rng(4)
    span = panda.q_max - panda.q_min
    for _ in range(500):
        q = panda.q_min + rng.uniform(0.02, 0.98, panda.nv) * span
        v = rng.uniform(-0.3, 0.3, panda.nv) * panda.v_max
        task.compute(panda.snapshot(q, v))
        for qdd in (task.lower, task.upper):
            v_next = v + qdd * DT
            assert np.all(np.abs(v_next) <= panda.v_max * (1 + 1e-12))
            q_next = q + v * DT + 0.5 * qdd * DT**2
            assert np.all(q_next <= panda.q_max + 1e-12)
            assert np.all(q_next >= panda.q_min - 1e-12)


def test_only_the_declared_limits_shape_the_box(panda):
    task = joint_limits_task(panda, position=False, velocity=False)
    q, v = panda.q_home, np.zeros(panda.nv)
    task.compute(panda.snapshot(q, v))
    np.testing.assert_array_equal(task.upper, panda.a_max)
    np.testing.assert_array_equal(task.lower, -panda.a_max)
