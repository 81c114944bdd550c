"""A task written in Python, the way a user adds one, beside the compiled built-in tasks.

The task here is the posture law of Solanes eq. (38), ``qdd = kp (q0 - q) - kv v``, with its rows
in NumPy (``wbc.cli.bench.PythonPosture``, which the bench times as the slower path), registered
under a name of its own. It writes its rows into the views of the
stack's buffers it is given (``bind``), the same buffers the compiled tasks write into from C++,
which the compiled solvers read in place. So in a stack with a compiled tracking task it must
give every solver the command the compiled ``posture`` gives (the same rows: to round-off of the
two products, 1e-12 relative), pass the contract checker, and see its rows change every tick.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import random_configurations

from wbc.cli.bench import PythonPosture
from wbc.control.formulation import build_formulation
from wbc.control.references import FixedPose
from wbc.control.stack import StackSpec, build_stack
from wbc.control.tasks import TASKS, TaskContext
from wbc.runs.checker import check_task
from wbc.solvers import SOLVERS

NAME = "posture_in_numpy"


@pytest.fixture
def python_task():
    """Registered for one test, then removed (the registry is the process's)."""
    TASKS.register(NAME)(PythonPosture)
    try:
        yield NAME
    finally:
        TASKS._items.pop(NAME)


def stack_with(robot, posture: str):
    ref = FixedPose(robot.tool_pose(robot.q_home) + np.array([0.05, 0, -0.05, 0, 0, 0]))
    ctx = TaskContext(robot, build_formulation("acceleration", robot.nv), 0.02, {"path": ref})
    spec = StackSpec.model_validate(
        {
            "hard": [{"type": "joint_limits"}],
            "levels": [
                {"tasks": [{"type": "pose_tracking", "axes": ["x", "y", "z"], "kp": 3.0}]},
                {"tasks": [{"type": posture, "kp": 2.0, "kv": 1.0}]},
            ],
        }
    )
    return build_stack(spec, ctx, "<test>")


def test_a_python_task_passes_the_contract_checker(python_task):
    check_task(python_task)


@pytest.mark.parametrize("solver", ["hqp", "nullspace", "weighted"])
def test_a_python_task_gives_every_compiled_solver_the_compiled_task_s_command(
    panda, python_task, solver
):
    ours, theirs = stack_with(panda, python_task), stack_with(panda, "posture")
    a, b = SOLVERS.get(solver)(), SOLVERS.get(solver)()
    rng = np.random.default_rng(7)
    previous = None
    for q in random_configurations(panda, 8, seed=11):
        snap = panda.snapshot(q, rng.uniform(-0.5, 0.5, panda.nv))
        pa, pb = ours.build(snap), theirs.build(snap)
        np.testing.assert_allclose(pa.levels[1].b, pb.levels[1].b, rtol=1e-12, atol=1e-12)
        if previous is not None:  # its rows are read where it wrote them, every tick
            assert not np.array_equal(pa.levels[1].b, previous)
        previous = pa.levels[1].b.copy()
        ra, rb = a.solve(pa), b.solve(pb)
        assert ra.ok and rb.ok
        scale = 1.0 + np.abs(rb.x).max()
        np.testing.assert_allclose(ra.x, rb.x, rtol=0, atol=1e-12 * scale)


def test_the_bench_times_the_python_task_at_the_states_in_contact():
    """What ``wbc bench`` reports of the slower path (its figures are measured, not asserted)."""
    from wbc.cli.bench import bench_python_task

    res = bench_python_task(ticks=5)
    assert res["ticks"] == 5
    assert res["compiled_median_us"] > 0 and res["python_median_us"] > 0
