r"""The compiled null-space recursion (``src/nullspace.cpp``, ``wbc._core.NullspaceCore``).

Driven through :class:`~wbc.solvers.nullspace.NullspaceSolver` on seeded random stacks and
compared with the recursion of Solanes 2018, eq. 7-8, written below with NumPy's (LAPACK) SVD.
The stacks hold rank-deficient levels (rows that repeat rows above or combine a level's own
rows), levels without rows, levels with more rows than unknowns, row weights and inequality rows
(ignored). Their nonzero singular values stay above 1e-3 and the deficient ones are zero to
round-off, far from the truncation tolerance (1e-6), so both SVDs keep the same directions and
the two solutions agree to round-off amplified by the stacks' conditioning: ``1e-9`` relative.
"""

from __future__ import annotations

import numpy as np
import pytest

from wbc import _core
from wbc.solvers import build_solver
from wbc.solvers.problem import LevelRows, Problem

TOL = 1e-6  # the solver's default singular_value_tolerance
RTOL = 1e-9  # relative agreement with the reference, and the strict-priority bound
SEEDS = range(120)


def reference(problem: Problem, tol: float) -> tuple[np.ndarray, list[int], list[np.ndarray]]:
    """Eq. 7-8 with NumPy: ``x``, the rank and the singular values of ``A_i N_{i-1}`` per group."""
    x, N, ranks, singular_values = np.zeros(problem.n), np.eye(problem.n), [], []
    groups = [(problem.hard.A, problem.hard.b, np.ones(problem.hard.m_eq))]
    groups += [(lv.A, lv.b, lv.w_eq) for lv in problem.levels]
    for A, b, w in groups:
        A, b = A * np.sqrt(w)[:, None], b * np.sqrt(w)
        U, s, Vt = np.linalg.svd(A @ N, full_matrices=False)
        keep = s > tol
        pinv = (Vt[keep].T / s[keep]) @ U[:, keep].T
        x, N = x + pinv @ (b - A @ x), N - pinv @ (A @ N)
        ranks.append(int(keep.sum()))
        singular_values.append(s)
    return x, ranks, singular_values


def rows(name: str, A: np.ndarray, b: np.ndarray, w: np.ndarray | None = None, m_in: int = 0):
    m, n = A.shape
    w = np.ones(m) if w is None else w
    C = np.ones((m_in, n))
    return LevelRows(name, A, b, w, C, -np.ones(m_in), np.ones(m_in), np.ones(m_in), 1.0)


