"""The compiled numerics of one hqp level (``wbc._core.hqp_polish``, ``hqp_equality_optimum``,
``hqp_assemble_level``, ``hqp_null_space``).

References in NumPy: the polish is the least-squares solution of the KKT system on the active
set (``numpy.linalg.lstsq``, an SVD; the compiled one uses a complete orthogonal decomposition:
the two agree to round-off on a consistent system, both least-norm when it is singular), the
equality optimum ``numpy.linalg.solve(H, -g)`` (the compiled one a Cholesky factorisation). The
tolerances are round-off scaled by the condition number of the matrix solved.
"""

import numpy as np
import pytest
from wbc._core import hqp_assemble_level, hqp_equality_optimum, hqp_null_space, hqp_polish

from wbc.solvers import SOLVERS
from wbc.solvers.problem import LevelRows, Problem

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
    """A level built around its optimum, with the duals that name its active set.

    The point ``x`` and the multipliers are drawn (an active row's multiplier has the sign of its
    side: upper > 0, lower < 0, as ProxSuite's duals), then ``g`` is made to satisfy the KKT
    conditions ``H x + g + A^T y + C^T dual = 0``, ``b = A x``, the active rows' bounds are put at
    ``C x`` and every other bound 1 away from it: ``x`` is the QP's optimum. ``duplicate``: the
    last active row repeats the first one (a singular, consistent KKT).
    """
    H = spd(rng, nv)
    A = rng.standard_normal((m_eq, nv))
    C = rng.standard_normal((m_in, nv))
    dual = rng.choice([-1.0, 0.0, 1.0], size=m_in) * rng.uniform(1e-3, 1.0, m_in)
    dual[0], dual[1] = 0.5, -0.5  # at least two rows active
    dual[nv - m_eq :] = 0.0  # at most nv - m_eq: the active rows and A independent
    if duplicate:
        C[-1], dual[-1] = C[0], 0.7  # one more active row, but not an independent one
    x = rng.standard_normal(nv)
    g = -(H @ x + A.T @ rng.standard_normal(m_eq) + C.T @ dual)
    b, cx = A @ x, C @ x
    lo, up = cx - 1.0, cx + 1.0
    up[dual > TOL] = cx[dual > TOL]
    lo[dual < -TOL] = cx[dual < -TOL]
    x_ref, cond = kkt_reference(H, g, A, b, C, lo, up, dual)
    return (H, g, A, b, C, lo, up, dual), x_ref, cond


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


def test_polish_holds_a_row_the_active_set_missed():
    """One more row, named inactive (zero dual), whose upper bound is just below its value at the
    optimum without it: the polish adds it at that bound, and the point is the KKT solution with
    the row active (a QP dual too coarse to tell, at 2 and 0.5 times the old slack 1e-7)."""
    rng = np.random.default_rng(5)
    (H, g, A, b, C, lo, up, dual), x_ref, _ = random_level(rng, 5, 0, 4)
    row = rng.standard_normal(5)
    C, dual = np.vstack([C, row]), np.append(dual, 0.0)
    cx = row @ x_ref
    lo = np.append(lo, cx - 1.0)
    for excess in (2.0, 0.5):
        up_all = np.append(up, cx - excess * 1e-7 * (1 + abs(cx)))
        x = hqp_polish(H, g, A, b, C, lo, up_all, dual, TOL)
        held = dual.copy()
        held[-1] = 1.0  # the row at its upper bound
        x_held, cond = kkt_reference(H, g, A, b, C, lo, up_all, held)
        np.testing.assert_allclose(x, x_held, rtol=0, atol=100 * EPS * cond)
        assert row @ x <= up_all[-1] + 1e-12


def test_polish_refuses_rows_that_cannot_hold_together():
    """x_0 <= -1 and x_0 >= 1, both named active: no point holds them, the QP's point is kept."""
    H, g = np.eye(2), np.zeros(2)
    C = np.array([[1.0, 0.0], [1.0, 0.0]])
    lo, up = np.array([-np.inf, 1.0]), np.array([-1.0, np.inf])
    dual = np.array([1.0, -1.0])
    assert hqp_polish(H, g, np.zeros((0, 2)), np.zeros(0), C, lo, up, dual, TOL) is None


def test_polish_drops_an_active_row_whose_multiplier_has_the_wrong_sign():
    """min 1/2 |x - t|^2, t = (0, 1), with x_0 <= 0.5 named active by a coarse dual: holding it
    pulls x_0 up to 0.5 (multiplier -0.5, the wrong sign), so it is dropped: x = t."""
    H, g = np.eye(2), -np.array([0.0, 1.0])
    C, lo, up = np.array([[1.0, 0.0]]), np.array([-np.inf]), np.array([0.5])
    x = hqp_polish(H, g, np.zeros((0, 2)), np.zeros(0), C, lo, up, np.array([1e-6]), TOL)
    np.testing.assert_allclose(x, [0.0, 1.0], atol=1e-15)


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
    with pytest.raises(ValueError, match=r"hqp_assemble_level: H must be \(4, 4\), not \(3, 3\)"):
        hqp_assemble_level(g, None, np.zeros((0, 3)), np.zeros(0), np.zeros(0), np.zeros((1, 3)),
                           np.zeros(1), np.zeros(1), np.ones(1), [], False, 1e-8, H, np.zeros(4),
                           np.zeros((1, 4)), np.zeros(1), np.zeros(1))  # fmt: skip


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
    assert result.details.qp_levels == 1  # the tracking level ran its QP (the bound is active)
    eps_reg = cls.Options().regularization
    relax = cls.Options().relaxation  # the kept bound of level 1 is widened by it
    expected = np.array([0.5 + relax, *(target[1:] / (1 + eps_reg))])  # (1 + eps) x = t off it
    np.testing.assert_allclose(result.x, expected, rtol=0, atol=1e-12)


