"""Solanes 4.6.2: when level 1 loses rank the operation is aborted with a named safety stop.

Level 1's rows (equalities and active sliding-mode inequality rows) must be independent; at a
singular configuration or with two rows asking the same thing they are not, and no command can
guarantee them all.
"""

from __future__ import annotations

import numpy as np
import pytest

from wbc.control.controller import RANK_TOLERANCE, level_rank
from wbc.core.stop import StopKind
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

SOLVERS = ["nullspace", "hqp", "weighted"]
UR5_STRETCHED = "[0.0, -1.2, 0.0, -1.571, -1.571, 0.0]"  # [rad] the elbow straight


def test_level_rank_ignores_inactive_rows_and_row_scales():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((3, 7))
    rank, rows, s_min = level_rank(A)
    assert (rank, rows) == (3, 3) and s_min > RANK_TOLERANCE
    # an inactive inequality row is a zero row: not counted
    assert level_rank(np.vstack([A, np.zeros((2, 7))]))[:2] == (3, 3)
    # a row scaled by a gain of 1e-6 is still independent
    scaled = A.copy()
    scaled[0] *= 1e-6
    assert level_rank(scaled)[:2] == (3, 3)
    # a row repeated with another gain is not
    rank, rows, s_min = level_rank(np.vstack([A, 250.0 * A[1]]))
    assert (rank, rows) == (3, 4) and s_min < 1e-12
    # more rows than unknowns
    assert level_rank(rng.standard_normal((8, 7)))[:2] == (7, 8)


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_stretched_arm_aborts_the_six_row_level(solver):
    """The UR5 with its elbow straight: the six tracking rows have rank 5 (elbow singularity)."""
    scenario = load_scenario(
        "free_space_circle",
        ["robot=ur5", f"initial.q={UR5_STRETCHED}", "duration=1", f"controller.solver={solver}"],
    )
    session = Session(scenario)
    session.reset()
    assert not session.step()
    stop = session.stop
    assert stop.kind is StopKind.RANK_LOSS and stop.t == 0.0
    assert "level 1 (tracking) lost rank: 5 independent rows of the 6" in stop.detail
    assert stop.value < stop.limit == RANK_TOLERANCE


TWO_ROWS = (
    "controller.stack={{formulation: acceleration, levels: [{{name: force, tasks: ["
    "{{name: first, type: pose_tracking, reference: path, axes: [z]}}, "
    "{{name: second, type: pose_tracking, reference: path, axes: [{second}], kp: 9.0}}]}}, "
    "{{name: posture, tasks: [{{type: posture}}]}}]}}"
)


@pytest.mark.parametrize("solver", SOLVERS)
def test_two_rows_asking_for_the_same_axis_abort_but_two_axes_do_not(solver):
    same = Session(load_scenario("free_space_circle", [
        "duration=1", f"controller.solver={solver}", TWO_ROWS.format(second="z")]))  # fmt: skip
    same.reset()
    assert not same.step()
    assert same.stop.kind is StopKind.RANK_LOSS
    assert "1 independent rows of the 2" in same.stop.detail
    other = Session(load_scenario("free_space_circle", [
        "duration=1", f"controller.solver={solver}", TWO_ROWS.format(second="x")]))  # fmt: skip
    other.reset()
    for _ in range(10):
        assert other.step(), other.stop_reason


def test_the_check_can_be_turned_off():
    """With no tolerance the dependent rows go to the solver (which copes in least squares)."""
    session = Session(load_scenario("free_space_circle", [
        "duration=1", "controller.solver=nullspace", TWO_ROWS.format(second="z")]))  # fmt: skip
    session.controller.rank_tolerance = None
    session.reset()
    assert session.step(), session.stop_reason
