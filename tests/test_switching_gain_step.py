"""The two readings of the adaptive step of Solanes eq. (21)-(22) (``step: gain | weight``).

``gain`` (default): u_i+ = W_i u+ moves by T_s mu per tick (the equations as written);
``weight``: W_i moves by T_s mu (the pseudo-code, lines 9-10), so u_i+ moves by T_s mu u+.
"""

import numpy as np
import pytest
from pydantic import ValidationError

from wbc.control.updaters.switching_gain import InequalitySwitchingGain, SwitchingGain

DT, MU, U_PLUS = 0.02, 0.02, 0.06  # T_s [s], mu [1/s], u+ [m/s^2]


class FakeTask:
    """What the updaters read and write: phi, phi_prev, the weights W and u+."""

    def __init__(self, n, weight, mode="smc"):
        self.name = "fake"
        self.phi = np.zeros(n)
        self.phi_prev = np.zeros(n)
        self.gains = np.full(n, weight)
        self.rows = np.arange(n)
        self.params = type("P", (), {"switching_gain": U_PLUS, "mode": mode})()

    def push(self, phi):
        self.phi_prev[:] = self.phi
        self.phi[:] = phi


def _weights(updater, task, phis):
    out = []
    for phi in phis:
        updater.update(None, None)
        task.push(phi)
        out.append(task.gains.copy())
    return np.array(out)[:, 0]


@pytest.mark.parametrize("reading", ["gain", "weight"])
def test_eq21_step_of_each_reading(reading):
    task = FakeTask(1, 0.33)
    up = SwitchingGain(
        SwitchingGain.Params(type="switching_gain", task="fake", mu=MU, step=reading), task, DT
    )
    w = _weights(up, task, [1.0] * 12)  # phi keeps its sign: the gain grows every tick
    step_w = DT * MU / U_PLUS if reading == "gain" else DT * MU  # [-] per tick on W
    assert np.diff(w)[-5:] == pytest.approx(np.full(5, step_w), rel=1e-12)
    step_u = DT * MU if reading == "gain" else DT * MU * U_PLUS  # [m/s^2] per tick on u_i+
    assert np.diff(w * U_PLUS)[-5:] == pytest.approx(np.full(5, step_u), rel=1e-12)


@pytest.mark.parametrize("reading", ["gain", "weight"])
def test_eq22_step_of_each_reading(reading):
    task = FakeTask(1, 2.3)
    params = InequalitySwitchingGain.Params(type="x", task="fake", mu=MU, step=reading)
    up = InequalitySwitchingGain(params, task, DT)
    w = _weights(up, task, [-1, -1, -1, 1, 1, -1, -1, -1])
    step_w = DT * MU / U_PLUS if reading == "gain" else DT * MU
    assert np.diff(w)[4] == pytest.approx(step_w, rel=1e-12)  # violated, still violated: up
    assert np.diff(w)[5] == pytest.approx(-step_w, rel=1e-12)  # violated, then fulfilled: down


def test_the_two_readings_differ_by_u_plus():
    steps = {}
    for reading in ("gain", "weight"):
        task = FakeTask(1, 2.3)
        up = InequalitySwitchingGain(
            InequalitySwitchingGain.Params(type="x", task="fake", step=reading), task, DT
        )
        steps[reading] = np.diff(_weights(up, task, [1.0] * 10))[-1]
    assert steps["weight"] / steps["gain"] == pytest.approx(U_PLUS, rel=1e-12)


def test_the_default_is_the_gain_reading_and_a_bad_reading_is_refused():
    assert SwitchingGain.Params(type="switching_gain", task="t").step == "gain"
    assert InequalitySwitchingGain.Params(type="x", task="t").step == "gain"
    with pytest.raises(ValidationError, match="step"):
        InequalitySwitchingGain.Params(type="x", task="t", step="pseudo")


def test_eq21_relaxation_waits_r_steps_before_increasing_and_decreases_at_once():
    """Relaxation r: phi must keep its sign over r + 1 samples (not crossed within r steps)."""
    params = SwitchingGain.Params
    task = FakeTask(1, 0.33)
    up = SwitchingGain(params(type="switching_gain", task="fake", relaxation=3), task, DT)
    # a delayed loop's chattering, ++--: every same-sign run is 2 samples long
    w = _weights(up, task, [1.0, 1.0, -1.0, -1.0] * 6)
    d = np.diff(w)
    step_w = DT * MU / U_PLUS
    assert np.all(d <= 1e-15)  # never an increase: runs of 2 samples are within 3 steps
    assert np.count_nonzero(d < 0) >= 10  # each change of sign: a decrease
    # with r = 1 (eq. 21 as written) the same chattering raises the gain as often as it lowers it
    task = FakeTask(1, 0.33)
    up = SwitchingGain(params(type="switching_gain", task="fake"), task, DT)
    d1 = np.diff(_weights(up, task, [1.0, 1.0, -1.0, -1.0] * 6))
    assert np.count_nonzero(d1 > 0) >= 10
    # a run of 5 samples (4 same-sign pairs) raises a relaxed gain from its 3rd pair on
    task = FakeTask(1, 0.33)
    up = SwitchingGain(params(type="switching_gain", task="fake", relaxation=3), task, DT)
    d = np.diff(_weights(up, task, [-1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]))
    assert np.count_nonzero(d > 0) == 2
    assert d[d > 0] == pytest.approx([step_w, step_w], rel=1e-12)
