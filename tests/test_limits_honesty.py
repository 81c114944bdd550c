"""Limits are judged on what the plant did, with every solver, and said where a reader looks."""

import html
import json
import warnings

import numpy as np
import pytest

from wbc.runs.metrics import PLANT_LIMIT_TOLERANCE, limit_excess
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.solvers import SOLVERS, build_solver
from wbc.solvers.problem import LevelRows, Problem
from wbc.viz.artifacts import write_run

# Issue 21, item 7: static_press started with joint 4 0.13 rad inside its upper limit, 100 ticks
# (2 s at 50 Hz). hqp reported success with no warning while joint 4 stood past its limit: the
# solver's limit rows held (hard_violation_max ~1e-9), the joint did not.
NEAR_LIMIT = ["duration=2", "initial.q=[0, -0.35, 0, -0.2, 0, 2.1, 0]"]


@pytest.fixture(scope="module")
def near_limit_runs():
    return {s: run(load_scenario("static_press", NEAR_LIMIT), s, progress=False) for s in SOLVERS}


@pytest.mark.parametrize("solver", list(SOLVERS))
def test_a_joint_past_its_limit_is_measured_and_warned_with_every_solver(solver, near_limit_runs):
    record = near_limit_runs[solver]
    m = record.metrics
    q4 = record.columns["q4"]
    past = np.count_nonzero(q4 - record.robot.q_max[3] > PLANT_LIMIT_TOLERANCE)
    assert past > 0  # the reproduction: the plant's joint 4 went past its upper limit
    assert m["joint_limit_excess_joint"] == "panda_joint4"
    excess = float(np.max(q4 - record.robot.q_max[3]))
    assert m["joint_limit_excess_max_rad"] == pytest.approx(excess)
    assert m["joint_limit_excess_ticks"] >= past
    t = record.columns["t"][int(np.argmax(q4))]
    assert m["joint_limit_excess_t_s"] == pytest.approx(t)
    line = next(w for w in m["warnings"] if "past its upper position limit" in w)
    assert line.startswith("joint limits: joint 4 (panda_joint4) went ")
    assert f"{1e3 * excess:.4g} mrad" in line and f"at t = {t:.3f} s" in line
    assert f"of {record.columns['t'].size} ticks" in line


def test_hqp_says_why_its_rows_held_while_the_joint_did_not(near_limit_runs):
    m = near_limit_runs["hqp"].metrics
    assert m["hard_violation_max"] < 1e-6  # the rows held: the old check saw nothing
    line = next(w for w in m["warnings"] if "position limit" in w)
    assert "limit rows bound the motion it predicts for the next control period" in line
    assert "a joint_limits margin [rad] keeps the joints clear of their limits" in line


def test_the_margin_the_warning_suggests_keeps_the_joint_inside():
    sets = [*NEAR_LIMIT, "controller.stack.hard[0].margin=0.005"]
    m = run(load_scenario("static_press", sets), "hqp", progress=False).metrics
    assert m["joint_limit_excess_max_rad"] == 0.0
    assert not any("position limit" in w for w in m["warnings"])


def test_a_run_within_its_limits_writes_zero_excess_and_no_limit_warning():
    m = run(load_scenario("free_space_circle", ["duration=0.5"]), progress=False).metrics
    assert m["joint_limit_excess_max_rad"] == 0.0 and m["joint_limit_excess_ticks"] == 0
    assert m["joint_velocity_excess_max_rad_s"] == 0.0
    assert "joint_limit_excess_joint" not in m
    assert not any("limit" in w for w in m["warnings"])


def test_the_limit_warning_reaches_metrics_json_and_the_report(near_limit_runs, tmp_path):
    out = write_run(near_limit_runs["hqp"], tmp_path / "run", artifacts=False)
    written = json.loads((out / "metrics.json").read_text())
    assert written["joint_limit_excess_joint"] == "panda_joint4"
    line = next(w for w in written["warnings"] if "position limit" in w)
    page = (out / "report.html").read_text()
    assert html.escape(line) in page
    assert "joint_limit_excess_max_rad" in page


def test_limit_excess_counts_ticks_names_the_side_and_ignores_nan():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    values = np.array([[0.0, 0.5], [1.2, 0.5], [np.nan, -2.5], [0.0, 0.5]])
    hit = limit_excess(t, values, np.array([-1.0, -2.0]), np.array([1.0, np.inf]), 1e-9)
    assert hit.joint == 1 and hit.t == 0.2 and hit.limit == -2.0
    assert hit.excess == pytest.approx(0.5) and hit.ticks == 2 and hit.n == 4
    assert limit_excess(t, np.zeros((4, 2)), -np.ones(2), np.ones(2), 1e-9) is None


# Issue 21, item 14: the main job ended on "violated the hard limits by 0.323 task units", with
# no word that this is what the pseudoinverse scheme does. Joint 2's commanded acceleration goes
# past its 7.5 rad/s^2 at t = 7.44 s; the joints themselves stay within their limits.
def test_the_main_job_says_what_the_nullspace_scheme_cannot_enforce_in_real_units():
    record = run(load_scenario("solanes2018_obstacle_midpoint", ["duration=7.5"]), progress=False)
    m = record.metrics
    assert record.solver == "nullspace" and m["completed"]
    assert m["joint_limit_excess_max_rad"] == 0.0 and m["joint_velocity_excess_max_rad_s"] == 0.0
    assert m["joint_acceleration_excess_joint"] == "panda_joint2"
    assert m["joint_acceleration_excess_max_rad_s2"] == pytest.approx(0.323, abs=5e-4)
    (line,) = [w for w in m["warnings"] if "cannot enforce hard limits" in w]
    assert "task units" not in line
    assert "the pseudoinverse scheme of Solanes eq. 7-8 has no inequalities" in line
    assert "commanded acceleration of joint 2 (panda_joint2) reached 7.823 rad/s^2" in line
    assert "0.323 rad/s^2 above its limit of 7.5 rad/s^2 at t = 7.440 s" in line
    assert "positions and velocities stayed within their limits" in line
    assert line.endswith("Use --solver hqp to enforce the hard limits.")


# Issue 21, item 18: the test command let "RuntimeWarning: invalid value encountered in matmul"
# through from wbc/control/problem.py: the residuals of a failed solve were taken on its inf rows.
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_failed_solve_on_non_finite_rows_gives_nan_residuals_without_a_runtime_warning(bad):
    n = 4
    A = np.eye(n)
    A[2, 1] = bad

    def level(name, A, b):
        m = A.shape[0]
        return LevelRows(name, A, b, np.ones(m), np.zeros((0, n)), np.zeros(0), np.zeros(0),
                         np.ones(0), 1.0)  # fmt: skip

    levels = [level("tracking", np.eye(n), np.ones(n)), level("posture", A, np.ones(n))]
    problem = Problem(n, level("hard", np.zeros((0, n)), np.zeros(0)), levels)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        result = build_solver("nullspace", {}, "<test>").solve(problem)
    assert not result.ok
    assert result.residual_eq[0] == pytest.approx(2.0) and np.isnan(result.residual_eq[1])
    assert result.residual_in.tolist() == [0.0, 0.0] and result.hard_violation == 0.0
