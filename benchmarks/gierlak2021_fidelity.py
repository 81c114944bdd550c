"""Gierlak (2021) fidelity studies at full length: the numbers of the README's Fidelity table.

Runs the bundled ``gierlak2021_*`` scenarios as they are (1 kHz, 70 s or their own duration) in
parallel processes and prints, per claim, what was measured against what the paper or the law
predicts (:mod:`wbc.papers.gierlak2021.claims`)::

    python benchmarks/gierlak2021_fidelity.py [--study NAME ...] [--jobs 2] [--json FILE]

Studies: ``adaptation`` (estimates from Table A1, from zero, from 50 % off: when the errors
settle), ``disturbance`` (robust term on and off), ``stiffness`` (wrong nominal K_e),
``defects`` (depression, bump, tilted patch), ``fig10`` (which terms of (17) change most in the
depression). The shortened versions are ``tests/test_gierlak2021_fidelity.py``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from study_output import emit

from wbc.papers.gierlak2021 import claims as claims
from wbc.papers.gierlak2021 import regressor as gr
from wbc.run.scenario import load_scenario
from wbc.sim.surface import Surface, SurfaceSpec
from wbc.studies.compare import Variant, run_variants

K_E, W_DELTA, F_END = 1.0e4, 1.0e4, 10.0  # [N/m], [N/m], [N]
TANGENTIAL_OK, FORCE_OK = 1.0e-3, 0.2  # [m], [N]: the identified arm's tracking off the defect
STUDIES = {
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
    h = surface.height_offset(np.column_stack([c["c_tau_1"], c["c_tau_2"]]))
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


def main(argv: list[str] | None = None) -> int:
    """Run the chosen studies and print (and optionally write) their numbers as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", action="append", choices=sorted(STUDIES), default=None)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    studies = args.study or sorted(STUDIES)
    names = sorted({n for s in studies for n in STUDIES[s]})
    variants = [Variant(n, n) for n in names]
    if "fig10" in studies:  # the depression's reference: the same run on the nominal plane
        variants.append(Variant("flat", "gierlak2021_depression", ("plant.surface.defects=[]",)))
    results = run_variants(variants, None, jobs=args.jobs, progress=True, artifacts=False)
    cols = {r.variant.label: r.columns for r in results}
    stops = {r.variant.label: r.stop_reason for r in results if r.stop_reason}
    out: dict = {"stops": stops}
    if "adaptation" in studies:
        out["adaptation"] = {n: adaptation(cols[n]) for n in STUDIES["adaptation"]}
        adapt = load_scenario("gierlak2021_depression").raw["controller"]["updaters"][0]
        out["adaptation"]["bounds_55_58"] = claims.ultimate_bounds(
            gr.parameters_tau(), gr.parameters_n(), adapt["k_tau"], adapt["k_n"], 1.0, 0.002
        )
    if "disturbance" in studies:
        out["disturbance"] = {n: disturbance(cols[n]) for n in STUDIES["disturbance"]}
    if "stiffness" in studies:
        out["stiffness"] = {n: stiffness(cols[n], n) for n in STUDIES["stiffness"]}
    if "defects" in studies:
        out["defects"] = {n: defect(cols[n], n) for n in STUDIES["defects"]}
    if "fig10" in studies:
        out["fig10"] = fig10(cols["gierlak2021_depression"], cols["flat"])
    emit(out, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
