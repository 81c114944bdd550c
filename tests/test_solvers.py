"""The three solvers on the same stacks: agreement, strict priority, inequalities."""

import numpy as np
import pytest
from helpers import random_configurations

from wbc.control.formulation import build_formulation
from wbc.control.references import FixedPose
from wbc.control.stack import StackSpec, build_stack
from wbc.control.tasks import TaskContext
from wbc.solvers import SOLVERS


def make_stack(robot, levels, hard=(), formulation="acceleration", reference=None):
    ref = reference or FixedPose(
        robot.tool_pose(robot.q_home) + np.array([0.05, 0, -0.05, 0, 0, 0])
    )
    ctx = TaskContext(robot, build_formulation(formulation, robot.nv), 0.02, {"path": ref})
    spec = StackSpec.model_validate(
        {"formulation": formulation, "hard": list(hard), "levels": [{"tasks": t} for t in levels]}
    )
    return build_stack(spec, ctx, "<test>")


def random_states(robot, n, seed, sigma_min=0.05):
    """Seeded random states away from singularities (smallest singular value of J_n)."""
    rng = np.random.default_rng(seed)
    out = []
    for q in random_configurations(robot, 10 * n, seed):
        J = robot.snapshot(q, np.zeros(robot.nv)).jacobian_tool_local
        if np.linalg.svd(J, compute_uv=False)[-1] > sigma_min:
            out.append((q, rng.uniform(-0.5, 0.5, robot.nv)))
        if len(out) == n:
            return out
    raise AssertionError("not enough well-conditioned configurations")


TRACK = {"type": "pose_tracking", "kp": 3.0, "kv": 5.0}
TRACK_XYZ = {"type": "pose_tracking", "axes": ["x", "y", "z"], "kp": 3.0, "kv": 5.0}
POSTURE = {"type": "posture", "kp": 1.0, "kv": 0.5}
SIGMA_MIN = 0.05  # [-] smallest singular value of J_n at the random states


@pytest.mark.parametrize("formulation", ["acceleration", "torque"])
def test_hqp_equals_nullspace_on_equality_stacks(panda, formulation):
    """Without regularisation the cascade is the exact hierarchy, the pseudoinverse recursion's
    point to round-off (1e-9); its default eps = 1e-8 moves the point by about eps / s^2 of it,
    s >= SIGMA_MIN the smallest singular value of J_n at the states drawn."""
    stack = make_stack(panda, [[TRACK], [POSTURE]], formulation=formulation)
    Hqp = SOLVERS.get("hqp")
    exact, default = Hqp(Hqp.Options(regularization=0.0)), Hqp()
    ns = SOLVERS.get("nullspace")()
    eps = default.options.regularization
    for q, v in random_states(panda, 10, seed=3, sigma_min=SIGMA_MIN):
        problem = stack.build(panda.snapshot(q, v))
        a, b, c = exact.solve(problem), ns.solve(problem), default.solve(problem)
        assert a.ok and b.ok and c.ok
        scale = 1.0 + np.abs(b.x).max()
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(c.x, b.x, rtol=0, atol=eps / SIGMA_MIN**2 * scale)


def test_strict_priority_holds_for_hqp_and_nullspace_not_weighted(panda, capsys):
    """Level 1 alone vs level 1 with conflicting lower levels: its residual must not move."""
    # level 2 asks for a different position: it conflicts with level 1 through the redundancy
    other = FixedPose(panda.tool_pose(panda.q_home) + np.array([-0.1, 0.1, 0.1, 0, 0, 0]))
    alone = make_stack(panda, [[TRACK_XYZ]])
    ctx_levels = [
        [TRACK_XYZ],
        [dict(POSTURE, kp=50.0)],
        [dict(TRACK, name="other", reference="other")],
    ]
    ctx = TaskContext(panda, build_formulation("acceleration", panda.nv), 0.02,
                      {"path": alone.level_tasks[0][0].reference, "other": other})  # fmt: skip
    spec = StackSpec.model_validate({"levels": [{"tasks": t} for t in ctx_levels]})
    full = build_stack(spec, ctx, "<test>")
    worst = {}
    for name in ("hqp", "nullspace", "weighted"):
        solver_alone, solver_full = SOLVERS.get(name)(), SOLVERS.get(name)()
        worst[name] = 0.0
        for q, v in random_states(panda, 8, seed=5):
            snap = panda.snapshot(q, v)
            r_alone = solver_alone.solve(alone.build(snap))
            p_full = full.build(snap)
            r_full = solver_full.solve(p_full)
            lv1 = p_full.levels[0]
            # level 1 is feasible (3 rows, 7 joints): its residual is zero up to tolerance
            achieved_alone = lv1.A @ r_alone.x
            achieved_full = lv1.A @ r_full.x
            worst[name] = max(worst[name], float(np.abs(achieved_full - achieved_alone).max()))
            assert r_full.residual_eq[0] == pytest.approx(
                float(np.linalg.norm(achieved_full - lv1.b))
            )
    assert worst["hqp"] < 1e-6
    assert worst["nullspace"] < 1e-9
    # the weighted QP only approximates priority: level 1 moves (weights 1e6 : 1e3 : 1)
    assert worst["weighted"] > 1e-4
    assert worst["weighted"] > 1e3 * worst["hqp"]
    with capsys.disabled():
        print(f"\nlevel-1 change from lower levels [m/s^2]: {worst}")


