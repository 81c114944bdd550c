"""Gierlak (2021) fidelity studies at full length: the numbers of the Fidelity table.

Registered studies, each the bundled ``gierlak2021_*`` scenarios as they are (1 kHz, 70 s or
their own duration) on the Dask layer, scored per claim against what the paper or the law
predicts (:mod:`wbc.papers.gierlak2021.claims`)::

    wbc study run gierlak2021_adaptation [--jobs N] [--set duration=SECONDS]

``gierlak2021_adaptation`` (estimates from Table A1, from zero, from 50 % off: when the errors
settle), ``gierlak2021_disturbance`` (robust term on and off), ``gierlak2021_stiffness`` (wrong
nominal K_e), ``gierlak2021_defects`` (depression, bump, tilted patch), ``gierlak2021_fig10``
(which terms of (17) change most in the depression). The shortened versions are
``tests/test_gierlak2021_fidelity.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from wbc.papers.gierlak2021 import claims as claims
from wbc.papers.gierlak2021 import regressor as gr
from wbc.runs.scenario import load_scenario
from wbc.sim.surface import Surface, SurfaceSpec
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, StudyParams, VariantStudy

K_E, W_DELTA, F_END = 1.0e4, 1.0e4, 10.0  # [N/m], [N/m], [N]
TANGENTIAL_OK, FORCE_OK = 1.0e-3, 0.2  # [m], [N]: the identified arm's tracking off the defect
STUDY_SCENARIOS = {
    "adaptation": [
        "gierlak2021_depression",
        "gierlak2021_adaptation_half",
        "gierlak2021_adaptation_zero",
        "gierlak2021_adaptation_zero_gravity_gains",
        "gierlak2021_adaptation_zero_gamma_ratio",
    ],
    "disturbance": ["gierlak2021_disturbance", "gierlak2021_disturbance_no_robust"],
    "stiffness": ["gierlak2021_stiffness_low", "gierlak2021_stiffness_high"],
    "defects": ["gierlak2021_depression", "gierlak2021_bump", "gierlak2021_tilt"],
    "fig10": ["gierlak2021_depression"],
}


def _window(c: dict, a: float, b: float) -> np.ndarray:
    return (c["t"] >= a) & (c["t"] <= b)


def adaptation(c: dict) -> dict:
    """Settling times of the errors off the defect, and the errors late in the run."""
    t = c["t"]
    off_defect = ((t >= 6.5) & (t <= 28.0)) | ((t >= 50.0) & (t <= 65.0))
    e_tau = np.hypot(c["e_tau_1"], c["e_tau_2"])
    e_f = c["force_n"] - c["force_end"]
    p_tau = gr.parameters_tau()
    p_hat_tau = np.array([c[f"p_hat_tau_{i + 1}"][-1] for i in range(p_tau.size)])
    return {
        "t_tangential_below_1mm_s": claims.settling_time(t, e_tau, TANGENTIAL_OK, off_defect),
        "t_force_below_0.2N_s": claims.settling_time(t, e_f, FORCE_OK, off_defect),
        "tangential_max_20_28_mm": 1e3 * float(np.max(e_tau[_window(c, 20, 28)])),
        "tangential_max_55_65_mm": 1e3 * float(np.max(e_tau[_window(c, 55, 65)])),
        "force_max_20_28_N": float(np.max(np.abs(e_f[_window(c, 20, 28)]))),
        "force_max_55_65_N": float(np.max(np.abs(e_f[_window(c, 55, 65)]))),
        "s_tau_max_after_10_m_s": float(np.max(np.hypot(c["s_tau_1"], c["s_tau_2"])[t >= 10])),
        "s_n_max_after_10_N_s": float(np.max(np.abs(c["s_n"][t >= 10]))),
        "p_tau_error_end": float(np.linalg.norm(p_hat_tau - p_tau)),
    }


def disturbance(c: dict) -> dict:
    """Largest errors and filtered errors after 10 s."""
    w = _window(c, 10.0, c["t"][-1])
    return {
        "tangential_max_mm": 1e3 * float(np.max(np.hypot(c["e_tau_1"], c["e_tau_2"])[w])),
        "force_max_N": float(np.max(np.abs(c["force_n"] - c["force_end"])[w])),
        "s_tau_max_m_s": float(np.max(np.hypot(c["s_tau_1"], c["s_tau_2"])[w])),
        "s_n_max_N_s": float(np.max(np.abs(c["s_n"][w]))),
    }


def stiffness(c: dict, name: str) -> dict:
    """Mean force error on the flat surface against the law's offset."""
    k_nom = 5.0e3 if name.endswith("low") else 2.0e4
    w = _window(c, 15.0, 28.0)
    return {
        "k_nominal_N_m": k_nom,
        "force_error_mean_N": float(np.mean(F_END - c["force_n"][w])),
        "predicted_N": claims.normal_force_error(W_DELTA, K_E, F_END, k_nominal=k_nom),
        "tangential_max_mm": 1e3 * float(np.max(np.hypot(c["e_tau_1"], c["e_tau_2"])[w])),
    }


