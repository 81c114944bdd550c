"""The ``hqp`` solver's ``daqp`` backend against small dense references and the cascade.

DAQP minimises the violation of each row divided by the row's norm (unit rows), the cascade
the plain residual: the references here are the lexicographic optima of each measure, computed
in NumPy. Tolerances follow from DAQP's ``primal_tol`` (the option ``eps_abs``): a row holds to
``eps_abs`` in unit measure, so a level's plain residual to ``sqrt(m) max ||a_i|| eps_abs``.
"""

import itertools

import numpy as np
import pytest

from wbc.core.errors import ScenarioError
from wbc.runs.scenario import load_scenario
from wbc.solvers import SOLVERS
from wbc.solvers.daqp_hierarchy import EQUALITY, INEQUALITY, StackedRows
from wbc.solvers.problem import LevelRows, Problem

N = 7  # variables
EPS = 1e-6  # eps_abs (DAQP's primal_tol), the default


def rows(name, A=None, b=None, C=None, lower=None, upper=None, labels=()):
    """A level (or the hard rows) of equalities ``A x = b`` and inequalities on ``C x``."""
    A = np.zeros((0, N)) if A is None else np.asarray(A, float)
    b = np.zeros(A.shape[0]) if b is None else np.asarray(b, float)
    C = np.zeros((0, N)) if C is None else np.asarray(C, float)
    m_in = C.shape[0]
    lower = np.full(m_in, -np.inf) if lower is None else np.asarray(lower, float)
    upper = np.full(m_in, np.inf) if upper is None else np.asarray(upper, float)
    return LevelRows(name, A, b, np.ones(A.shape[0]), C, lower, upper, np.ones(m_in), 1.0,
                     list(labels))  # fmt: skip


def solver(backend, **options):
    cls = SOLVERS.get("hqp")
    return cls(cls.Options(backend=backend, **options))


def scaled_rows(rng, m, scales):
    """``m`` random rows of length N, row i multiplied by ``scales[i]``."""
    return rng.standard_normal((m, N)) * np.asarray(scales, float)[:, None]


def null_space(A):
    """An orthonormal basis of the null space of ``A`` and the least-norm solution's map."""
    _, s, Vt = np.linalg.svd(A)
    rank = int(np.count_nonzero(s > 1e-12 * s[0]))
    return Vt[rank:].T


def unit(A, b):
    """The rows divided by their norms, the targets with them."""
    norms = np.linalg.norm(A, axis=1)
    return A / norms[:, None], b / norms


def plain_bound(A, tol=EPS):
    """The largest plain residual of rows held to ``tol`` in unit measure."""
    return np.sqrt(A.shape[0]) * np.linalg.norm(A, axis=1).max() * tol


@pytest.fixture
def two_equality_levels():
    """Level 1: 3 rows that can hold; level 2: 6 rows of unequal norms on the 4 left: cannot."""
    rng = np.random.default_rng(11)
    A1, b1 = scaled_rows(rng, 3, [1.0, 3.0, 0.5]), rng.standard_normal(3)
    A2, b2 = scaled_rows(rng, 6, [1.0, 10.0, 0.1, 1.0, 3.0, 1.0]), rng.standard_normal(6)
    return Problem(N, rows("hard"), [rows("one", A1, b1), rows("two", A2, b2)])


def lexicographic_least_squares(A1, b1, A2, b2):
    """Level 1 exactly, then the least squares of level 2 in the null space of level 1."""
    x1 = np.linalg.lstsq(A1, b1, rcond=None)[0]
    Z = null_space(A1)
    y = np.linalg.lstsq(A2 @ Z, b2 - A2 @ x1, rcond=None)[0]
    return x1 + Z @ y


def test_daqp_meets_level_1_and_minimises_the_unit_residual_of_level_2(two_equality_levels):
    problem = two_equality_levels
    one, two = problem.levels
    result = solver("daqp").solve(problem)
    assert result.ok, result.message
    assert result.residual_eq[0] <= plain_bound(one.A)
    # the reference: level 2's rows divided by their norms, in the null space of level 1
    x_unit = lexicographic_least_squares(one.A, one.b, *unit(two.A, two.b))
    x_plain = lexicographic_least_squares(one.A, one.b, two.A, two.b)
    r_unit = np.linalg.norm(two.A @ x_unit - two.b)
    r_plain = np.linalg.norm(two.A @ x_plain - two.b)
    assert r_plain < r_unit - 0.1  # the two measures disagree on this level
    # level 1 held to EPS (unit measure) moves level 2's optimum by about EPS
    assert result.residual_eq[1] == pytest.approx(r_unit, abs=10 * EPS)
    np.testing.assert_allclose(result.x, x_unit, rtol=0, atol=10 * EPS)
    # the cascade minimises the plain residual: the other reference
    cascade = solver("proxsuite").solve(problem)
    assert cascade.residual_eq[1] == pytest.approx(r_plain, abs=1e-8)


