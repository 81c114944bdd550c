"""The two backends of the ``hqp`` solver on the problems of every bundled scenario's stack.

Runs each bundled scenario with the ``hqp`` solver's default backend (the ProxSuite cascade)
for ``--seconds`` of simulated time (15 s by default: the obstacles of ``*_obstacles`` come up
at 12 s), keeps every tick's problem, then solves each problem again with both backends, tick
after tick (each backend warm-starts as it would in the loop), and prints a markdown table::

    python benchmarks/daqp_compare.py [--seconds 15] [--scenario NAME ...]

Per scenario: the ticks, those with the tool in contact (a true normal force), per level the
largest difference over the ticks of the level's residual ``hypot(||A x - b||, ||violation||)``
between the backends (in the level's own units), the ticks where they differ by more than
1e-3 and, of those, at how many a cascade started cold does better than the warm-started one
(plain residuals, lexicographically) and at how many DAQP's answer is lexicographically the
lower in unit rows (each row divided by its norm, the measure DAQP minimises:
:mod:`wbc.solvers.daqp_hierarchy`), the largest hard-row violation of the DAQP answers, and
the median time of one solve of each backend [us] (building the problem excluded, stacking the
rows for DAQP included).

The last row runs ``solanes2018_asmc_obstacles`` with its force limit as a QP barrier
(``mode: qp``, without its sliding-mode gain updater): true inequality rows in level 1, where
the bundled stacks have inequalities among their hard rows only.
"""

from __future__ import annotations

import argparse
import copy
import statistics

import numpy as np

from wbc.bundled import bundled_names
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.solvers import SOLVERS
from wbc.solvers.problem import LevelRows, Problem

INEQUALITY_VARIANT = (  # the force limit as a QP barrier: real inequality rows in level 1
    "solanes2018_asmc_obstacles",
    (
        "controller.stack.levels[0].tasks[1].mode=qp",
        "controller.updaters=[{type: switching_gain, task: force_equality, mu: 0.02}]",
    ),
    "solanes2018_asmc_obstacles + force_limit mode: qp",
)


def record(name: str, overrides: tuple[str, ...], seconds: float) -> tuple[str, list, np.ndarray]:
    """The stack's name, the problem of every tick and the true normal force [N] per tick."""
    scenario = load_scenario(name, [f"duration={seconds}", *overrides], solver="hqp")
    session = Session(scenario, solver="hqp")
    session.reset()
    problems: list[Problem] = []
    for _ in range(session.n_ticks):
        running = session.step()
        if session.last is not None and session.last.result is not None:
            problems.append(copy.deepcopy(session.stack.problem))
        if not running:
            break
    force = np.asarray(session.recorder.columns()["force_n"])[: len(problems)]
    return session.stack.name, problems, force


DIFFERS = 1e-3  # a level's residuals "differ" above this (in the level's units)
UNIT_TOL = 1e-5  # [-] unit residuals equal to DAQP's tolerance (primal_tol 1e-6 per row)


def level_residual(residual_eq: np.ndarray, residual_in: np.ndarray) -> np.ndarray:
    """Per level, ``hypot`` of its equality residual and its inequality violation."""
    return np.hypot(residual_eq, residual_in)


def unit_residual(rows: LevelRows, x: np.ndarray) -> float:
    """The residual DAQP minimises: each row's violation divided by the row's norm."""
    cx = rows.C @ x
    violation = np.concatenate(
        [rows.A @ x - rows.b, np.maximum(0.0, np.maximum(cx - rows.upper, rows.lower - cx))]
    )
    norms = np.concatenate([np.linalg.norm(rows.A, axis=1), np.linalg.norm(rows.C, axis=1)])
    return float(np.linalg.norm(violation[norms > 0] / norms[norms > 0]))


def lexicographically_lower(r: np.ndarray, reference: np.ndarray, tol: float) -> bool:
    """Whether ``r`` is lower at the first level where it and ``reference`` differ by > tol."""
    apart = np.flatnonzero(np.abs(r - reference) > tol)
    return bool(apart.size and r[apart[0]] < reference[apart[0]])


