r"""6.5, Fig. 5: the phases during which each obstacle inequality is active.

The paper: "the inequality for the X-axis becomes active during seven phases, whereas that for
the Y-axis becomes active during nine phases" (its 200-s experiment, obstacles brought in by
hand at times the text does not give). A phase is an interval in which the row is active
(the controller's ``active_in_x`` / ``active_in_y``: :math:`\sigma_{in}` at or past its
boundary); at the boundary the sliding mode lets go and comes back within a few ticks, so
activations less than ``gap`` apart are one phase (:func:`active_phases`, counted for several
gaps to show the count does not hang on the choice). Each phase is matched with the obstacle
pushes of :func:`wbc.papers.solanes2018.gains.obstacle_phases` (lateral force above 5 N).

``wbc study run solanes2018_active_phases`` runs the two variants of ``solanes2018_dynamic``
(:func:`wbc.papers.solanes2018.studies.gains.variants`): the compressed 60-65 s experiment in
which the obstacles are on the path from 44.5 s (the plate at the mid-point, pushing along x,
and the block at the lowest point, along y, gone at 55 s).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from wbc.papers.solanes2018 import gains as claims
from wbc.papers.solanes2018.studies.gains import GainParams
from wbc.papers.solanes2018.studies.gains import variants as gain_variants
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, VariantStudy

GAPS = (0.0, 0.5, 1.0, 2.0)
"""[s] Activations closer than this are one phase (0: every activation counts)."""

PAPER_PHASES = {"x": 7, "y": 9}
"""6.5: phases of each inequality in the paper's experiment."""


def active_phases(t: np.ndarray, active: np.ndarray, gap: float) -> list[tuple[float, float]]:
    """Intervals [s] of ``active`` (bool per tick), those less than ``gap`` [s] apart merged."""
    t = np.asarray(t, float)
    on = np.asarray(active, bool)
    starts = np.flatnonzero(on & ~np.r_[False, on[:-1]])
    ends = np.flatnonzero(on & ~np.r_[on[1:], False])
    phases: list[tuple[float, float]] = []
    for s, e in zip(starts, ends, strict=True):
        if phases and t[s] - phases[-1][1] <= gap:
            phases[-1] = (phases[-1][0], float(t[e]))
        else:
            phases.append((float(t[s]), float(t[e])))
    return phases


def overlaps(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether two intervals [s] overlap."""
    return a[0] <= b[1] and b[0] <= a[1]


def count_phases(columns: dict) -> dict:
    """Per axis: phases per gap, those of the 1-s gap with the pushes they overlap."""
    t = columns["t"]
    out: dict[str, Any] = {}
    for axis in ("x", "y"):
        active = np.asarray(columns[f"active_in_{axis}"]) > 0.5
        force = np.abs(columns[f"true_f{axis}"])
        pushes = claims.obstacle_phases({"t": t, "true_fx": force, "true_fy": 0.0 * force})
        merged = active_phases(t, active, 1.0)
        out[axis] = {
            "paper_phases": PAPER_PHASES[axis],
            "phases_by_gap_s": {f"{g:g}": len(active_phases(t, active, g)) for g in GAPS},
            "phases_1s_gap_s": [[round(a, 2), round(b, 2)] for a, b in merged],
            "pushes_above_5N_s": [[round(a, 2), round(b, 2)] for a, b in pushes],
            "phases_without_push": sum(not any(overlaps(p, q) for q in pushes) for p in merged),
            "active_ticks": int(np.count_nonzero(active)),
        }
    return out


@STUDIES.register("solanes2018_active_phases")
class ActivePhases(VariantStudy):
    """6.5, Fig. 5: how many phases each inequality is active on ``solanes2018_dynamic``."""

    name = "solanes2018_active_phases"
    description = "6.5, Fig. 5: phases of the active x and y inequalities (paper: 7 and 9)"
    Params = GainParams

    def variants(self, params: Any) -> list[Variant]:
        """``solanes2018_dynamic`` (obstacles from 44.5 s) and ``_dynamic_delay``."""
        return gain_variants("dynamic", params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per run and axis: the phases per merging gap, matched with the obstacle pushes."""
        return {
            "active_phases": {
                r.variant.label: {"stop": r.stop_reason, **count_phases(r.columns)}
                for r in results
                if "t" in r.columns
            }
        }