def defect(c: dict, name: str) -> dict:
    """Force over the defect against the quasi-static series spring at the height under D."""
    spec = load_scenario(name).raw["plant"]["surface"]
    surface = Surface(SurfaceSpec.model_validate(spec))
    h = np.atleast_1d(surface.height_offset(np.column_stack([c["c_tau_1"], c["c_tau_2"]])))
    predicted = F_END - np.array([claims.normal_force_error(W_DELTA, K_E, F_END, h=x) for x in h])
    w = _window(c, 28.0, 50.0)
    flat = _window(c, 35.0, 39.0)
    return {
        "force_flat_mean_N": float(np.mean(c["force_n"][flat])),
        "predicted_flat_N": float(np.mean(predicted[flat])),
        "max_deviation_from_quasi_static_N": float(np.max(np.abs(c["force_n"] - predicted)[w])),
        "force_range_N": [float(np.min(c["force_n"][w])), float(np.max(c["force_n"][w]))],
    }


def fig10(c: dict, flat: dict) -> dict:
    """Largest change of each term of (17) in the depression, largest first."""
    changes = claims.part_changes(c, flat, (28.0, 50.0))
    return {k: round(v, 4) for k, v in sorted(changes.items(), key=lambda kv: -kv[1])}


# -- the registered studies ------------------------------------------------------------------


class GierlakParams(StudyParams):
    """Parameters of a Gierlak study: the length of its runs."""

    duration: float | None = Field(
        None,
        gt=0,
        description="[s] length of every run; None: each scenario's own (the windows scored "
        "reach 65 s)",
    )


class GierlakStudy(VariantStudy):
    """The scenarios of one study (:data:`STUDY_SCENARIOS`) as they are, scored by ``analyse``."""

    study: str = ""
    Params = GierlakParams

    def variants(self, params: Any) -> list[Variant]:
        """One run per scenario of the study."""
        extra = () if params.duration is None else (f"duration={params.duration:g}",)
        return [Variant(n, n, extra) for n in sorted(set(STUDY_SCENARIOS[self.study]))]

    def analyse(self, cols: dict) -> dict:
        """The study's numbers from the runs' columns, by label."""
        raise NotImplementedError

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """``{"stops": ..., study: <the analysis>}``."""
        cols = {r.variant.label: r.columns for r in results}
        stops = {r.variant.label: r.stop_reason for r in results if r.stop_reason}
        return {"stops": stops, self.study: self.analyse(cols)}


@STUDIES.register("gierlak2021_adaptation")
class Adaptation(GierlakStudy):
    """Thm. 1: the adaptation from Table A1, from zero, from 50 % off."""

    name = "gierlak2021_adaptation"
    description = "Thm. 1: adaptation from Table A1, zero, 50 % off: when the errors settle"
    study = "adaptation"

    def analyse(self, cols: dict) -> dict:
        """Settling times and late errors per run, and the ultimate bounds (55)-(58)."""
        out = {n: adaptation(cols[n]) for n in STUDY_SCENARIOS["adaptation"]}
        adapt = load_scenario("gierlak2021_depression").raw["controller"]["updaters"][0]
        out["bounds_55_58"] = claims.ultimate_bounds(
            gr.parameters_tau(), gr.parameters_n(), adapt["k_tau"], adapt["k_n"], 1.0, 0.002
        )
        return out


@STUDIES.register("gierlak2021_disturbance")
class Disturbance(GierlakStudy):
    """The robust term on and off under a disturbance."""

    name = "gierlak2021_disturbance"
    description = "the robust term on and off under a disturbance: largest errors after 10 s"
    study = "disturbance"

    def analyse(self, cols: dict) -> dict:
        """Largest errors and filtered errors after 10 s."""
        return {n: disturbance(cols[n]) for n in STUDY_SCENARIOS["disturbance"]}


@STUDIES.register("gierlak2021_stiffness")
class Stiffness(GierlakStudy):
    """A wrong nominal K_e: the force offset against the law's."""

    name = "gierlak2021_stiffness"
    description = "a wrong nominal K_e: the mean force error against the law's offset"
    study = "stiffness"

    def analyse(self, cols: dict) -> dict:
        """Mean force error on the flat surface against the prediction."""
        return {n: stiffness(cols[n], n) for n in STUDY_SCENARIOS["stiffness"]}


@STUDIES.register("gierlak2021_defects")
class Defects(GierlakStudy):
    """Depression, bump, tilted patch: the force against the quasi-static spring."""

    name = "gierlak2021_defects"
    description = "depression, bump, tilted patch: the force against the quasi-static spring"
    study = "defects"

    def analyse(self, cols: dict) -> dict:
        """The force over each defect against the prediction."""
        return {n: defect(cols[n], n) for n in STUDY_SCENARIOS["defects"]}


@STUDIES.register("gierlak2021_fig10")
class Fig10(GierlakStudy):
    """Fig. 9-10: which terms of (17) change most in the depression."""

    name = "gierlak2021_fig10"
    description = "Fig. 9-10: which terms of (17) change most in the depression"
    study = "fig10"

    def variants(self, params: Any) -> list[Variant]:
        """The depression and, as its reference, the same run on the nominal plane."""
        runs = super().variants(params)
        flat = ("plant.surface.defects=[]", *runs[0].overrides)
        return [*runs, Variant("flat", "gierlak2021_depression", flat)]

    def analyse(self, cols: dict) -> dict:
        """The largest change of each term, largest first."""
        return fig10(cols["gierlak2021_depression"], cols["flat"])
