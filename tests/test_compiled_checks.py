"""The compiled checks of a tick's solution against NumPy: level residuals and singular values.

``ProblemCore.residuals`` (``src/problem_rows.cpp``) is ``||A x - b||`` and the norm of the
violation of ``lower <= C x <= upper`` per level, read from the problem's arrays in place;
``singular_values`` the one-sided Jacobi sweeps of ``src/nullspace.cpp``. Both against NumPy
(``np.linalg.norm``, ``np.linalg.svd``) over seeded random levels: equal to round-off,
``1e-12`` relative to the largest value.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from wbc._core import singular_values

from wbc.control.controller import level_rank
from wbc.solvers.problem import LevelRows, Problem


def random_level(rng, n):
    m_eq, m_in = rng.integers(0, 8, 2)
    A, b = rng.normal(size=(m_eq, n)), rng.normal(size=m_eq)
    C = rng.normal(size=(m_in, n))
    lower = rng.normal(size=m_in) - rng.uniform(0, 1, m_in)
    upper = lower + rng.uniform(0, 2, m_in)
    lower[rng.random(m_in) < 0.3] = -np.inf  # one-sided rows
    return A, b, C, lower, upper


def as_rows(name, A, b, C, lower, upper):
    return LevelRows(name, A, b, np.ones(len(b)), C, lower, upper, np.ones(len(lower)), 1.0)


@pytest.mark.parametrize("seed", range(5))
def test_level_residuals_are_the_norms_of_the_residual_and_the_violation(seed):
    rng = np.random.default_rng(seed)
    n = 14
    levels = [random_level(rng, n) for _ in range(4)]
    hard = random_level(rng, n)
    problem = Problem(
        n, as_rows("hard", *hard), [as_rows(f"l{k}", *lv) for k, lv in enumerate(levels)]
    )
    for _ in range(2):  # the rows are read in place: a second x after new values in them
        x = rng.normal(size=n)
        for (A, b, C, lower, upper), (eq, ineq) in zip(
            [*levels, hard], problem.core().residuals(x), strict=True
        ):
            cx = C @ x
            violation = np.maximum(0.0, np.maximum(cx - upper, lower - cx))
            assert eq == pytest.approx(np.linalg.norm(A @ x - b), rel=1e-12, abs=1e-15)
            assert ineq == pytest.approx(np.linalg.norm(violation), rel=1e-12, abs=1e-15)
        for A, b, C, _, _ in [*levels, hard]:
            A[:] = rng.normal(size=A.shape)
            b[:] = rng.normal(size=b.shape)
            C[:] = rng.normal(size=C.shape)


def test_a_copy_of_a_problem_reads_its_own_arrays():
    rng = np.random.default_rng(3)
    n = 5
    hard, level = as_rows("hard", *random_level(rng, n)), as_rows("l", *random_level(rng, n))
    problem = Problem(n, hard, [level])
    assert level.b.size  # a change below that the copy must not see
    x = rng.normal(size=n)
    before = problem.core().residuals(x).copy()
    twin = copy.deepcopy(problem)
    problem.levels[0].b[:] += 1.0  # the original changes, the copy does not
    np.testing.assert_array_equal(twin.core().residuals(x), before)


def test_problem_rows_of_another_width_are_refused_with_the_group_named():
    hard = as_rows("hard", np.ones((2, 3)), np.ones(2), np.ones((0, 3)), np.ones(0), np.ones(0))
    bad = as_rows("l", np.ones((2, 3)), np.ones(2), np.ones((1, 4)), np.ones(1), np.ones(1))
    with pytest.raises(ValueError, match=r"ProblemCore: level 1: C must be \(rows, 3\)"):
        Problem(3, hard, [bad]).core()


def test_rows_given_as_other_arrays_are_made_float64_c_contiguous():
    A = np.arange(12).reshape(4, 3).T  # integers, Fortran order
    rows = as_rows("l", A, np.zeros(3), np.zeros((0, 4)), np.zeros(0), np.zeros(0))
    assert rows.A.dtype == np.float64 and rows.A.flags.c_contiguous
    np.testing.assert_array_equal(rows.A, A)


@pytest.mark.parametrize("shape", [(6, 7), (3, 7), (7, 7), (12, 7), (1, 14), (9, 14)])
def test_singular_values_are_those_of_numpy(shape):
    rng = np.random.default_rng(sum(shape))
    for _ in range(20):
        A = rng.normal(size=shape)
        if rng.random() < 0.3:  # rank deficient: a row repeated
            A[-1] = A[0]
        s = singular_values(A)
        ref = np.linalg.svd(A, compute_uv=False)
        np.testing.assert_allclose(s, ref, rtol=0, atol=1e-12 * ref[0])


def test_level_rank_sees_a_lost_rank():
    """Two parallel unit rows: rank 1 of 2, smallest singular value 0 (Solanes 4.6.2)."""
    A = np.array([[1.0, 2.0, 0.0, 0.0], [2.0, 4.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    rank, rows, s_min = level_rank(A)
    assert (rank, rows) == (1, 2) and s_min < 1e-12
    rank, rows, s_min = level_rank(np.eye(3, 5))
    assert (rank, rows) == (3, 3) and s_min == pytest.approx(1.0, rel=1e-14)
