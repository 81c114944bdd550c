"""The compiled numerics of one hqp level (``wbc._core.hqp_polish``, ``hqp_equality_optimum``).

References in NumPy: the polish is the least-squares solution of the KKT system on the active
set (``numpy.linalg.lstsq``, an SVD; the compiled one uses a complete orthogonal decomposition:
the two agree to round-off on a consistent system, both least-norm when it is singular), the
equality optimum ``numpy.linalg.solve(H, -g)`` (the compiled one a Cholesky factorisation). The
tolerances are round-off scaled by the condition number of the matrix solved.
"""

import numpy as np
import pytest
from wbc._core import hqp_equality_optimum, hqp_polish

from wbc.problem import LevelRows, Problem
from wbc.solvers import SOLVERS

EPS = np.finfo(float).eps
TOL = 1e-9  # the active dual tolerance (HqpOptions.active_dual_tolerance)


def spd(rng, n):
    """A random symmetric positive definite matrix, condition number about 10-100."""
    M = rng.standard_normal((n, n))
    return M @ M.T / n + 0.1 * np.eye(n)


def kkt_reference(H, g, A, b, C, lo, up, dual):
    """The KKT system on the active set and its lstsq solution's first nv entries."""
    upper, lower = dual > TOL, dual < -TOL
    act = upper | lower
    Aa = np.vstack([A, C[act]])
    ba = np.concatenate([b, np.where(upper[act], up[act], lo[act])])
    nv, m = H.shape[0], Aa.shape[0]
    K = np.block([[H, Aa.T], [Aa, np.zeros((m, m))]])
    rhs = np.concatenate([-g, ba])
    return np.linalg.lstsq(K, rhs, rcond=None)[0][:nv], np.linalg.cond(K)


def random_level(rng, nv, m_eq, m_in, duplicate=False):
    """A level whose active set (from random duals) has a feasible KKT point.

    The active rows' bounds are drawn, the reference solved, then every inactive row's bounds
    are placed around its value there (margin 1) so that the polished point is feasible.
    ``duplicate``: the last active row repeats the first one (a singular, consistent KKT).
    """
    H, g = spd(rng, nv), rng.standard_normal(nv)
    A, b = rng.standard_normal((m_eq, nv)), rng.standard_normal(m_eq)
    C = rng.standard_normal((m_in, nv))
    dual = rng.choice([-1.0, 0.0, 1.0], size=m_in) * rng.uniform(1e-3, 1.0, m_in)
    dual[0], dual[1] = 0.5, -0.5  # at least two rows active
    dual[nv - m_eq :] = 0.0  # at most nv - m_eq: the active rows and A independent
    if duplicate:
        C[-1], dual[-1] = C[0], 0.7  # one more active row, but not an independent one
    lo, up = rng.uniform(-2.0, -1.0, m_in), rng.uniform(1.0, 2.0, m_in)
    if duplicate:
        lo[-1], up[-1] = lo[0], up[0]
    x, cond = kkt_reference(H, g, A, b, C, lo, up, dual)
    cx = C @ x
    inactive = np.abs(dual) <= TOL
    lo[inactive], up[inactive] = cx[inactive] - 1.0, cx[inactive] + 1.0
    lo[dual > TOL] = cx[dual > TOL] - 1.0  # the other side of an active row: not binding
    up[dual < -TOL] = cx[dual < -TOL] + 1.0
    return (H, g, A, b, C, lo, up, dual), x, cond


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("m_eq", [0, 2])
def test_polish_is_the_kkt_least_squares_solution(seed, m_eq):
    rng = np.random.default_rng(seed)
    nv, m_in = int(rng.integers(4, 12)), int(rng.integers(2, 9))
    args, x_ref, cond = random_level(rng, nv, m_eq, m_in)
    x = hqp_polish(*args, TOL)
    assert x is not None
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=100 * EPS * cond * (1 + np.abs(x_ref).max()))


def test_polish_of_a_repeated_active_row_is_the_same_point():
    """A row active twice makes the KKT matrix singular: both solutions are least-norm."""
    rng = np.random.default_rng(3)
    args, x_ref, _ = random_level(rng, 6, 1, 5, duplicate=True)
    x = hqp_polish(*args, TOL)
    assert x is not None
    C, up = args[4], args[6]
    np.testing.assert_allclose(C[0] @ x, up[0], atol=1e-12)  # the repeated row holds
    np.testing.assert_allclose(x, x_ref, atol=1e-11)


