"""Infeasibility explained: the stop names the rows that cannot hold together, or the run goes on
at their least violation when asked to."""

import numpy as np

from wbc.core.stop import StopKind
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario

# torque limits at 5 % of the panda's cannot hold the arm against gravity within the joint box
WEAK_MOTORS = ["duration=1", "controller.stack.hard[1].scale=0.05"]


def test_conflicting_hard_rows_stop_with_the_rows_named():
    record = run(load_scenario("free_space_circle_torque", WEAK_MOTORS), progress=False)
    stop = record.stop
    assert stop is not None and stop.kind is StopKind.SOLVER
    assert "rows that cannot hold together" in stop.detail
    assert "torque_limits.tau" in stop.detail and "joint_limits.q" in stop.detail
    # the failing tick itself is in the time series, with solver_ok = 0 and no command
    cols = record.columns
    assert cols["solver_ok"][-1] == 0.0 and np.all(cols["solver_ok"][:-1] == 1.0)
    assert np.isnan(cols["cmd1"][-1])


def test_relax_goes_on_at_the_least_violation_and_says_so():
    relax = "controller.solver_options={hqp: {on_infeasible: relax}}"
    record = run(load_scenario("free_space_circle_torque", [*WEAK_MOTORS, relax]), progress=False)
    assert record.stop is None, record.stop_reason
    m = record.metrics
    assert m["relaxed_ticks"] > 0
    assert any("relaxed rows" in w for w in m["warnings"])
    relaxed = record.columns["solver_relaxed"] > 0
    # the relaxed ticks are marked in the time series and their commands are usable
    tau = np.abs(np.column_stack([record.columns[f"cmd{i}"] for i in range(1, 8)]))
    assert relaxed.any() and np.all(np.isfinite(tau))


def test_after_an_infeasible_tick_the_next_solve_starts_cold_and_finds_the_optimum():
    """A warm start from a failed solve is no solution: ProxSuite then reported one in zero
    iterations at x0 = -0.25, a point that is not the optimum (and on the arm took seconds)."""
    from wbc.solvers.hqp import HqpOptions, HqpSolver
    from wbc.solvers.problem import LevelRows, Problem

    def rows(name, A, b, C, lower, upper):
        return LevelRows(name, A, b, np.ones(len(b)), C, lower, upper, np.ones(len(lower)), 1.0)

    target = np.array([-1.0, 2.0, -0.5])  # the level's optimum without the hard rows
    C = np.zeros((2, 3))
    C[:, 0] = 1.0
    hard = rows("hard", np.zeros((0, 3)), np.zeros(0), C, np.array([1.0, -np.inf]),
                np.array([np.inf, 0.0]))  # x0 >= 1 and x0 <= 0: no solution  # fmt: skip
    level = rows("track", np.eye(3), target, np.zeros((0, 3)), np.zeros(0), np.zeros(0))
    problem = Problem(3, hard, [level])
    solver = HqpSolver(HqpOptions(fast_path=False))
    for _ in range(3):
        assert not solver.solve(problem).ok
    hard.lower[:], hard.upper[:] = [-1.0, -np.inf], [np.inf, 0.5]  # feasible: -1 <= x0 <= 0.5
    result = solver.solve(problem)
    assert result.ok
    # the optimum, shrunk by the regularisation eps = 1e-8 of the step: x = target / (1 + eps)
    np.testing.assert_allclose(result.x, target, atol=1e-7)
