"""The solvers' LAPACK calls give numpy.linalg's results bit for bit, and its errors."""

import numpy as np
import pytest

from wbc.solvers import linalg


@pytest.mark.parametrize("shape", [(3, 7), (7, 7), (9, 7), (1, 6), (6, 1)])
def test_svd_and_solve_are_numpy_linalg_bit_for_bit(shape):
    rng = np.random.default_rng(3)
    a = rng.standard_normal(shape)
    a[0] *= 1e-9  # a badly scaled row: the last bits matter
    for full in (True, False):
        ours, theirs = linalg.svd(a, full), np.linalg.svd(a, full_matrices=full)
        for x, y in zip(ours, theirs, strict=True):
            assert x.shape == y.shape and np.array_equal(x, y)
    # a transposed (Fortran-ordered) view, as the solvers' products may hand over
    assert np.array_equal(linalg.svd(a.T)[2], np.linalg.svd(a.T)[2])
    m = a @ a.T + np.eye(shape[0])
    b = rng.standard_normal(shape[0])
    assert np.array_equal(linalg.solve(m, b), np.linalg.solve(m, b))


def test_a_singular_system_raises_as_numpy_does():
    with pytest.raises(np.linalg.LinAlgError, match="Singular"):
        linalg.solve(np.zeros((3, 3)), np.ones(3))
    with pytest.raises(np.linalg.LinAlgError):
        linalg.svd(np.full((3, 4), np.nan))