def test_polish_refuses_a_point_that_leaves_a_bound():
    """One more row, inactive (zero dual): its upper bound just below its value at the point."""
    rng = np.random.default_rng(5)
    (H, g, A, b, C, lo, up, dual), x_ref, _ = random_level(rng, 5, 0, 4)
    row = rng.standard_normal(5)
    C, dual = np.vstack([C, row]), np.append(dual, 0.0)
    cx = row @ x_ref
    lo = np.append(lo, cx - 1.0)
    for excess, refused in ((2.0, True), (0.5, False)):  # times the slack 1e-7 (1 + |C x|)
        up_row = cx - excess * 1e-7 * (1 + abs(cx))
        x = hqp_polish(H, g, A, b, C, lo, np.append(up, up_row), dual, TOL)
        assert (x is None) == refused


def test_polish_refuses_a_non_finite_point():
    rng = np.random.default_rng(6)
    (H, g, A, b, C, lo, up, dual), _, _ = random_level(rng, 5, 0, 4)
    g[0] = np.nan
    assert hqp_polish(H, g, A, b, C, lo, up, dual, TOL) is None


@pytest.mark.parametrize("seed", range(10))
def test_equality_optimum_solves_h_z_equals_minus_g(seed):
    rng = np.random.default_rng(100 + seed)
    nv, m_in = int(rng.integers(2, 12)), int(rng.integers(0, 6))
    H, g = spd(rng, nv), rng.standard_normal(nv)
    z_ref = np.linalg.solve(H, -g)
    C = rng.standard_normal((m_in, nv))
    lo, up = C @ z_ref - 0.1, C @ z_ref + 0.1
    z = hqp_equality_optimum(H, g, C, lo, up)
    assert z is not None
    tol = 100 * EPS * np.linalg.cond(H) * (1 + np.abs(z_ref).max())
    np.testing.assert_allclose(z, z_ref, rtol=0, atol=tol)
    if m_in:  # a row violated at the optimum: the level needs its QP
        up[0] = C[0] @ z_ref - 1e-3
        assert hqp_equality_optimum(H, g, C, lo, up) is None


def test_equality_optimum_refuses_an_indefinite_hessian():
    H = np.diag([1.0, -1.0])
    assert hqp_equality_optimum(H, np.ones(2), np.zeros((0, 2)), np.zeros(0), np.zeros(0)) is None


def test_shapes_are_checked_by_name():
    H, g = np.eye(3), np.zeros(3)
    C, lo, up = np.zeros((2, 3)), np.zeros(2), np.zeros(2)
    with pytest.raises(ValueError, match=r"hqp_polish: dual_in must be \(2,\), not \(3,\)"):
        hqp_polish(H, g, np.zeros((0, 3)), np.zeros(0), C, lo, up, np.zeros(3), TOL)
    with pytest.raises(ValueError, match=r"hqp_equality_optimum: C must be \(rows, 3\)"):
        hqp_equality_optimum(H, g, np.zeros((2, 4)), lo, up)


def test_hqp_puts_an_active_bound_exactly_on_its_limit():
    """min |x - t|^2 with x_0 <= 0.5 and t_0 = 1: the polished QP point has x_0 = 0.5 to
    round-off, where ProxSuite alone holds it to its eps_abs (1e-6)."""
    n = 3
    target = np.array([1.0, -0.3, 0.2])
    empty = np.zeros((0, n))
    hard = LevelRows("hard", empty, np.zeros(0), np.zeros(0), empty, np.zeros(0), np.zeros(0),
                     np.zeros(0), 1.0)  # fmt: skip
    bound = LevelRows("bound", empty, np.zeros(0), np.zeros(0), np.eye(n)[:1], np.array([-np.inf]),
                      np.array([0.5]), np.ones(1), 1.0, ["x0"])  # fmt: skip
    track = LevelRows("track", np.eye(n), target, np.ones(n), empty, np.zeros(0), np.zeros(0),
                      np.zeros(0), 1.0)  # fmt: skip
    cls = SOLVERS.get("hqp")
    result = cls(cls.Options()).solve(Problem(n, hard, [bound, track]))
    assert result.info["qp_levels"] == 1  # the tracking level ran its QP (the bound is active)
    eps_reg = cls.Options().regularization
    relax = cls.Options().relaxation  # the kept bound of level 1 is widened by it
    expected = np.array([0.5 + relax, *(target[1:] / (1 + eps_reg))])  # (1 + eps) x = t off it
    np.testing.assert_allclose(result.x, expected, rtol=0, atol=1e-12)
