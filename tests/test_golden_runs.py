r"""Golden runs: one bundled scenario per paper, its metrics held to a tolerance each.

``tests/golden/<scenario>.json`` records a run's metrics (those of ``metrics.json`` that are not
timing: the ``timing`` group of :data:`wbc.runs.metrics.METRIC_INFO`), with the scenario, its
duration, the solver and the wbc version, and per metric its tolerance and why:

* ``exact``: counts, flags, names, lists and times that are whole ticks;
* ``count``: the warnings, whose texts quote measured values to a few digits (a value on a
  rounding edge could flip a digit), so their number is held, not their text;
* a number: the absolute tolerance of a continuous metric. What may legitimately move a metric
  is round-off (another BLAS, compiler or CPU orders the sums differently: relative changes of
  about 1e-16 per operation). Its effect is measured by kicking the initial configuration of
  each joint by +-1e-12 rad, four orders above round-off, and taking the largest change of the
  metric over those runs, ``kick_spread``. A metric that moves smoothly with the kick gets
  ``SMOOTH_FACTOR`` times that spread (round-off can push in the worst direction and accumulate
  over the run), at least ``RELATIVE_FLOOR`` of its value and ``ABSOLUTE_FLOOR`` (a value of
  round-off size, a residual of an exact solve, is held below ``ABSOLUTE_FLOOR``). A metric whose
  spread is above ``JUMP_REL`` of its value jumped in some run: a tick changed phase bin or a
  switching sign flipped, a change that does not scale with the kick, so round-off of any size
  can cause the same jump; it gets ``JUMP_FACTOR`` times the largest jump measured.

A controller that changes behaviour moves the metrics by far more: a 1 % change of one gain
moves the force and tracking metrics by 1e-4 to 1e-2 of their values, and the test of that
below must fail the comparison.

The durations keep each run to a few seconds: the Solanes scenario's whole 40 s (three laps
along the plate); Gierlak's first 15 s (from 50 % estimates, before the adaptation's growth
makes the run sensitive: at 30 s a kick of 1e-12 rad moves its chattering by 1e-3).

Regenerate the golden files (after a change of behaviour that is meant) with::

    python tests/test_golden_runs.py --regenerate
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import wbc
from wbc.model.robot import load_robot
from wbc.runs.metrics import metric_info
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario

GOLDEN = Path(__file__).parent / "golden"
DURATIONS = {  # [s] scenario -> the duration of its golden run
    "solanes2018_obstacle_midpoint": 40.0,
    "gierlak2021_adaptation_half": 15.0,
}
GAIN_CHANGE = {  # scenario -> one gain 1 % off (the change the golden run must catch)
    "solanes2018_obstacle_midpoint": "controller.stack.levels[1].tasks[0].kp=3.03",  # K_Tp 3.0
    "gierlak2021_adaptation_half": "controller.stack.levels[0].tasks[0].lambda_normal=3.535",
}
KICK = 1.0e-12  # [rad] the kick of one joint of the initial configuration
SMOOTH_FACTOR = 100.0  # [-] tolerance over the kick's spread, smooth metrics
JUMP_REL = 1.0e-6  # [-] a spread above this fraction of the value is a jump
JUMP_FACTOR = 3.0  # [-] tolerance over the largest jump measured
RELATIVE_FLOOR = 1.0e-9  # [-] smallest tolerance, relative to the value
ABSOLUTE_FLOOR = 1.0e-12  # smallest tolerance, in the metric's unit (round-off-sized values)
COUNTED = {"warnings"}  # metrics held by their number of entries


def _metrics(scenario: str, overrides: list[str]) -> tuple[dict[str, Any], str]:
    """The non-timing metrics of a run of ``scenario`` for its golden duration, and its solver."""
    spec = load_scenario(scenario, [f"duration={DURATIONS[scenario]}", *overrides])
    record = run(spec, progress=False)
    kept = {}
    for name, value in record.metrics.items():
        info = metric_info(name)
        if info is None or info.group != "timing":
            kept[name] = value
    return kept, record.solver


def _is_continuous(value: Any) -> bool:
    return isinstance(value, float)


def _tolerance(name: str, value: Any, spread: float) -> tuple[str | float, str]:
    """The tolerance of one metric and why, from its value and the kick's spread."""
    if name in COUNTED:
        return "count", "texts quoting measured values to a few digits: their number is exact"
    if not _is_continuous(value):
        return "exact", "a count, flag, name or list"
    floor = max(RELATIVE_FLOOR * abs(value), ABSOLUTE_FLOOR)
    if abs(value) + JUMP_FACTOR * spread <= ABSOLUTE_FLOOR:
        return floor, "round-off sized (a residual of an exact solve): held below the floor"
    if spread == 0.0:
        return floor, "did not move under the kicks (whole ticks, a limit, or one extreme sample)"
    if spread > JUMP_REL * abs(value):
        return max(JUMP_FACTOR * spread, floor), (
            f"jumped under the kicks ({spread / abs(value):.1e} of its value: a tick changing "
            f"phase bin or a switching sign): {JUMP_FACTOR:g} x the largest jump"
        )
    return max(SMOOTH_FACTOR * spread, floor), (
        f"moves smoothly with the kicks: {SMOOTH_FACTOR:g} x their spread"
    )