def assembled_reference(x, Z, A, b, w_eq, C, lower, upper, w_in, kept, keep_feasible, eps):
    """The level's QP in NumPy (the products of HqpSolver._solve before they were compiled)."""
    nz, m_own = Z.shape[1], C.shape[0]
    AZ = A @ Z
    AZw = AZ * w_eq[:, None]
    H = np.zeros((nz + m_own, nz + m_own))
    H[:nz, :nz] = AZ.T @ AZw + eps * np.eye(nz)
    H[nz:, nz:] = np.diag(w_in)
    g = np.concatenate([-(AZw.T @ (b - A @ x)), np.zeros(m_own)])
    blocks, los, ups = [], [], []
    for Ck, lk, uk in kept:
        cx = Ck @ x
        lo, up = lk - cx, uk - cx
        if keep_feasible:
            lo, up = np.minimum(lo, 0.0), np.maximum(up, 0.0)
        blocks.append(np.hstack([Ck @ Z, np.zeros((Ck.shape[0], m_own))]))
        los.append(lo)
        ups.append(up)
    blocks.append(np.hstack([C @ Z, -np.eye(m_own)]))
    los.append(lower - C @ x)
    ups.append(upper - C @ x)
    return AZ, H, g, np.vstack(blocks), np.concatenate(los), np.concatenate(ups)


@pytest.mark.parametrize("identity", [False, True])
@pytest.mark.parametrize("keep_feasible", [False, True])
def test_assembled_level_is_the_numpy_products(identity, keep_feasible):
    rng = np.random.default_rng(7 + identity + 2 * keep_feasible)
    n, m_eq, m_own = 9, 4, 3
    Z = np.eye(n) if identity else null_space_of(rng.standard_normal((3, n)))
    x = rng.standard_normal(n)
    A, b, w_eq = rng.standard_normal((m_eq, n)), rng.standard_normal(m_eq), rng.uniform(1, 3, m_eq)
    C, w_in = rng.standard_normal((m_own, n)), rng.uniform(1, 3, m_own)
    lower, upper = -rng.uniform(0, 1, m_own), rng.uniform(0, 1, m_own)
    kept = [(rng.standard_normal((m, n)), -rng.uniform(0, 1, m), rng.uniform(0, 1, m))
            for m in (2, 0, 5)]  # fmt: skip
    ref = assembled_reference(x, Z, A, b, w_eq, C, lower, upper, w_in, kept, keep_feasible, 1e-8)
    nz, m_in = Z.shape[1], 2 + 5 + m_own
    nv = nz + m_own
    out = [np.full(shape, np.nan) for shape in ((nv, nv), nv, (m_in, nv), m_in, m_in)]
    AZ = hqp_assemble_level(x, None if identity else Z, A, b, w_eq, C, lower, upper, w_in, kept,
                            keep_feasible, 1e-8, *out)  # fmt: skip
    scale = 100 * EPS * n * (1 + max(np.abs(a).max() for a in (x, A, b, C, Z)) ** 3)
    for got, want in zip([AZ, *out], ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=scale)


def null_space_of(M):
    """An orthonormal basis of the null space of M (NumPy's SVD, singular values above 1e-9)."""
    _, s, Vt = np.linalg.svd(M)
    return Vt[int(np.count_nonzero(s > 1e-9)) :].T


@pytest.mark.parametrize("shape", [(3, 8), (8, 5), (5, 5)])
@pytest.mark.parametrize("given_basis", [False, True])
def test_null_space_is_numpy_svd_null_space(shape, given_basis):
    """The compiled basis spans what NumPy's SVD keeps: the same projector Z Z^T, AZ Z' = 0."""
    rng = np.random.default_rng(shape[0] + 10 * given_basis)
    m, nz = shape
    AZ = rng.standard_normal((m, nz))
    AZ[-1] = AZ[0] + AZ[1]  # rank deficient: one singular value about 1e-16
    Z = null_space_of(rng.standard_normal((2, nz + 2)))[:, :nz] if given_basis else None
    Z_next = hqp_null_space(AZ, Z, 1e-9)
    V = null_space_of(AZ)
    want = V if Z is None else Z @ V
    assert Z_next.shape == want.shape
    np.testing.assert_allclose(Z_next @ Z_next.T, want @ want.T, rtol=0, atol=1e-13)
    Y = Z_next if Z is None else Z.T @ Z_next  # the coordinates in the basis above
    np.testing.assert_allclose(Y.T @ Y, np.eye(Y.shape[1]), rtol=0, atol=1e-13)
    np.testing.assert_allclose(AZ @ Y, 0, atol=1e-13)


def test_null_space_of_rows_that_are_not_finite_is_none():
    AZ = np.ones((2, 4))
    AZ[1, 2] = np.nan
    assert hqp_null_space(AZ, None, 1e-9) is None
