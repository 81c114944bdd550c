"""Eq. (21) of Solanes et al. 2018 read from its sign runs: neutral at a mean run of 2 ticks.

With relaxation 1 the equality gain moves one step ``T_s mu`` up at every pair of ticks whose
sliding variable keeps its sign and one down at every change, so over a run its change is
``T_s mu (same - changed)`` exactly (:func:`wbc.papers.solanes2018.gains.eq21_gain_change`).
The same holds with the pseudo-code's reading (``step: weight``, the Section 7 scenarios'), whose
step is ``T_s mu u+``. The closed-loop check allows two steps: the logged gain of a tick already
holds that tick's update, made from the two ticks before it, so each end of the window is off by
one pair.
"""

from __future__ import annotations

import numpy as np
import pytest

from wbc.papers.solanes2018 import gains as claims
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario


def test_sign_runs_and_the_pairs_of_eq21():
    phi = np.array([0.1, 0.2, -0.1, -0.3, -0.2, 0.4, 0.0, 0.5, 0.6])
    assert claims.sign_runs(phi).tolist() == [2, 3, 1, 2]  # the zero ends a run and counts none
    assert claims.eq21_pairs(phi) == (4, 2)
    alternating_pairs = np.tile([1.0, 1.0, -1.0, -1.0], 50)  # every run 2 ticks long
    assert claims.sign_runs(alternating_pairs).mean() == claims.eq21_neutral_run_length()
    assert abs(claims.eq21_gain_change(alternating_pairs, 1.0)) <= 1.0  # neutral, to one pair
    longer = np.tile([1.0, 1.0, 1.0, -1.0, -1.0, -1.0], 30)  # runs of 3: N - 2R = N / 3
    assert claims.eq21_gain_change(longer, 1.0) == pytest.approx(longer.size / 3, abs=1.0)
    shorter = np.tile([1.0, -1.0], 60)  # runs of 1: the gain falls at every tick
    assert claims.eq21_gain_change(shorter, 1.0) == -(shorter.size - 1)


@pytest.mark.parametrize(
    ("servo", "reading"), [("velocity", "gain"), ("velocity", "weight"), ("pd", "gain")]
)
def test_the_closed_loop_gain_moves_as_its_sign_runs_say(servo, reading):
    overrides = [
        "plant.model_error.jacobian_error=0",
        f"controller.updaters[0].step={reading}",
        "duration=6",
    ]
    if servo == "pd":
        overrides.append("plant.servo={type: pd}")
    scenario = load_scenario("solanes2018_asmc_jacobian_error", overrides)
    record = run(scenario, progress=False)
    assert record.stop is None
    c = record.columns
    kept = c["t"] >= 2.0  # after the press
    phi, u = c["phi_eq_z"][kept], c["u_z_plus"][kept]
    updaters = scenario.spec.controller.updaters
    mu = next(e["mu"] for e in updaters if e["type"] == "switching_gain")
    step = scenario.spec.controller.period_s * mu  # [m/s^2] per pair (the `gain` reading)
    if reading == "weight":  # the weight moves T_s mu per pair and u+ multiplies it
        step *= scenario.spec.controller.stack["levels"][0]["tasks"][0]["switching_gain"]
    law = claims.eq21_gain_change(phi, step)
    assert abs((u[-1] - u[0]) - law) <= 2 * step + 1e-12
    same, changed = claims.eq21_pairs(phi)
    assert same + changed > 100  # the window holds enough switching for the check to bite
    runs = claims.sign_runs(phi)
    # the law's sign is the sign of (mean run - 2), up to the one pair between the window's ends
    assert abs(law / step - (runs.sum() - 2 * runs.size)) <= 1
