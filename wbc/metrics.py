"""Scored metrics of a run, written to ``metrics.json`` (units in the key or documented)."""

from __future__ import annotations

from typing import Any

import numpy as np


def percentile(x: np.ndarray, p: float) -> float:
    """Percentile of the finite values (NaN if none)."""
    x = x[np.isfinite(x)]
    return float(np.percentile(x, p)) if x.size else float("nan")


def tracking_rms(columns: dict[str, np.ndarray], axes: list[str], t_start: float) -> float:
    """RMS [m] of the position error norm over ``axes`` (subset of x y z) from ``t_start`` [s]."""
    t = columns["t"]
    sel = t >= t_start
    if not axes or not np.any(sel):
        return float("nan")
    err2 = sum((columns[f"tool_{a}"][sel] - columns[f"ref_{a}"][sel]) ** 2 for a in axes)
    return float(np.sqrt(np.mean(err2)))


def compute(columns: dict[str, np.ndarray], scenario, session, wall_s: float) -> dict[str, Any]:
    """All metrics of a run.

    Keys: ``tracking_rms`` [m], ``tick_us_median``/``tick_us_p99`` [us] (and the split into
    snapshot, tasks, solve), ``duration_s`` [s] simulated, ``wall_s`` [s], ``completed``,
    ``stop_reason``, ``level_residual_max`` per level, ``hard_violation_max``.
    """
    spec = scenario.spec
    t = columns.get("t", np.zeros(0))
    n = t.size
    dt = 1.0 / spec.controller.rate_hz
    axes = []
    if session.tracking is not None:
        axes = [a for a in session.tracking.params.axes if a in ("x", "y", "z")]
    out: dict[str, Any] = {
        "scenario": spec.name,
        "solver": session.solver_name,
        "completed": session.stop_reason is None,
        "stop_reason": session.stop_reason,
        "duration_s": float(n * dt),
        "wall_s": float(wall_s),
        "tracking_rms": tracking_rms(columns, axes, spec.metrics.tracking_start) if n else None,
        "tracking_axes": axes,
    }
    if n:
        for k in ("tick", "snapshot", "tasks", "solve"):
            c = columns[f"{k}_us"]
            out[f"{k}_us_median"] = percentile(c, 50)
            out[f"{k}_us_p99"] = percentile(c, 99)
        k = 1
        while f"res_eq_{k}" in columns:
            out[f"level{k}_residual_max"] = float(np.nanmax(columns[f"res_eq_{k}"]))
            k += 1
        out["hard_violation_max"] = float(np.nanmax(columns["hard_violation"]))
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in out.items()}
