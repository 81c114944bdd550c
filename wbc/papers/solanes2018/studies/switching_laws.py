"""7.2, Fig. 10a-b: both laws' contact forces switch around the reference with a similar magnitude.

``wbc study run solanes2018_switching_laws`` runs the variants of ``solanes2018_lateral``
(:func:`wbc.papers.solanes2018.studies.fidelity.lateral_variants`: the ASMC, the CAC with and
without the lateral forces fed back, on the obstacles of ``solanes2018_asmc_obstacles``, on the
bundled pair's ``pd`` plant and on the profile's servo with the CAC's re-tuned z row), the ASMC
with eq. (21) read as the pseudo-code writes it (``step: weight``, the Section 7 reading), and
measures the normal-force error and the torques about the tool's x and y axes before the
obstacles come up (4-12 s) and while they do (12 s to the end) with :mod:`.switching`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from wbc.papers.solanes2018.studies import switching
from wbc.papers.solanes2018.studies.fidelity import DurationParams, lateral_variants
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, VariantStudy

WEIGHT_STEP = "controller.updaters[0].step=weight"
"""Eq. (21) as the pseudo-code writes it, the reading of the Section 7 scenarios."""

WINDOWS = {"before_obstacles_4_12_s": (4.0, 12.0), "obstacles_12_end_s": (12.0, float("inf"))}
"""[s] Before the first obstacle comes up (12 s) and from then to the end."""

PAIRS = ("lat", "lat_profile")
"""Prefixes of the two plants of :func:`lateral_variants`."""


def force_switching_variants(duration: float | None = None) -> list[Variant]:
    """The variants of ``solanes2018_lateral``, the ASMC's eq. (21) read as ``step: weight``."""
    out = []
    for v in lateral_variants(duration):
        if v.label.endswith("_asmc"):
            v = replace(v, overrides=(*v.overrides, WEIGHT_STEP))
        out.append(v)
    return out


def law_forces(columns: dict) -> dict:
    """Per window: :func:`switching.contact_switching` (the force error and the torques)."""
    t = columns["t"]
    out = {}
    for name, (a, b) in WINDOWS.items():
        if t[-1] < a + 1.0:
            continue
        out[name] = switching.contact_switching(columns, a, b)
    return out


def compare_laws(by: dict) -> dict:
    """Per plant, window and signal: the RMS ratio CAC / ASMC, the verdicts of :mod:`.switching`."""
    out: dict = {}
    for prefix in PAIRS:
        asmc, cac = by.get(f"{prefix}_asmc"), by.get(f"{prefix}_cac")
        if not asmc or not cac:
            continue
        for name in WINDOWS:
            if name not in asmc or name not in cac:
                continue
            out[f"{prefix}:{name}"] = {}
            for signal, a in asmc[name].items():
                c = cac[name][signal]
                out[f"{prefix}:{name}"][signal] = {
                    "rms_ratio_cac_over_asmc": round(c["rms"] / a["rms"], 3),
                    "similar_magnitude": switching.similar_magnitude(a, c),
                    "both_switch_around_reference": bool(a["switches"] and c["switches"]),
                }
    return out


@STUDIES.register("solanes2018_switching_laws")
class SwitchingLaws(VariantStudy):
    """7.2, Fig. 10a-b: the contact forces of both laws on the obstacles, switching and size."""

    name = "solanes2018_switching_laws"
    description = "7.2, Fig. 10a-b: do both laws' forces switch around the reference alike?"
    Params = DurationParams

    def variants(self, params: Any) -> list[Variant]:
        """``solanes2018_lateral``'s runs, the ASMC with ``step: weight``."""
        return force_switching_variants(params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per run the force and torque statistics; per plant the two laws compared."""
        by = {
            r.variant.label: {"stop": r.stop_reason, **law_forces(r.columns)}
            for r in results
            if "t" in r.columns
        }
        return {
            "switching_laws": {
                "runs": by,
                "compared": compare_laws(by),
                "definitions": {
                    "similar_factor": switching.SIMILAR_FACTOR,
                    "min_crossings_hz": switching.MIN_CROSSINGS_HZ,
                    "balance": list(switching.BALANCE),
                    "switching_band_hz": switching.SWITCHING_BAND_HZ,
                },
            }
        }
