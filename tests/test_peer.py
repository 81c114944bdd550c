"""Peer benchmark: Pink's tick on our model runs and moves the tool toward its target.

Behaviour only: no assertion on speed.
"""

import itertools
import sys

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("pink")

from wbc.cli.peer import peer_tick_us, pink_problem
from wbc.core.errors import WbcError


def test_medians_finite_positive_for_both_backends(panda):
    out = peer_tick_us(panda, panda.q_home, ticks=20, backends=("daqp", "proxqp"))
    assert set(out) == {"daqp", "proxqp"}
    for row in out.values():
        assert row["ticks"] == 20
        for key in ("median_us", "p99_us", "aba_median_us"):
            assert np.isfinite(row[key]) and row[key] > 0
        assert row["p99_us"] >= row["median_us"]


@pytest.mark.parametrize("backend", ["daqp", "proxqp"])
def test_pink_step_moves_the_tool_toward_the_target(panda, backend):
    problem = pink_problem(panda, dt=0.02)
    q = panda.q_home.copy()
    e0 = np.linalg.norm(problem.frame_error(q))
    assert e0 > 1e-3  # the target is offset from home: the QP is not trivial
    errors = [e0]
    for _ in range(5):
        v = problem.tick(q, backend)
        assert v.shape == (panda.nv,) and np.all(np.isfinite(v))
        assert np.all(np.abs(v) <= panda.v_max + 1e-6)  # Pink's velocity limit holds
        q = pin.integrate(problem.model, q, v * problem.dt)
        errors.append(np.linalg.norm(problem.frame_error(q)))
    assert errors[1] < 0.5 * e0  # the first step already closes most of the error
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(errors))  # never moves away
    assert errors[-1] < 1e-2 * e0


def test_robot_model_is_left_untouched(panda):
    pink_problem(panda)
    assert not hasattr(panda.model, "configuration_limit")


def test_missing_backend_names_the_extra(panda):
    with pytest.raises(WbcError, match=r"qpsolvers\[no_such_qp\]"):
        peer_tick_us(panda, panda.q_home, ticks=1, backends=("no_such_qp",))


def test_missing_pink_names_the_extra(panda, monkeypatch):
    monkeypatch.setitem(sys.modules, "pink", None)  # import pink now raises ImportError
    with pytest.raises(WbcError, match=r"wbc\[bench\]"):
        peer_tick_us(panda, panda.q_home, ticks=1)


def test_wrong_state_size_is_an_error(panda):
    with pytest.raises(WbcError, match="7"):
        peer_tick_us(panda, np.zeros(3), ticks=1)
