"""The compiled switching-gain laws (``src/switching_gains.cpp``) against Solanes eq. (21), (22).

The laws are written here in NumPy (eq. 21: ``|u + step sign phi(k) sign phi(k-1)|`` with the
increase held back for ``relaxation`` samples; eq. 22: ``|u + step f_ASG|``) and run beside the
compiled ones over seeded random sequences of ``phi`` with runs of both signs and exact zeros:
the same bits, the run counters included.
"""

from __future__ import annotations

import numpy as np
import pytest
from wbc._core import equality_switching_step, inequality_switching_step


def phi_sequence(rng, n_rows, n_ticks):
    """Runs of one sign of random length, some exact zeros."""
    signs = np.repeat(rng.choice([-1.0, 1.0], (n_ticks, n_rows)), 1, axis=0)
    runs = np.cumsum(rng.random((n_ticks, n_rows)) < 0.3, axis=0) % 2 * 2 - 1
    phi = signs * runs * rng.uniform(0.1, 2.0, (n_ticks, n_rows))
    phi[rng.random((n_ticks, n_rows)) < 0.05] = 0.0
    return phi


@pytest.mark.parametrize("relaxation", [1, 2, 3])
def test_equality_gains_follow_eq_21(relaxation):
    rng = np.random.default_rng(relaxation)
    phi = phi_sequence(rng, 3, 400)
    step = 4e-4
    gains, run = np.full(3, 0.05), np.zeros(3, dtype=np.int64)
    ref_gains, ref_run = gains.copy(), run.copy()
    for k in range(1, len(phi)):
        equality_switching_step(phi[k], phi[k - 1], gains, run, relaxation, step)
        same = np.sign(phi[k]) * np.sign(phi[k - 1])
        if relaxation > 1:
            ref_run = np.where(same > 0, ref_run + 1, 0)
            same = np.where((same > 0) & (ref_run < relaxation), 0.0, same)
        ref_gains = np.abs(ref_gains + step * same)
        np.testing.assert_array_equal(gains, ref_gains)
        if relaxation > 1:
            np.testing.assert_array_equal(run, ref_run)
    assert not np.allclose(gains, 0.05)  # the gains moved


@pytest.mark.parametrize("relaxation", [1, 3])
def test_inequality_gains_follow_eq_22(relaxation):
    rng = np.random.default_rng(10 + relaxation)
    phi = phi_sequence(rng, 2, 400)
    step = 4e-3
    gains, run = np.full(2, 0.1), np.zeros(2, dtype=np.int64)
    ref_gains, ref_run = gains.copy(), run.copy()
    for k in range(1, len(phi)):
        adapt = k >= 3
        inequality_switching_step(phi[k], phi[k - 1], gains, run, relaxation, step, adapt)
        was, now = phi[k - 1] > 0.0, phi[k] > 0.0
        ref_run = np.where(was, ref_run + 1, 0)
        if adapt:
            f = np.where(was & now & (ref_run >= relaxation), 1.0, 0.0)
            f = np.where(was & ~now, -1.0, f)
            ref_gains = np.abs(ref_gains + step * f)
        np.testing.assert_array_equal(gains, ref_gains)
        np.testing.assert_array_equal(run, ref_run)
    assert not np.allclose(gains, 0.1)


def test_rows_of_another_length_are_refused():
    with pytest.raises(ValueError, match="phi must have 3 values"):
        equality_switching_step(
            np.zeros(2), np.zeros(3), np.zeros(3), np.zeros(3, np.int64), 1, 0.1
        )
