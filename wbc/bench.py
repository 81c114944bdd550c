"""Per-tick cost of each solver on a scenario's stack, split into snapshot / tasks / solve.

The controller runs in the closed loop of the scenario (so the states are realistic); each
tick's parts are timed with ``perf_counter_ns``. Speed is measured here, never asserted in tests.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wbc.scenario import Scenario
from wbc.session import Session


def bench_solver(scenario: Scenario, solver: str, ticks: int = 500) -> dict[str, Any]:
    """Run ``ticks`` control ticks of the scenario with ``solver``; return the timing stats [us]."""
    session = Session(scenario, solver)
    session.reset()
    n = 0
    while n < ticks and session.step():
        n += 1
    cols = session.log.columns()
    out: dict[str, Any] = {"solver": solver, "ticks": n, "stopped": session.stop_reason}
    skip = min(10, max(n - 1, 0))  # the first ticks allocate workspaces
    for part in ("snapshot", "tasks", "solve", "tick"):
        c = cols[f"{part}_us"][skip:] if n else np.zeros(1)
        out[f"{part}_median"] = float(np.median(c))
        out[f"{part}_p99"] = float(np.percentile(c, 99))
    return out


def bench_plant(scenario: Scenario) -> dict[str, Any]:
    """Cost [us] of one plant step (dynamics, contact, sensor), timed inside the closed loop.

    Reported over all ticks and over the ticks in contact (every face point touching, for a
    flat tool pressed perpendicular).
    """
    session = Session(scenario)
    session.reset()
    contact_ticks = []
    for _ in range(session.n_ticks):
        if not session.step():
            break
        st = session.plant.state
        if st.contact is not None:
            contact_ticks.append(bool(np.all(np.asarray(st.contact.penetration) > 0)))
        else:
            contact_ticks.append(False)
    cols = session.log.columns()
    # the cost of the period that ended at tick k+1 is in row k+1
    c = cols["plant_step_us"][1 : len(contact_ticks) + 1]
    contact_ticks = contact_ticks[: c.size]
    touching = np.array(contact_ticks, dtype=bool)
    return {
        "plant_step_median": float(np.median(c)),
        "plant_step_p99": float(np.percentile(c, 99)),
        "plant_step_contact_median": float(np.median(c[touching])) if touching.any() else None,
        "ticks_all_points_in_contact": int(touching.sum()),
    }


def format_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of bench rows."""
    head = "| solver | ticks | snapshot | tasks | solve | tick median | tick p99 | p99/median |"
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['solver']} | {r['ticks']} | {r['snapshot_median']:.1f} | "
            f"{r['tasks_median']:.1f} | {r['solve_median']:.1f} | {r['tick_median']:.1f} | "
            f"{r['tick_p99']:.1f} | {r['tick_p99'] / r['tick_median']:.2f} |"
        )
    return "\n".join(lines) + "\n\n(all times in us, medians unless marked p99)"
