"""The compiled hqp cascade and weighted QP against small dense reference solutions written here.

The reference of a convex QP ``min 1/2 z'Pz + q'z`` s.t. ``A z = b``, ``lo <= C z <= up`` (``P``
positive definite) enumerates the active sets: every inequality row inactive, at its lower bound
or at its upper bound (3^m sets for m rows), the KKT system of each solved densely, and of the
points that hold every row the one of least objective is the optimum (every such point is
feasible, and the optimum is the KKT point of its own active set). The solvers' ProxSuite points
are polished on their active set, so they must agree to round-off: ``1e-9`` relative to the
largest entry. Seeded random problems of 4 unknowns; the test also checks that the seeds bind
rows (a test whose bounds never bind would not test the inequalities).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from wbc.solvers.hqp import HqpOptions, HqpSolver
from wbc.solvers.problem import LevelRows, Problem
from wbc.solvers.weighted import WeightedOptions, WeightedSolver

N = 4
EPS = 1e-8  # the solvers' default regularisation
SEEDS = range(16)


def qp_reference(P, q, A, b, C, lo, up):
    """The optimum of the QP by enumeration of its active sets (see the module docstring)."""
    best, best_cost = None, np.inf
    for sides in itertools.product((0, -1, 1), repeat=len(lo)):
        rows = [C[i] for i, s in enumerate(sides) if s]
        bounds = [lo[i] if s < 0 else up[i] for i, s in enumerate(sides) if s]
        if any(not np.isfinite(v) for v in bounds):
            continue
        Aa = np.vstack([A, *rows]) if rows else A
        ba = np.concatenate([b, bounds]) if rows else b
        m = Aa.shape[0]
        K = np.block([[P, Aa.T], [Aa, np.zeros((m, m))]])
        rhs = np.concatenate([-q, ba])
        z = np.linalg.lstsq(K, rhs, rcond=None)[0][: len(q)]
        if not np.allclose(Aa @ z, ba, atol=1e-9):
            continue  # an inconsistent set of active rows
        cz = C @ z
        if np.any(cz < lo - 1e-9) or np.any(cz > up + 1e-9):
            continue
        cost = 0.5 * z @ P @ z + q @ z
        if cost < best_cost - 1e-14:
            best, best_cost = z, cost
    return best


def rows(name, A, b, C, lower, upper, w_eq=None, w_in=None, weight=1.0):
    w_eq = np.ones(len(b)) if w_eq is None else w_eq
    w_in = np.ones(len(lower)) if w_in is None else w_in
    return LevelRows(name, A, b, w_eq, C, lower, upper, w_in, weight)


def random_problem(seed):
    """Hard bounds on two combinations of x; two levels, each with one soft inequality row."""
    rng = np.random.default_rng(seed)
    C_h = rng.normal(size=(2, N))
    centre = rng.normal(size=2)
    hard = rows("hard", np.zeros((0, N)), np.zeros(0), C_h, centre - 0.3, centre + 0.3)
    levels = []
    for k, m in enumerate((2, N)):
        lower = rng.normal(size=1)
        levels.append(
            rows(
                f"level{k + 1}",
                rng.normal(size=(m, N)),
                rng.normal(size=m),
                rng.normal(size=(1, N)),
                lower,
                lower + 0.2,
                w_eq=rng.uniform(0.5, 2.0, m),
                w_in=rng.uniform(0.5, 2.0, 1),
                weight=1000.0 ** (1 - k),
            )
        )
    return Problem(N, hard, levels)


def null_space(M):
    """An orthonormal basis of the null space of M (NumPy's SVD)."""
    _, s, Vt = np.linalg.svd(M)
    rank = int(np.sum(s > 1e-9))
    return Vt[rank:].T


def level_qp(lv, x, Z, kept):
    """Level ``lv``'s QP over (y, w) in the null space Z at x, the kept rows ``kept`` (C, lo, up)
    held on x + Z y (the module docstring of wbc.solvers.hqp)."""
    nz, m = Z.shape[1], lv.m_in
    AZ = lv.A @ Z
    P = np.zeros((nz + m, nz + m))
    P[:nz, :nz] = AZ.T @ np.diag(lv.w_eq) @ AZ + EPS * np.eye(nz)
    P[nz:, nz:] = np.diag(lv.w_in)
    q = np.concatenate([-AZ.T @ (lv.w_eq * (lv.b - lv.A @ x)), np.zeros(m)])
    C_rows, lo, up = [], [], []
    for C, lo_k, up_k in kept:
        C_rows.append(np.hstack([C @ Z, np.zeros((len(lo_k), m))]))
        lo.append(lo_k - C @ x)
        up.append(up_k - C @ x)
    C_rows.append(np.hstack([lv.C @ Z, -np.eye(m)]))
    lo.append(lv.lower - lv.C @ x)
    up.append(lv.upper - lv.C @ x)
    C_all, lo, up = np.vstack(C_rows), np.concatenate(lo), np.concatenate(up)
    return P, q, np.zeros((0, nz + m)), np.zeros(0), C_all, lo, up


def hqp_reference(problem):
    """The cascade, level by level, each level's QP solved by enumeration."""
    x, Z = np.zeros(N), np.eye(N)
    kept = [(problem.hard.C, problem.hard.lower, problem.hard.upper)]
    for lv in problem.levels:
        z = qp_reference(*level_qp(lv, x, Z, kept))
        x = x + Z @ z[: Z.shape[1]]
        cx = lv.C @ x  # its optimal violation is kept (relaxation 0 in the tests)
        kept.append((lv.C, np.minimum(lv.lower, cx), np.maximum(lv.upper, cx)))
        Z = Z @ null_space(lv.A @ Z)
    return x


def weighted_reference(problem):
    """The weighted QP of wbc.solvers.weighted over (x, w), its terms written out."""
    m = [lv.m_in for lv in problem.levels]
    nz = N + sum(m)
    P, q = np.zeros((nz, nz)), np.zeros(nz)
    P[:N, :N] = EPS * np.eye(N)
    hard = problem.hard
    C_rows = [np.hstack([hard.C, np.zeros((hard.m_in, nz - N))])]
    lo, up = [hard.lower], [hard.upper]
    s = N
    for lv, mk in zip(problem.levels, m, strict=True):
        W = lv.weight * np.diag(lv.w_eq)
        P[:N, :N] += lv.A.T @ W @ lv.A
        q[:N] -= lv.A.T @ W @ lv.b
        P[s : s + mk, s : s + mk] = lv.weight * np.diag(lv.w_in)
        C = np.zeros((mk, nz))
        C[:, :N] = lv.C
        C[:, s : s + mk] = -np.eye(mk)
        C_rows.append(C)
        lo.append(lv.lower)
        up.append(lv.upper)
        s += mk
    C, lo, up = np.vstack(C_rows), np.concatenate(lo), np.concatenate(up)
    z = qp_reference(P, q, np.zeros((0, nz)), np.zeros(0), C, lo, up)
    return z[:N], C @ z, lo, up


def bound_rows(cz, lo, up):
    return int(np.sum(np.isclose(cz, lo, atol=1e-9) | np.isclose(cz, up, atol=1e-9)))


@pytest.mark.parametrize("fast_path", [True, False])
def test_the_hqp_cascade_is_the_dense_cascade_of_exact_level_qps(fast_path):
    solver = HqpSolver(HqpOptions(relaxation=0.0, fast_path=fast_path))
    binding = 0
    for seed in SEEDS:
        problem = random_problem(seed)
        result = solver.solve(problem)
        assert result.ok, result.message
        ref = hqp_reference(problem)
        np.testing.assert_allclose(result.x, ref, rtol=0, atol=1e-9 * max(1.0, np.abs(ref).max()))
        hard = problem.hard
        binding += bound_rows(hard.C @ ref, hard.lower, hard.upper) > 0
    assert binding >= len(SEEDS) // 4, "the seeds must bind hard rows"


def test_the_compiled_weighted_qp_is_the_dense_optimum():
    solver = WeightedSolver(WeightedOptions())
    binding = 0
    for seed in SEEDS:
        problem = random_problem(seed)
        result = solver.solve(problem)
        assert result.ok, result.message
        ref, cz, lo, up = weighted_reference(problem)
        np.testing.assert_allclose(result.x, ref, rtol=0, atol=1e-9 * max(1.0, np.abs(ref).max()))
        binding += bound_rows(cz, lo, up) > 0
    assert binding >= len(SEEDS) // 4, "the seeds must bind rows"


def test_the_compiled_weighted_qp_agrees_with_a_qpsolvers_backend():
    """The compiled backend and DAQP through qpsolvers solve one QP (DAQP: to its tolerance)."""
    compiled, daqp = (
        WeightedSolver(WeightedOptions()),
        WeightedSolver(WeightedOptions(backend="daqp")),
    )
    for seed in SEEDS:
        problem = random_problem(seed)
        a, b = compiled.solve(problem), daqp.solve(problem)
        assert a.ok and b.ok
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-6 * max(1.0, np.abs(b.x).max()))


def test_rows_that_cannot_hold_together_are_named_and_relaxed_on_request():
    """x0 >= 1 and x0 <= 0 as hard rows: stop naming both, or (relax) the least violation."""
    C = np.zeros((2, N))
    C[:, 0] = 1.0
    hard = rows("hard", np.zeros((0, N)), np.zeros(0), C, np.array([1.0, -np.inf]),
                np.array([np.inf, 0.0]))  # fmt: skip
    hard.in_labels.extend(["box.low", "box.high"])
    level = rows("track", np.eye(N), np.ones(N), np.zeros((0, N)), np.zeros(0), np.zeros(0))
    problem = Problem(N, hard, [level])
    stop = HqpSolver(HqpOptions()).solve(problem)
    assert not stop.ok
    assert "level 1 (track)" in stop.message and "box.low by 0.5" in stop.message
    assert "box.high by 0.5" in stop.message
    relaxed = HqpSolver(HqpOptions(on_infeasible="relax")).solve(problem)
    assert relaxed.ok and relaxed.relaxed
    assert relaxed.x[0] == pytest.approx(0.5, abs=1e-6)  # halfway: each row violated by 0.5
