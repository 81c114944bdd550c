"""The Gierlak 2021 metrics of a run: the errors the paper plots in Fig. 12-13, as numbers.

Registered in :data:`wbc.runs.metric_registry.METRICS` (lazily, by the pack's ``__init__``): a
run of the ``cooperative_force`` task (its ``e_tau_*``, ``delta`` and ``force_en`` columns) gets
them in ``metrics.json``, from ``metrics.tracking_start`` on (the paper's errors after the
approach), any other run none.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from wbc.runs.metric_registry import METRICS, MetricInfo, MetricSource

INFO = {
    "gierlak_tangential_error_rms": MetricInfo(
        "m", "RMS of the tangential error |e_tau| of eq. (5) (Fig. 12a, c)", "paper"
    ),
    "gierlak_tangential_error_max": MetricInfo(
        "m", "largest tangential error |e_tau| of eq. (5)", "paper"
    ),
    "gierlak_force_error_rms": MetricInfo(
        "N", "RMS of the normal force error F_en - F_end (Fig. 12b)", "paper"
    ),
    "gierlak_deformation_error_max": MetricInfo(
        "m", "largest |delta|, the deformation error of eq. (7) (Fig. 12d)", "paper"
    ),
}
"""The pack's metrics."""


def compute(columns: Mapping[str, np.ndarray], spec: Any) -> dict[str, Any]:
    """The metrics of :data:`INFO`, or none without the task's columns or samples."""
    needed = ("t", "e_tau_1", "e_tau_2", "force_en", "force_end", "delta")
    if not all(c in columns for c in needed):
        return {}
    start = spec.metrics.tracking_start if spec is not None else 0.0
    kept = np.asarray(columns["t"]) >= (start or 0.0)
    if not kept.any():
        return {}
    e_tau = np.hypot(columns["e_tau_1"][kept], columns["e_tau_2"][kept])
    force_error = columns["force_en"][kept] - columns["force_end"][kept]
    return {
        "gierlak_tangential_error_rms": float(np.sqrt(np.mean(e_tau**2))),
        "gierlak_tangential_error_max": float(np.max(e_tau)),
        "gierlak_force_error_rms": float(np.sqrt(np.mean(force_error**2))),
        "gierlak_deformation_error_max": float(np.max(np.abs(columns["delta"][kept]))),
    }


METRICS.register("gierlak2021")(MetricSource(INFO, compute))
