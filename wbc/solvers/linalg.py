"""The dense factorisations of the per-tick solvers, without ``numpy.linalg``'s per-call checks.

The matrices of a tick are tiny (a few rows, at most ``2 nv`` columns), where ``np.linalg.svd``
and ``np.linalg.solve`` spend more time validating and converting their arguments than LAPACK
spends factorising. The functions here call the same LAPACK kernels (numpy's own
``_umath_linalg`` gufuncs, ``gesdd`` and ``gesv``) on float64 arrays, so their results are those
of ``numpy.linalg`` bit for bit; they raise the same :class:`numpy.linalg.LinAlgError` when
LAPACK fails. Where numpy does not expose its kernels, the public functions are used.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

_lapack: ModuleType | None
try:  # numpy >= 2: numpy.linalg._umath_linalg; numpy 1.x has the same module and names
    from numpy.linalg import _umath_linalg

    _SVD_F, _SVD_S, _SOLVE1 = _umath_linalg.svd_f, _umath_linalg.svd_s, _umath_linalg.solve1
    _lapack = _umath_linalg
except (ImportError, AttributeError):  # pragma: no cover - another numpy layout
    _lapack = None


def _raise_svd(err: str, flag: int) -> None:
    raise np.linalg.LinAlgError("SVD did not converge")


def _raise_singular(err: str, flag: int) -> None:
    raise np.linalg.LinAlgError("Singular matrix")


def svd(a: np.ndarray, full_matrices: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.linalg.svd(a, full_matrices)`` of a float64 matrix: ``(U, s, Vt)``."""
    if _lapack is None:  # pragma: no cover
        return np.linalg.svd(a, full_matrices=full_matrices)
    kernel = _SVD_F if full_matrices else _SVD_S
    with np.errstate(call=_raise_svd, invalid="call", over="ignore", divide="ignore",
                     under="ignore"):  # fmt: skip
        return kernel(a, signature="d->ddd")


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` of a float64 square matrix and a vector."""
    if _lapack is None:  # pragma: no cover
        return np.linalg.solve(a, b)
    with np.errstate(call=_raise_singular, invalid="call", over="ignore", divide="ignore",
                     under="ignore"):  # fmt: skip
        return _SOLVE1(a, b, signature="dd->d")
