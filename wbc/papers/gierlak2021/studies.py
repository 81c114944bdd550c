"""Gierlak (2021) fidelity studies at full length: the numbers of the Fidelity table.

Registered studies, each the bundled ``gierlak2021_*`` scenarios as they are (1 kHz, 70 s or
their own duration) on the Dask layer, scored per claim against what the paper or the law
predicts (:mod:`wbc.papers.gierlak2021.claims`)::

    wbc study run gierlak2021_adaptation [--jobs N] [--set duration=SECONDS]

``gierlak2021_adaptation`` (estimates from Table A1, from zero, from 50 % off, under two
readings of (A30) and from zero at 2 kHz: when the errors settle, what the estimates do, Fig. 13),
``gierlak2021_disturbance`` (robust term on and off), ``gierlak2021_stiffness`` (wrong nominal
K_e), ``gierlak2021_defects`` (depression, bump, tilted patch; Fig. 12b, d in the depression),
``gierlak2021_fig10`` (which terms of (17) change most in the depression), ``gierlak2021_fig14``
(the ``w_delta`` sweep against the series spring, with Fig. 14 drawn), ``gierlak2021_remark1``
(the robust term (34)-(35) as the signum and as its smoothed form). The shortened versions are
``tests/test_gierlak2021_fidelity.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from wbc.papers.gierlak2021 import claims as claims
from wbc.papers.gierlak2021 import regressor as gr
from wbc.papers.gierlak2021.fig14 import write_fig14
from wbc.runs.scenario import load_scenario
from wbc.sim.surface import Surface, SurfaceSpec
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, StudyParams, StudyResult, VariantStudy

K_E, W_DELTA, F_END = 1.0e4, 1.0e4, 10.0  # [N/m], [N/m], [N]
LAMBDA_N, DEPTH = 3.5, 1.0e-3  # [1/s] Table A3, [m] the depression of Fig. 8
TANGENTIAL_OK, FORCE_OK = 1.0e-3, 0.2  # [m], [N]: the identified arm's tracking off the defect
TASK = "controller.stack.levels[0].tasks[0]"
TWO_KHZ = ("plant.dt=0.0005", "controller.rate_hz=2000")
"""Overrides of the 2 kHz run of the adaptation from zero (discretisation or the law?)."""
ADAPTATION_2KHZ = "gierlak2021_adaptation_zero_2khz"
FIG14_W_DELTA = (0.0, 2.5e3, 5.0e3, 1.0e4, 2.0e4, 4.0e4)
"""[N/m] the co-operation gains of the Fig. 14 study (the law: 10 / 8 / 6.67 / 5 / 3.33 / 2 N)."""
FIG14_DURATION = 45.0  # [s] past the depression's flat bottom
BOTTOM = (35.0, 39.0)  # [s] on the depression's flat bottom, settled
BEFORE = (20.0, 28.0)  # [s] reference height of D before the depression
CROSSING = (28.0, 50.0)  # [s] the depression and its flanks
SIGN = (f"{TASK}.robust_width_tangential=0", f"{TASK}.robust_width_normal=0")
"""Overrides giving the robust term (34)-(35) as the signum (Remark 1's unsmoothed form)."""
REMARK1_SETTLED = (7.0, 12.0)  # [s] of the disturbance runs, after the force ramp
STUDY_SCENARIOS = {
    "adaptation": [
        "gierlak2021_depression",
        "gierlak2021_adaptation_half",
        "gierlak2021_adaptation_zero",
        "gierlak2021_adaptation_zero_gravity_gains",
        "gierlak2021_adaptation_zero_gamma_ratio",
        "gierlak2021_adaptation_half_gamma_ratio",
    ],
    "disturbance": ["gierlak2021_disturbance", "gierlak2021_disturbance_no_robust"],
    "stiffness": ["gierlak2021_stiffness_low", "gierlak2021_stiffness_high"],
    "defects": ["gierlak2021_depression", "gierlak2021_bump", "gierlak2021_tilt"],
    "fig10": ["gierlak2021_depression"],
    "fig14": ["gierlak2021_depression"],
    "remark1": ["gierlak2021_disturbance", "gierlak2021_depression"],
}


def _window(c: dict, a: float, b: float) -> np.ndarray:
    return (c["t"] >= a) & (c["t"] <= b)


def _estimate_errors(c: dict, group: str, truth: np.ndarray) -> np.ndarray:
    """``||p_hat(t) - p||`` of ``p_hat_<group>_*`` at every sample (units of (A28)-(A29))."""
    hat = np.array([c[f"p_hat_{group}_{i + 1}"] for i in range(truth.size)])
    return np.linalg.norm(hat - truth[:, None], axis=0)


def estimates(c: dict) -> dict:
    """Fig. 13: the estimates' errors over the run and how fast they move, per window.

    ``p_tau_error_at_s`` / ``p_n_error_at_s``: ``||p_hat - p||`` at 0, 10, 20, 30, 50 s and the
    run's end; ``p_tau_rate_mean`` / ``p_n_rate_mean``: mean ``||p_hat'||`` over 0-10 s (the
    start, the force ramp), 30-45 s (the depression) and 60-70 s (the end; None if the run
    stopped before); ``p2_hat_end``, ``p13_hat_end``, ``p13_hat_max``: the gravity and Coulomb
    estimates of (A28) at the end and the largest ``|p13_hat|`` [kg m, N m]; ``t_end_s``.
    """
    t = c["t"]
    out: dict = {}
    for group, truth in (("tau", gr.parameters_tau()), ("n", gr.parameters_n())):
        err = _estimate_errors(c, group, truth)
        at = {
            f"{x:g}": float(err[min(np.searchsorted(t, x), t.size - 1)])
            for x in (0, 10, 20, 30, 50)
        }
        at["end"] = float(err[-1])
        out[f"p_{group}_error_at_s"] = at
        rate = c[f"p_hat_{group}_rate_norm"]
        out[f"p_{group}_rate_mean"] = {
            f"{a:g}-{b:g}": float(np.mean(rate[_window(c, a, b)])) if t[-1] > b - 0.01 else None
            for a, b in ((0, 10), (30, 45), (60, 70))
        }
    for name in ("p2", "p13"):
        out[f"{name}_hat_end"] = float(c[f"p_hat_tau_{gr.TAU_PARAMETER_NAMES.index(name) + 1}"][-1])
    p13 = c[f"p_hat_tau_{gr.TAU_PARAMETER_NAMES.index('p13') + 1}"]
    out["p13_hat_max"] = float(np.max(np.abs(p13)))
    out["t_end_s"] = float(t[-1])
    return out


def adaptation(c: dict) -> dict:
    """Settling times of the errors off the defect, the errors per window, the estimates."""
    t = c["t"]
    off_defect = ((t >= 6.5) & (t <= 28.0)) | ((t >= 50.0) & (t <= 65.0))
    e_tau = np.hypot(c["e_tau_1"], c["e_tau_2"])
    e_f = c["force_n"] - c["force_end"]
    p_tau = gr.parameters_tau()
    p_hat_tau = np.array([c[f"p_hat_tau_{i + 1}"][-1] for i in range(p_tau.size)])
    return {
        "t_tangential_below_1mm_s": claims.settling_time(t, e_tau, TANGENTIAL_OK, off_defect),
        "t_force_below_0.2N_s": claims.settling_time(t, e_f, FORCE_OK, off_defect),
        "tangential_max_10_20_mm": 1e3 * float(np.max(e_tau[_window(c, 10, 20)])),
        "tangential_max_20_24_mm": 1e3 * float(np.max(e_tau[_window(c, 20, 24)])),
        "tangential_max_20_28_mm": 1e3 * float(np.max(e_tau[_window(c, 20, 28)])),
        "tangential_max_28_30_mm": 1e3 * float(np.max(e_tau[_window(c, 28, 30)])),
        "tangential_max_55_65_mm": 1e3 * float(np.max(e_tau[_window(c, 55, 65)])),
        "force_max_10_20_N": float(np.max(np.abs(e_f[_window(c, 10, 20)]))),
        "force_max_20_28_N": float(np.max(np.abs(e_f[_window(c, 20, 28)]))),
        "force_max_55_65_N": float(np.max(np.abs(e_f[_window(c, 55, 65)]))),
        "s_tau_max_after_10_m_s": float(np.max(np.hypot(c["s_tau_1"], c["s_tau_2"])[t >= 10])),
        "s_n_max_after_10_N_s": float(np.max(np.abs(c["s_n"][t >= 10]))),
        "p_tau_error_end": float(np.linalg.norm(p_hat_tau - p_tau)),
        "estimates": estimates(c),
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


def fig12(c: dict) -> dict:
    r"""Fig. 12b, d and 11d in the depression: ``F~_en`` and ``delta`` grow together, ``s_n`` small.

    (10) is ``s_n = g' + Lambda_n g`` with ``g = F~_en - w_delta delta``: while ``|s_n|`` stays
    small, ``|g| <= |g(t0)| + max |s_n| / Lambda_n`` stays small too, so the force error follows
    ``w_delta delta``. Over the crossing (28-50 s): the largest ``|F~_en|`` [N] (the controller's
    measured force), ``|delta|`` [mm], ``|g|`` [N], ``|s_n|`` [N/s] and the bound on ``|g|``;
    on the flat bottom the mean ``F~_en`` and ``w_delta delta``.
    """
    w, bottom = _window(c, *CROSSING), _window(c, *BOTTOM)
    f_err = c["force_end"] - c["force_en"]
    g = f_err - W_DELTA * c["delta"]
    s_n = float(np.max(np.abs(c["s_n"][w])))
    return {
        "force_error_max_N": float(np.max(np.abs(f_err[w]))),
        "delta_max_mm": 1e3 * float(np.max(np.abs(c["delta"][w]))),
        "g_max_N": float(np.max(np.abs(g[w]))),
        "s_n_max_N_s": s_n,
        "g_bound_N": float(abs(g[w][0])) + s_n / LAMBDA_N,
        "force_error_bottom_N": float(np.mean(f_err[bottom])),
        "w_delta_delta_bottom_N": float(np.mean(W_DELTA * c["delta"][bottom])),
    }


def fig14(c: dict, w_delta: float) -> dict:
    """Fig. 14: force and extra descent of D on the flat bottom against the series spring."""
    bottom, before = _window(c, *BOTTOM), _window(c, *BEFORE)
    force = float(np.mean(c["force_n"][bottom]))
    descent = float(np.mean(c["z_d"][before]) - np.mean(c["z_d"][bottom]))
    law = F_END - claims.normal_force_error(w_delta, K_E, F_END, h=-DEPTH)
    return {
        "w_delta_N_m": w_delta,
        "force_bottom_N": force,
        "force_law_N": law,
        "descent_mm": 1e3 * descent,
        "descent_law_mm": 1e3 * K_E * DEPTH / (K_E + w_delta),
        "force_deviation_max_N": float(np.max(np.abs(c["force_n"][bottom] - law))),
    }


def remark1(c: dict, span: tuple[float, float]) -> dict:
    """Chattering of the control and the errors over ``span`` (Remark 1: tanh against sign).

    ``robust_tv_N_s``: total variation per second of the robust term ``-r`` (34)-(35), summed
    over its three rows [N/s]; ``control_tv_N_s``: the same of ``U`` (17) [N/s];
    ``torque_tv_Nm_s``: of the commanded joint torques [N m/s]; ``robust_normal_flips_per_s``:
    sign changes of ``-r_n`` per second; the largest errors and filtered errors.
    """
    w = _window(c, *span)
    seconds = float(span[1] - span[0])

    def tv(signals: Sequence[np.ndarray]) -> float:
        return float(sum(np.sum(np.abs(np.diff(x[w]))) for x in signals)) / seconds

    parts = ("u_pd", "u_comp", "u_force", "u_robust")
    u = [np.sum([c[f"{p}_{i}"] for p in parts], axis=0) for i in (1, 2, 3)]
    r_n = np.sign(c["u_robust_3"][w])
    return {
        "robust_tv_N_s": tv([c[f"u_robust_{i}"] for i in (1, 2, 3)]),
        "control_tv_N_s": tv(u),
        "torque_tv_Nm_s": tv([c[f"cmd{j}"] for j in (1, 2, 3)]),
        "robust_normal_flips_per_s": float(np.count_nonzero(np.diff(r_n) != 0)) / seconds,
        "tangential_max_mm": 1e3 * float(np.max(np.hypot(c["e_tau_1"], c["e_tau_2"])[w])),
        "force_max_N": float(np.max(np.abs(c["force_n"] - c["force_end"])[w])),
        "s_tau_max_m_s": float(np.max(np.hypot(c["s_tau_1"], c["s_tau_2"])[w])),
        "s_n_max_N_s": float(np.max(np.abs(c["s_n"][w]))),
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

    def variants(self, params: Any) -> list[Variant]:
        """The scenarios, and the adaptation from zero again at 2 kHz (:data:`TWO_KHZ`)."""
        runs = super().variants(params)
        zero = next(v for v in runs if v.label == "gierlak2021_adaptation_zero")
        return [*runs, Variant(ADAPTATION_2KHZ, zero.scenario, (*TWO_KHZ, *zero.overrides))]

    def analyse(self, cols: dict) -> dict:
        """Settling times and late errors per run, and the ultimate bounds (55)-(58)."""
        out = {n: adaptation(cols[n]) for n in [*STUDY_SCENARIOS["adaptation"], ADAPTATION_2KHZ]}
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
        """The force over each defect against the prediction; Fig. 12b, d in the depression."""
        out = {n: defect(cols[n], n) for n in STUDY_SCENARIOS["defects"]}
        out["fig12_depression"] = fig12(cols["gierlak2021_depression"])
        return out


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


@STUDIES.register("gierlak2021_fig14")
class Fig14(GierlakStudy):
    """Fig. 14: the ``w_delta`` sweep over the depression against the series spring."""

    name = "gierlak2021_fig14"
    description = "Fig. 14: the w_delta sweep, force and descent on the depression's bottom"
    study = "fig14"

    def variants(self, params: Any) -> list[Variant]:
        """The depression at each :data:`FIG14_W_DELTA`, :data:`FIG14_DURATION` long."""
        duration = FIG14_DURATION if params.duration is None else params.duration
        return [
            Variant(
                f"w_delta={w:g}",
                "gierlak2021_depression",
                (f"{TASK}.w_delta={w:g}", f"duration={duration:g}"),
            )
            for w in FIG14_W_DELTA
        ]

    def analyse(self, cols: dict) -> dict:
        """Force and descent on the flat bottom per ``w_delta``, against the law."""
        return {label: fig14(cols[label], float(label.split("=")[1])) for label in cols}

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """The analysis; the runs' columns are kept for :meth:`run`'s Fig. 14."""
        self._columns = {r.variant.label: r.columns for r in results if "t" in r.columns}
        return super().numbers(params, results)

    def run(
        self, params: StudyParams, out: Path, jobs: int | None = None, progress: bool = True
    ) -> StudyResult:
        """The study, then Fig. 14 of its runs (``fig14.png``, ``fig14.csv``)."""
        result = super().run(params, out, jobs=jobs, progress=progress)
        result.files += write_fig14(self._columns, result.out)
        return result


@STUDIES.register("gierlak2021_remark1")
class Remark1(GierlakStudy):
    """Remark 1: the robust term (34)-(35) as the signum against its smoothed form."""

    name = "gierlak2021_remark1"
    description = "Remark 1: robust term as tanh and as sign: chattering of the control, errors"
    study = "remark1"

    def variants(self, params: Any) -> list[Variant]:
        """The disturbance (its 30 s) and the depression (:data:`FIG14_DURATION`), both ways."""
        runs = []
        for scenario, default in (
            ("gierlak2021_disturbance", None),
            ("gierlak2021_depression", FIG14_DURATION),
        ):
            duration = params.duration if params.duration is not None else default
            extra = () if duration is None else (f"duration={duration:g}",)
            runs += [Variant(f"{scenario}_tanh", scenario, extra)]
            runs += [Variant(f"{scenario}_sign", scenario, (*SIGN, *extra))]
        return runs

    def analyse(self, cols: dict) -> dict:
        """Chattering and errors per run: the disturbance settled, the depression crossing."""
        spans = {"gierlak2021_disturbance": REMARK1_SETTLED, "gierlak2021_depression": CROSSING}
        return {label: remark1(c, spans[label.rsplit("_", 1)[0]]) for label, c in cols.items()}