def test_solvers_report_residuals_status_and_time(panda):
    stack = make_stack(panda, [[TRACK], [POSTURE]], hard=[{"type": "joint_limits"}])
    problem = stack.build(panda.snapshot(panda.q_home, np.zeros(panda.nv)))
    for name in SOLVERS.names():
        res = SOLVERS.get(name)().solve(problem)
        assert res.ok, res.message
        assert res.residual_eq.shape == (2,)
        assert res.solve_us > 0
    res = SOLVERS.get("nullspace")().solve(problem)
    assert res.details.ignored_inequality_rows == panda.nv


def test_qp_solvers_respect_hard_bounds_nullspace_does_not(panda):
    """A posture far outside the acceleration bounds: only the QPs keep the bounds."""
    far = np.clip(panda.q_home + 3.0, panda.q_min, panda.q_max).tolist()
    posture = dict(POSTURE, kp=400.0, q0=far)
    limits = {"type": "joint_limits", "position": False, "velocity": False}
    stack = make_stack(panda, [[posture]], hard=[limits])
    problem = stack.build(panda.snapshot(panda.q_home, np.zeros(panda.nv)))
    for name in ("hqp", "weighted"):
        res = SOLVERS.get(name)().solve(problem)
        assert np.all(np.abs(res.x) <= panda.a_max + 1e-6), name
        assert res.hard_violation < 1e-6
    res = SOLVERS.get("nullspace")().solve(problem)
    assert np.any(np.abs(res.x) > panda.a_max + 1.0)
    assert res.hard_violation > 1.0


def test_hqp_inequality_level_is_a_real_inequality(panda):
    """Joint limits as a *level*: inactive rows do not pull the solution."""
    stack = make_stack(panda, [[{"type": "joint_limits"}], [TRACK], [POSTURE]])
    ns_like = make_stack(panda, [[TRACK], [POSTURE]])
    snap = panda.snapshot(panda.q_home, np.zeros(panda.nv))
    a = SOLVERS.get("hqp")().solve(stack.build(snap))
    b = SOLVERS.get("hqp")().solve(ns_like.build(snap))
    np.testing.assert_allclose(a.x, b.x, atol=1e-6)


def test_the_hqp_fast_path_gives_the_qp_optimum_and_falls_back_when_a_bound_binds(panda):
    """Where no inequality binds, the equality-only optimum is the QP's; where one would be
    violated, the level runs its QP and the bound holds."""
    hard = [{"type": "joint_limits", "horizon": 0.2}]
    stack = make_stack(panda, [[TRACK], [POSTURE]], hard=hard)
    fast = SOLVERS.get("hqp")()
    full = SOLVERS.get("hqp")(SOLVERS.get("hqp").Options(fast_path=False))
    no_qp = 0
    for q, v in random_states(panda, 10, seed=5):
        problem = stack.build(panda.snapshot(q, 0.1 * v))
        a, b = fast.solve(problem), full.solve(problem)
        assert a.ok and b.ok
        no_qp += a.details.qp_levels == 0
        np.testing.assert_allclose(a.x, b.x, atol=1e-7 * (1.0 + np.abs(b.x).max()))
    assert no_qp >= 5  # the fast path did apply
    # a joint at full speed towards its upper limit, close to it: the box on q'' binds
    q = panda.q_home.copy()
    q[3] = panda.q_max[3] - 0.02
    v = np.zeros(panda.nv)
    v[3] = 0.8 * panda.v_max[3]
    problem = stack.build(panda.snapshot(q, v))
    hard_rows = problem.hard
    a, b = fast.solve(problem), full.solve(problem)
    assert a.ok and a.details.qp_levels >= 1  # fell back to ProxSuite
    cx = hard_rows.C @ a.x
    assert np.all(cx <= hard_rows.upper + 1e-9) and np.all(cx >= hard_rows.lower - 1e-9)
    # without the bound the equality optimum would cross it
    unbounded = make_stack(panda, [[TRACK], [POSTURE]])
    free = SOLVERS.get("hqp")().solve(unbounded.build(panda.snapshot(q, v))).x
    assert free[3] > hard_rows.upper[3] + 1e-3
    np.testing.assert_allclose(a.x, b.x, atol=1e-6 * (1.0 + np.abs(b.x).max()))