def least_unit_violation(C, lower, upper, x0, Z):
    """The least violation of ``lower <= C (x0 + Z y) <= upper`` in unit rows, by enumeration.

    The squared violation is convex and piecewise quadratic; at its minimum every row is
    either within its bounds or at the least squares of the rows past one of their bounds.
    Trying every assignment of rows to (free, lower, upper) therefore finds it.
    """
    norms = np.linalg.norm(C, axis=1)
    Cu = (C @ Z) / norms[:, None]
    lo, up = (lower - C @ x0) / norms, (upper - C @ x0) / norms

    def violation(y):
        cy = Cu @ y
        return np.linalg.norm(np.maximum(0.0, np.maximum(cy - up, lo - cy)))

    best = violation(np.zeros(Z.shape[1]))
    for pattern in itertools.product((None, "lower", "upper"), repeat=C.shape[0]):
        picked = [i for i, p in enumerate(pattern) if p]
        if not picked:
            continue
        target = np.array([lo[i] if pattern[i] == "lower" else up[i] for i in picked])
        y = np.linalg.lstsq(Cu[picked], target, rcond=None)[0]
        best = min(best, violation(y))
    return best


def test_daqp_minimises_the_unit_violation_of_an_inequality_level():
    """Level 1: 5 equalities (2 free variables left); level 2: 3 bands that cannot all hold."""
    rng = np.random.default_rng(5)
    A1, b1 = scaled_rows(rng, 5, [1.0, 4.0, 0.5, 2.0, 1.0]), rng.standard_normal(5)
    C = scaled_rows(rng, 3, [1.0, 6.0, 0.3])
    lower = rng.uniform(1.0, 2.0, 3) * np.linalg.norm(C, axis=1)
    upper = lower + 0.1 * np.linalg.norm(C, axis=1)
    problem = Problem(N, rows("hard"), [rows("eq", A1, b1), rows("bands", C=C, lower=lower,
                                                                   upper=upper)])  # fmt: skip
    result = solver("daqp").solve(problem)
    assert result.ok, result.message
    assert result.residual_eq[0] <= plain_bound(A1)
    x0, Z = np.linalg.lstsq(A1, b1, rcond=None)[0], null_space(A1)
    reference = least_unit_violation(C, lower, upper, x0, Z)
    assert reference > 0.1  # the bands cannot all hold
    cx = C @ result.x
    norms = np.linalg.norm(C, axis=1)
    got = np.linalg.norm(np.maximum(0.0, np.maximum(cx - upper, lower - cx)) / norms)
    assert got == pytest.approx(reference, abs=10 * EPS)


@pytest.mark.parametrize("backend", ["proxsuite", "daqp"])
def test_a_conflicting_lower_level_does_not_move_the_levels_above(two_equality_levels, backend):
    problem = two_equality_levels
    rng = np.random.default_rng(3)
    pull = rows("pull", np.eye(N), 50.0 * rng.standard_normal(N))  # wants x far away
    alone = solver(backend).solve(problem)
    pulled = solver(backend).solve(Problem(N, problem.hard, [*problem.levels, pull]))
    assert alone.ok and pulled.ok
    # level 1 holds to its tolerance in both; level 2 keeps its optimum to that tolerance
    bound = plain_bound(problem.levels[0].A)
    assert pulled.residual_eq[0] <= bound
    assert pulled.residual_eq[1] == pytest.approx(alone.residual_eq[1], abs=100 * EPS)
    assert pulled.residual_eq[2] > 1.0  # and level 3 did pull: it is far from met


def orthonormal_rows(rng, m, scales):
    """``m`` orthonormal rows of length N, row i multiplied by ``scales[i]``."""
    Q = np.linalg.qr(rng.standard_normal((N, N)))[0]
    return Q[:m] * np.asarray(scales, float)[:, None]