def compare(problems: list[Problem]) -> dict:
    """Both backends on the same problems, in order: residual differences and times.

    A tick whose level residuals differ by more than :data:`DIFFERS` is looked at twice more:
    whether a cascade started cold on it does better (plain residuals, lexicographically: the
    loop's warm start then led the cascade to a worse point it reports as solved), and whether
    DAQP's answer is the better one in DAQP's own measure, a lower residual in unit rows at the
    first level where the two differ by more than :data:`UNIT_TOL` (the backends' different
    measures of a level that cannot be met, and the cascade's regularisation, which leaves a
    level of small rows met only to about ``eps / sigma^2``).
    """
    cls = SOLVERS.get("hqp")
    cascade = cls(cls.Options(backend="proxsuite"))
    daqp = cls(cls.Options(backend="daqp"))
    diff = np.zeros(len(problems[0].levels))
    hard = 0.0
    times: dict[str, list[float]] = {"proxsuite": [], "daqp": []}
    failures = {"proxsuite": 0, "daqp": 0}
    differing = {"ticks": 0, "cold_better": 0, "daqp_lower_in_unit_rows": 0}
    for problem in problems:
        a = cascade.solve(problem)
        b = daqp.solve(problem)
        times["proxsuite"].append(a.solve_us)
        times["daqp"].append(b.solve_us)
        failures["proxsuite"] += not a.ok
        failures["daqp"] += not b.ok
        if not (a.ok and b.ok):
            continue
        ra = level_residual(a.residual_eq, a.residual_in)
        rb = level_residual(b.residual_eq, b.residual_in)
        diff = np.maximum(diff, np.abs(rb - ra))
        hard = max(hard, b.hard_violation)
        if np.abs(rb - ra).max() > DIFFERS:
            differing["ticks"] += 1
            cold = cls(cls.Options(backend="proxsuite")).solve(problem)
            rc = level_residual(cold.residual_eq, cold.residual_in)
            differing["cold_better"] += lexicographically_lower(rc, ra, DIFFERS)
            ua = np.array([unit_residual(lv, a.x) for lv in problem.levels])
            ub = np.array([unit_residual(lv, b.x) for lv in problem.levels])
            differing["daqp_lower_in_unit_rows"] += lexicographically_lower(ub, ua, UNIT_TOL)
    return {
        "level_diff": diff,
        "hard_violation_daqp": hard,
        "median_us": {k: statistics.median(v) for k, v in times.items()},
        "failures": failures,
        "differing": differing,
    }


def table(rows: list[tuple[str, str, int, int, dict]]) -> str:
    """The markdown table of the comparison."""
    head = (
        "| scenario | stack | ticks | in contact | max abs. difference of the level residuals "
        f"(level: value) | ticks differing by > {DIFFERS:g} (a cold cascade does better; daqp "
        "lexicographically lower in unit rows) | max hard violation, daqp | median us, "
        "proxsuite | median us, daqp | failed solves (proxsuite / daqp) |"
    )
    lines = [head, "|" + "---|" * 10]
    for name, stack, ticks, contact, c in rows:
        levels = ", ".join(f"{k + 1}: {v:.1e}" for k, v in enumerate(c["level_diff"]))
        d = c["differing"]
        lines.append(
            f"| {name} | {stack} | {ticks} | {contact} | {levels} | {d['ticks']} "
            f"({d['cold_better']}; {d['daqp_lower_in_unit_rows']}) | "
            f"{c['hard_violation_daqp']:.1e} | {c['median_us']['proxsuite']:.0f} | "
            f"{c['median_us']['daqp']:.0f} | {c['failures']['proxsuite']} / "
            f"{c['failures']['daqp']} |"
        )
    return "\n".join(lines)


def main() -> None:
    """Record every scenario asked for, compare the backends on its problems, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=15.0, help="simulated time per run [s]")
    parser.add_argument("--scenario", action="append", default=None, help="default: all bundled")
    args = parser.parse_args()
    runs = [(name, (), name) for name in args.scenario or bundled_names("scenarios")]
    if args.scenario is None:
        runs.append(INEQUALITY_VARIANT)
    rows = []
    for name, overrides, label in runs:
        stack, problems, force = record(name, overrides, args.seconds)
        contact = int(np.count_nonzero(force > 0.0))
        rows.append((label, stack, len(problems), contact, compare(problems)))
    print(table(rows))


if __name__ == "__main__":
    main()
