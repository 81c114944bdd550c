"""7.3, Fig. 11a: the CAC's forces do not switch around the reference on the lifted, turning target.

The paper: "the forces of the CAC approach are not properly switching around the reference
values in the time interval 9 s-85 s, which corresponds to the phase when the flat object is
held above the table and its orientation is being modified". ``wbc study run
solanes2018_lifted_target`` runs ``solanes2018_cac_target_motion`` and
``solanes2018_asmc_target_motion`` (the target rises 4 mm over 6-12 s, turns 10 degrees about x
over 12-16 s, then about y over 24-28 s) as they are, and again with the target's stiffness that
of a plate held above the table (:data:`HELD_STIFFNESS`, as ``solanes2018_dynamic`` lifts it),
and measures per phase the normal-force error and the torques with :mod:`.switching`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from wbc.papers.solanes2018.studies import switching
from wbc.papers.solanes2018.studies.fidelity import DurationParams
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, VariantStudy

HELD_STIFFNESS = 4000.0
"""[N/m] The target held above the table, unsupported (``solanes2018_dynamic``, 22-38 s)."""

PHASES = {
    "on_table_3_6_s": (3.0, 6.0),
    "lifting_6_12_s": (6.0, 12.0),
    "turning_about_x_12_24_s": (12.0, 24.0),
    "turning_about_y_24_end_s": (24.0, float("inf")),
}
"""[s] The target's phases in ``solanes2018_*_target_motion``."""

MOVING = (6.0, float("inf"))
"""[s] The whole of the target's motion (the paper's 9-85 s)."""


def lifted_target_variants(duration: float | None = None) -> list[Variant]:
    """Both laws on the moving target, on the table's stiffness and on the held one's."""
    extra = () if duration is None else (f"duration={duration:g}",)
    held = (f"plant.surface.stiffness={HELD_STIFFNESS:g}",)
    out = []
    for law in ("cac", "asmc"):
        scenario = f"solanes2018_{law}_target_motion"
        out += [Variant(law, scenario, extra), Variant(f"{law}_held", scenario, (*held, *extra))]
    return out


def phase_forces(columns: dict) -> dict:
    """Per phase and over the whole motion: :func:`switching.contact_switching`."""
    t = columns["t"]
    out = {}
    for name, (a, b) in {**PHASES, "moving_6_end_s": MOVING}.items():
        if t[-1] < a + 1.0:
            continue
        out[name] = switching.contact_switching(columns, a, b)
    return out


@STUDIES.register("solanes2018_lifted_target")
class LiftedTarget(VariantStudy):
    """7.3, Fig. 11a: the CAC's and the ASMC's forces while the target rises and turns."""

    name = "solanes2018_lifted_target"
    description = "7.3, Fig. 11a: do the CAC's forces switch around the reference as it moves?"
    Params = DurationParams

    def variants(self, params: Any) -> list[Variant]:
        """Both laws, the target on the table's and on the held stiffness."""
        return lifted_target_variants(params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per run and phase: offset, RMS, crossings, balance, whether it switches."""
        return {
            "lifted_target": {
                r.variant.label: {"stop": r.stop_reason, **phase_forces(r.columns)}
                for r in results
                if "t" in r.columns
            }
        }