def random_problem(seed: int) -> Problem:
    """A stack of 1-4 levels over n unknowns, some rank deficient, some without rows."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice([3, 6, 7, 14]))
    above = np.zeros((0, n))  # every row so far

    def level_rows(m: int) -> np.ndarray:
        A = rng.standard_normal((m, n)) * 10.0 ** rng.uniform(-1, 1, (m, 1))
        if m >= 2 and rng.random() < 0.3:  # a row that combines two of its own
            A[-1] = 0.5 * A[0] - 2.0 * A[1]
        if m >= 1 and len(above) and rng.random() < 0.3:  # a row repeating one above
            A[0] = above[rng.integers(len(above))]
        return A

    m_hard = int(rng.choice([0, 0, min(3, n - 1)]))
    A_hard = level_rows(m_hard)
    hard = rows("hard", A_hard, rng.standard_normal(m_hard), m_in=int(rng.integers(3)))
    above = A_hard
    levels = []
    for k in range(int(rng.integers(1, 5))):
        m = int(rng.choice([0, 1, 3, n - 1, n, n + 2]))
        A = level_rows(m)
        w = 10.0 ** rng.uniform(-2, 2, m) if rng.random() < 0.5 else None
        levels.append(rows(f"level{k}", A, rng.standard_normal(m), w, int(rng.integers(2))))
        above = np.vstack([above, A])
    return Problem(n, hard, levels)


@pytest.fixture(scope="module")
def solver():
    return build_solver("nullspace", {}, "<test>")


@pytest.mark.parametrize("seed", SEEDS)
def test_recursion_equals_the_dense_reference(solver, seed):
    problem = random_problem(seed)
    result = solver.solve(problem)
    x_ref, ranks_ref, _ = reference(problem, TOL)
    assert result.ok, result.message
    assert list(result.details.ranks) == ranks_ref
    np.testing.assert_allclose(result.x, x_ref, rtol=0, atol=RTOL * (1.0 + np.abs(x_ref).max()))
    ignored = problem.hard.m_in + sum(lv.m_in for lv in problem.levels)
    assert result.details.ignored_inequality_rows == ignored


def test_the_stacks_hold_every_kind_of_level():
    """The random stacks meet deficient, empty, tall and weighted levels, far from ``TOL``."""
    kinds = set()
    for seed in SEEDS:
        problem = random_problem(seed)
        _, ranks, singular_values = reference(problem, TOL)
        s = np.concatenate(singular_values)
        assert np.all((s > 1e-3) | (s < 1e-9)), seed
        for lv, rank in zip(problem.levels, ranks[1:], strict=True):
            kinds.add("empty" if lv.m_eq == 0 else "tall" if lv.m_eq > problem.n else "rows")
            if rank < min(lv.m_eq, problem.n):
                kinds.add("deficient")
            if (lv.w_eq != 1.0).any():
                kinds.add("weighted")
    assert kinds == {"empty", "tall", "rows", "deficient", "weighted"}


@pytest.mark.parametrize("seed", SEEDS)
def test_a_lower_level_never_moves_the_residual_of_a_higher_one(solver, seed):
    """Strict priority: ``A_j x`` with levels ``j+1..`` added equals ``A_j x`` without them."""
    problem = random_problem(seed)
    full = solver.solve(problem).x
    for k in range(len(problem.levels)):
        upper = Problem(problem.n, problem.hard, problem.levels[: k + 1])
        x_upper = solver.solve(upper).x
        for lv in [problem.hard, *upper.levels]:
            if lv.m_eq == 0:
                continue
            scale = 1.0 + np.abs(lv.A).max() * (np.abs(full).max() + np.abs(x_upper).max())
            np.testing.assert_allclose(lv.A @ full, lv.A @ x_upper, rtol=0, atol=RTOL * scale)


def test_same_problem_same_bits():
    """Twice in a row, after other problems (the buffers are reused) and on a fresh solver."""
    problems = [random_problem(seed) for seed in range(20)]
    first = build_solver("nullspace", {}, "<test>")
    xs = [first.solve(p).x for p in problems]
    again = [first.solve(p).x for p in reversed(problems)][::-1]
    fresh = [build_solver("nullspace", {}, "<test>").solve(p).x for p in problems]
    for x, y, z in zip(xs, again, fresh, strict=True):
        assert x.tobytes() == y.tobytes() == z.tobytes()


def test_singular_values_at_the_tolerance_are_dropped():
    """``s > tol`` is kept, ``s <= tol`` dropped (those of ``numpy.linalg.svd``'s truncation)."""
    n = 4
    s = np.array([2.0, 1.5 * TOL, TOL, 0.5 * TOL])
    x = np.zeros(n)
    ranks, _ = _core.NullspaceCore(n, TOL).solve([(np.diag(s), np.ones(n), None)], x)
    assert ranks == [2]
    np.testing.assert_allclose(x, [0.5, 1.0 / (1.5 * TOL), 0.0, 0.0], rtol=1e-15)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", ["A", "b"])
def test_non_finite_rows_are_refused_before_any_svd(solver, bad, where):
    n = 5
    tracking = np.eye(n)
    posture_A, posture_b = np.ones((4, n)), np.ones(4)
    for row in (1, 3):
        if where == "A":
            posture_A[row, row] = bad
        else:
            posture_b[row] = bad
    levels = [rows("tracking", tracking, np.ones(n)), rows("posture", posture_A, posture_b)]
    result = solver.solve(Problem(n, rows("hard", np.zeros((0, n)), np.zeros(0)), levels))
    assert not result.ok
    assert result.message == "NaN or inf in the rows [1, 3] of level 2 'posture' (nothing solved)"
    assert result.details.non_finite_rows == {"level 2 'posture'": [1, 3]}
    np.testing.assert_array_equal(result.x, np.zeros(n))


def test_the_first_group_with_non_finite_rows_is_named(solver):
    n = 3
    hard_A = np.eye(n)
    hard_A[0, 2] = np.nan
    posture_A = np.full((2, n), np.inf)
    problem = Problem(n, rows("hard", hard_A, np.ones(n)), [rows("posture", posture_A, np.ones(2))])
    result = solver.solve(problem)
    assert result.message == "NaN or inf in the rows [0] of hard (nothing solved)"


def test_wrong_shapes_are_refused_naming_the_argument():
    core, x = _core.NullspaceCore(3, TOL), np.zeros(3)
    A, b = np.eye(3), np.ones(3)
    with pytest.raises(ValueError, match=r"groups\[1\] A must have shape \(m, 3\), got \(3, 2\)"):
        core.solve([(A, b, None), (A[:, :2], b, None)], x)
    with pytest.raises(ValueError, match=r"groups\[0\] b must have shape \(3,\) \(the rows of A\)"):
        core.solve([(A, b[:2], None)], x)
    with pytest.raises(ValueError, match=r"groups\[0\] w must have shape \(3,\)"):
        core.solve([(A, b, np.ones(2))], x)
    with pytest.raises(ValueError, match=r"x must have shape \(3,\), got \(4,\)"):
        core.solve([(A, b, None)], np.zeros(4))
    with pytest.raises(TypeError, match=r"groups\[0\] must be a tuple \(A, b, w or None\)"):
        core.solve([(A, b)], x)
    with pytest.raises(TypeError):  # the solution is written in place: never a converted copy
        core.solve([(A, b, None)], np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match="singular_value_tolerance must be > 0"):
        _core.NullspaceCore(3, 0.0)