def regenerate(scenario: str) -> dict[str, Any]:
    """Run the scenario, kicked and not, and write its golden file; returns what it wrote."""
    base, solver = _metrics(scenario, [])
    q_home = load_robot(load_scenario(scenario).spec.robot).q_home
    kicked = []
    for joint in range(len(q_home)):
        for sign in (1.0, -1.0):
            q = q_home.copy()
            q[joint] += sign * KICK
            q_text = ",".join(repr(float(x)) for x in q)
            kicked.append(_metrics(scenario, [f"initial.q=[{q_text}]"])[0])
    metrics = {}
    for name, value in base.items():
        entry: dict[str, Any] = {"value": value}
        spread = 0.0
        if _is_continuous(value):
            spread = max(abs(k[name] - value) for k in kicked)
            entry["kick_spread"] = spread
        entry["tolerance"], entry["why"] = _tolerance(name, value, spread)
        metrics[name] = entry
    golden = {
        "scenario": scenario,
        "duration_s": DURATIONS[scenario],
        "solver": solver,
        "wbc_version": wbc.__version__,
        "kicks": f"{len(kicked)} runs, each joint of q_home moved by +-{KICK:g} rad",
        "regenerate": "python tests/test_golden_runs.py --regenerate",
        "metrics": metrics,
    }
    GOLDEN.mkdir(exist_ok=True)
    text = json.dumps(golden, indent=1, allow_nan=False)
    (GOLDEN / f"{scenario}.json").write_text(text + "\n", encoding="utf-8")
    return golden


def _golden(scenario: str) -> dict[str, Any]:
    return json.loads((GOLDEN / f"{scenario}.json").read_text(encoding="utf-8"))


def mismatches(golden: dict[str, Any], metrics: dict[str, Any]) -> list[str]:
    """Each golden metric outside its tolerance or missing, as ``name: ...`` lines.

    A metric the golden file does not hold yet (one added since) is not a change of behaviour:
    it is left out until the files are regenerated.
    """
    out = []
    expected = golden["metrics"]
    out.extend(f"{name}: missing from the run" for name in sorted(set(expected) - set(metrics)))
    for name in sorted(set(expected) & set(metrics)):
        want, got, tol = expected[name]["value"], metrics[name], expected[name]["tolerance"]
        if tol == "count":
            ok = len(got) == len(want)
        elif tol == "exact":
            ok = got == want
        else:
            ok = isinstance(got, float) and math.isfinite(got) and abs(got - want) <= tol
        if not ok:
            out.append(f"{name}: got {got!r}, golden {want!r} (tolerance {tol})")
    return out


@pytest.mark.parametrize("scenario", sorted(DURATIONS))
def test_the_golden_run_keeps_every_metric_within_its_tolerance(scenario):
    golden = _golden(scenario)
    assert golden["duration_s"] == DURATIONS[scenario]
    metrics, solver = _metrics(scenario, [])
    assert solver == golden["solver"]
    assert mismatches(golden, metrics) == []


@pytest.mark.parametrize("scenario", sorted(DURATIONS))
def test_a_one_percent_gain_change_trips_the_golden_run(scenario):
    metrics, _ = _metrics(scenario, [GAIN_CHANGE[scenario]])
    tripped = mismatches(_golden(scenario), metrics)
    # the force and tracking metrics move 1e-4 to 1e-2 of their values, 1e3 to 1e7 tolerances
    assert any(line.startswith(("force_rms", "tracking_rms")) for line in tripped), tripped


def test_the_tolerances_are_the_stated_rules():
    """Each golden tolerance is the rule's for its value and spread (a hand edit shows)."""
    for scenario in DURATIONS:
        for name, entry in _golden(scenario)["metrics"].items():
            spread = entry.get("kick_spread", 0.0)
            assert (entry["tolerance"], entry["why"]) == _tolerance(name, entry["value"], spread)
            if not isinstance(entry["tolerance"], str):
                assert np.isfinite(entry["tolerance"]) and entry["tolerance"] > 0, name


if __name__ == "__main__":
    if sys.argv[1:] != ["--regenerate"]:
        sys.exit("usage: python tests/test_golden_runs.py --regenerate")
    for name in DURATIONS:
        written = regenerate(name)
        print(f"{name}: {len(written['metrics'])} metrics -> tests/golden/{name}.json")
