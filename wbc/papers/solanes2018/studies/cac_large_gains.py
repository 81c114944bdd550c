r"""7.5, second paragraph: the CAC with large gains and sensor noise switches like the sliding mode.

``wbc study run solanes2018_cac_large_gains`` runs ``solanes2018_cac_noise`` (the CAC on the
conditions of ``solanes2018_noise``) at the three noise levels of ``solanes2018_noise``
(:data:`wbc.papers.solanes2018.studies.gains.NOISE`) with three z rows, and the ASMC's runs of
``solanes2018_noise`` beside them, and compares the normal-force error with :mod:`.switching`.

"Large" is chosen with the one-axis model of the CAC loop (:mod:`wbc.papers.solanes2018.cac`)
on the scenario's own plant, along the paper's ratio :math:`C_d / M_d = 5` 1/s (the gain of the
admittance is :math:`1 / M_d`; a scale :math:`s` multiplies :math:`M_{d,z}` and :math:`C_{d,z}`):

- ``paper``: the 7.1 row, :math:`s = 1`;
- ``fastest``: the scale of the smallest spectral radius, the lowest settling time: 7.1's own
  criterion ("the fastest response ... without compromising the system stability") applied on
  this plant, whose soft ``pd`` servo leaves the 7.1 row well inside its margin;
- ``edge``: the smallest scale (the largest gain) whose radius is still
  :data:`EDGE_RADIUS`, on the stability edge's side of ``fastest``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache
from typing import Any

import numpy as np
from pydantic import Field

from wbc.papers.solanes2018 import cac
from wbc.papers.solanes2018.studies import switching
from wbc.papers.solanes2018.studies.fidelity import z_gains
from wbc.papers.solanes2018.studies.gains import NOISE
from wbc.papers.solanes2018.studies.gains import variants as gain_variants
from wbc.runs.scenario import load_scenario
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, StudyParams, VariantStudy

SCENARIO = "solanes2018_cac_noise"
EDGE_RADIUS = 0.99
"""[-] Spectral radius of the ``edge`` row: its slowest mode decays by 1 % per period."""

SETTLED = 4.0  # [s] from the end of the approach and the circle's ramp
SCALE_RANGE = (0.05, 1.0)  # [-] where ``fastest`` is searched (the edge lies near 0.12)


@cache
def z_rows() -> dict[str, dict]:
    """The three z rows: their scale of 7.1's, ``M_d``, ``C_d``, the model's radius."""
    plant = cac.loop_plant(load_scenario(SCENARIO))
    paper = cac.PAPER_Z_ROW
    grid = np.exp(np.linspace(math.log(SCALE_RANGE[0]), math.log(SCALE_RANGE[1]), 241))
    radii = np.array([cac.spectral_radius(paper.scaled(s), plant) for s in grid])
    scales = {
        "paper": 1.0,
        "fastest": float(grid[int(np.argmin(radii))]),
        "edge": cac.fastest_stable_scale(paper, plant, EDGE_RADIUS, lo=SCALE_RANGE[0], hi=1.0),
    }
    out = {}
    for name, s in scales.items():
        row = paper.scaled(s)
        rho = cac.spectral_radius(row, plant)
        out[name] = {
            "scale": round(s, 4),
            "mass_kg": round(row.mass, 3),
            "damping_N_s_m": round(row.damping, 3),
            "radius_model": round(rho, 5),
            "settling_2pc_s": round(cac.settling_time(rho, plant.control_period), 3),
        }
    return out


def cac_large_gains_variants(duration: float | None = None) -> list[Variant]:
    """The CAC per z row and noise level, and the ASMC's noise runs."""
    extra = () if duration is None else (f"duration={duration:g}",)
    out = []
    for name, row in z_rows().items():
        gains = z_gains(cac.CacRow(row["mass_kg"], row["damping_N_s_m"]))
        for level, noise in NOISE.items():
            out.append(Variant(f"cac_{name}_{level}", SCENARIO, (*gains, *noise, *extra)))
    out += [
        Variant(v.label.replace("noise_", "asmc_"), v.scenario, v.overrides)
        for v in gain_variants("noise", duration)
    ]
    return out


def contact_forces(columns: dict) -> dict:
    """:func:`switching.contact_switching` from :data:`SETTLED` to the end.

    Empty for a run stopped before a second past :data:`SETTLED`.
    """
    if columns["t"][-1] < SETTLED + 1.0:
        return {}
    return switching.contact_switching(columns, SETTLED)


def against_asmc(runs: dict) -> dict:
    """Per CAC run and signal: RMS and peak over the ASMC's at the same noise, similar or not."""
    out: dict[str, dict] = {}
    for label, signals in runs.items():
        level = label.rsplit("_", 1)[1]
        asmc = runs.get(f"asmc_{level}", {})
        if not label.startswith("cac_"):
            continue
        out[label] = {}
        for name, stats in signals.items():
            if not isinstance(stats, dict) or name not in asmc:
                continue
            other = asmc[name]
            out[label][name] = {
                "rms_ratio": round(stats["rms"] / other["rms"], 3),
                "peak_ratio": round(stats["peak_abs"] / other["peak_abs"], 3),
                "share_above_band_cac_asmc": [stats["share_above_band"], other["share_above_band"]],
                "similar_magnitude": switching.similar_magnitude(stats, other),
            }
    return out


class LargeGainParams(StudyParams):
    """Parameters of ``solanes2018_cac_large_gains``."""

    duration: float | None = Field(
        None, gt=SETTLED + 1.0, description="[s] length of every run; None: 40 (three laps)"
    )


@STUDIES.register("solanes2018_cac_large_gains")
class CacLargeGains(VariantStudy):
    """7.5: the CAC's force error with larger z-row gains and noise, against the ASMC's."""

    name = "solanes2018_cac_large_gains"
    description = "7.5: does the CAC with large gains and sensor noise switch like the ASMC?"
    Params = LargeGainParams
    overlay = False  # twelve runs: the numbers say it

    def variants(self, params: Any) -> list[Variant]:
        """Three z rows times three noise levels, and the ASMC at the three levels."""
        return cac_large_gains_variants(params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """The rows chosen, each run's force error statistics, the CAC against the ASMC."""
        runs = {
            r.variant.label: contact_forces(r.columns) if "t" in r.columns else {} for r in results
        }
        for r in results:
            runs[r.variant.label]["stop"] = r.stop_reason
        return {
            "cac_large_gains": {
                "z_rows": z_rows(),
                "runs": runs,
                "against_asmc": against_asmc(runs),
            }
        }