@pytest.mark.parametrize("seed", range(5))
def test_both_backends_give_the_same_x_when_every_level_can_be_met(seed):
    """Equalities only, each level feasible, with a hard equality and an inactive hard bound.

    Both return the least-norm point of the levels' intersection. The cascade's regularisation
    ``eps = 1e-8`` and the round-off it then amplifies (``u / eps``) move it by about
    ``(eps / sigma^2 + u / eps) |x|``: with singular values >= 0.5 and ``|x| <= 0.13`` that is
    below 1e-8. DAQP holds every row to ``eps_abs`` in unit measure, 1e-10 here.
    """
    rng = np.random.default_rng(seed)
    Q = orthonormal_rows(rng, 6, [1.0, 0.5, 2.0, 1.0, 0.5, 1.5])
    targets = rng.uniform(-0.05, 0.05, 6)  # |x| = |targets / scales| <= 0.13
    hard = rows("hard", Q[:1], targets[:1], C=np.eye(N)[:1], lower=[-50.0], upper=[50.0],
                labels=["limit.q1"])  # fmt: skip
    levels = [rows("one", Q[1:3], targets[1:3]), rows("two", Q[3:6], targets[3:6])]
    problem = Problem(N, hard, levels)
    a = solver("proxsuite").solve(problem)
    b = solver("daqp", eps_abs=1e-10).solve(problem)
    assert a.ok and b.ok
    least_norm = np.linalg.pinv(Q) @ targets
    np.testing.assert_allclose(b.x, a.x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(b.x, least_norm, rtol=0, atol=1e-8)


def conflicting_hard_rows():
    """Hard rows ``c x <= -1`` and ``c x >= 1``, and one level."""
    c = np.ones((1, N))
    hard = rows("hard", C=np.vstack([c, c]), lower=[-np.inf, 1.0], upper=[-1.0, np.inf],
                labels=["limit.upper", "limit.lower"])  # fmt: skip
    return Problem(N, hard, [rows("one", np.eye(N)[:2], [0.1, 0.2])])


@pytest.mark.parametrize("backend", ["proxsuite", "daqp"])
def test_hard_rows_that_cannot_hold_fail_the_solve_naming_them(backend):
    result = solver(backend).solve(conflicting_hard_rows())
    assert not result.ok
    assert "limit.upper by 1" in result.message and "limit.lower by 1" in result.message


def test_daqp_with_relax_returns_the_least_violation_of_the_hard_rows():
    result = solver("daqp", on_infeasible="relax").solve(conflicting_hard_rows())
    assert result.ok and result.relaxed
    assert np.ones(N) @ result.x == pytest.approx(0.0, abs=EPS)  # half-way between -1 and 1
    assert "limit.upper" in result.message


def test_the_stacked_rows_keep_the_hard_group_first_and_each_level_after():
    rng = np.random.default_rng(0)
    hard = rows("hard", rng.standard_normal((1, N)), [1.0], C=np.eye(N)[:2], lower=[-1, -2],
                upper=[1, 2])  # fmt: skip
    levels = [rows("a", C=np.eye(N)[2:3], upper=[0.5]), rows("b", np.eye(N)[3:6], [1, 2, 3])]
    problem = Problem(N, hard, levels)
    stacked = StackedRows.allocate(problem)
    stacked.fill(problem)
    assert stacked.break_points.tolist() == [3, 4, 7]
    assert stacked.sense.tolist() == [EQUALITY] + [INEQUALITY] * 3 + [EQUALITY] * 3
    np.testing.assert_array_equal(stacked.A[1:3], np.eye(N)[:2])
    assert stacked.upper.tolist() == [1, 1, 2, 0.5, 1, 2, 3]
    assert stacked.lower.tolist() == [1, -1, -2, -np.inf, 1, 2, 3]
    assert stacked.fits(problem)
    assert not stacked.fits(Problem(N, hard, levels[:1]))


def test_an_unknown_backend_is_refused_naming_the_option_and_the_choices():
    with pytest.raises(ScenarioError) as info:
        load_scenario("static_press", ["controller.solver_options.hqp.backend=foo"])
    message = str(info.value)
    assert "\n" not in message
    assert "controller.solver_options.hqp.backend" in message
    assert "expected one of: proxsuite, daqp" in message
