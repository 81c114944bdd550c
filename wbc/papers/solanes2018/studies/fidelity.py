"""Solanes et al. (2018) Section 7 and 4.6.3 at full length: the numbers of the Fidelity rows.

Registered studies, each a set of runs of the bundled ``solanes2018_*`` scenarios on the Dask
layer, scored per claim against the paper and against the one-axis model of the CAC loop
(:mod:`wbc.papers.solanes2018.cac`)::

    wbc study run solanes2018_cac_tune [--jobs N] [--set PARAM=VALUE ...]

- ``solanes2018_cac_tune`` (7.1): the z row's margin on the plant eq. (5) assumes, on today's
  default plant and on the profile (``solanes2018_profile``); the re-tune along the paper's
  ``C_d / M_d``; closed-loop runs holding a point at the paper's, the edge's, the re-tuned and
  slower gains, with the decay per period measured against the model's spectral radius;
- ``solanes2018_jacobian_error`` (7.4): CAC and ASMC pressed on the target from the start
  (``solanes2018_*_jacobian_pressed``) at 0, 4, 5 and 15 % over ``runs`` sign patterns each and
  the uniform error ``(1 - j_e) J_n``: per run the coupling predictors (the CAC z row's ``G``
  and radius, the ASMC's alpha/beta leak into z) against the outcome (contact and the lateral
  limits kept without a stop), per law and error the successes with their Wilson interval;
- ``solanes2018_lateral`` (7.2): tracking of the ASMC, of the CAC with and without the lateral
  forces fed back, on the obstacles of ``solanes2018_asmc_obstacles`` (before and after they
  come up);
- ``solanes2018_reorient`` (7.3 and Fig. 12): the tool's misalignment with the target while it
  turns, on the slow turns of ``*_target_motion`` and the fast ones of ``*_point_reorient``;
- ``solanes2018_filter`` (4.6.3): the ASMC on the profile with the sensor's cut-off swept
  around the sliding-mode frequency ``1 / (2 T_s) = 25 Hz``;
- ``solanes2018_face`` (7.5, the profile's ``local_stiffness``): the ASMC on the profile (7.4's
  runs, no error, no obstacle) with the face on a Winkler surface and on sheets of several local
  stiffnesses: the face's rotational stiffness and the peaks of the constraint functions,
  against the paper's "around 10 N, 400 N mm and 400 N mm".

The shortened versions are ``tests/test_solanes2018_fidelity.py``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from pydantic import Field

from wbc.core.errors import WbcError
from wbc.model.robot import load_robot
from wbc.model.tool_shape import ToolGeometry, ToolShapeSpec
from wbc.papers.solanes2018 import cac as cac
from wbc.papers.solanes2018 import claims as claims
from wbc.papers.solanes2018 import eq17
from wbc.papers.solanes2018.gains import constraint_peaks
from wbc.runs.assembly import jacobian_error_matrix
from wbc.runs.scenario import ModelErrorSpec, load_scenario
from wbc.sim.surface import Surface, SurfaceSpec
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, StudyParams, VariantStudy
from wbc.studies.summary import wilson_interval

T_S = 0.02  # [s] control period (6.1 i)
F_MAX = 20.0  # [N] lateral limit (6.1 v)
SETTLED = 3.0  # [s] the tool rests on the target (the circle starts then)
ERRORS = (0.0, 0.04, 0.05, 0.15)  # [-] 7.4
CUTOFFS = (73.0, 50.0, 35.0, 25.0, 18.0, 12.5, 9.0, 6.0, 3.0)  # [Hz] 4.6.3 sweep
LOCAL_STIFFNESSES = (None, 135e3, 270e3, 400e3, 600e3)  # [N/m] face study; None: Winkler
F_Z_REF = -15.0  # [N] 6.1
TASK = "controller.stack.levels[0].tasks[0]"
POINT = "references.path={type: fixed}"
TUNE_SCALES = {"paper": None, "edge": None, "retuned": None, "slower": 1.8}
"""z-row gains of the closed-loop tune runs: the paper's, the stability edge, the re-tune (the
scenario's), 1.8 times the paper's (scales of M_d, C_d found by the model where None)."""


def z_gains(row: cac.CacRow) -> tuple[str, str]:
    """Overrides putting ``row`` into the CAC stack's z row (the other rows: 7.1)."""
    return (
        f"{TASK}.mass=[37, 37, {row.mass:.6g}, 1, 1, 1]",
        f"{TASK}.damping=[187, 187, {row.damping:.6g}, 5, 5, 5]",
    )


def eq5_plant(profile: cac.LoopPlant) -> cac.LoopPlant:
    """The plant eq. (5) assumes: the commanded acceleration achieved, the rest as ``profile``."""
    return replace(profile, servo="ideal", command_delay_steps=0)


def tune_model() -> dict:
    """The model's side of ``cac_tune``: margins, the re-tune, the edge."""
    default = cac.loop_plant(load_scenario("solanes2018_obstacle_midpoint"))
    profile = cac.loop_plant(load_scenario("solanes2018_profile"))
    ideal = eq5_plant(profile)
    paper = cac.PAPER_Z_ROW
    target = cac.spectral_radius(paper, ideal)
    scale = cac.fastest_stable_scale(paper, profile, target)
    edge = cac.fastest_stable_scale(paper, profile, 1.0)
    scenario_row = cac.cac_z_row(load_scenario("solanes2018_cac_profile").stack)
    k_e = profile.target_stiffness

    def margin(row: cac.CacRow, plant: cac.LoopPlant) -> dict:
        rho = cac.spectral_radius(row, plant)
        return {
            "radius": round(rho, 5),
            "settling_2pc_s": round(cac.settling_time(rho, T_S), 2),
            "max_stable_stiffness_ratio": round(cac.max_stable_stiffness(row, plant) / k_e, 4),
        }

    return {
        "paper_gains": {
            "eq5_ideal_servo": margin(paper, ideal),
            "eq5_ideal_servo_no_target_damping": margin(paper, replace(ideal, target_damping=0)),
            "eq5_one_period_delay": margin(paper, replace(ideal, command_delay_steps=20)),
            "default_pd_servo": margin(paper, default),
            "profile": margin(paper, profile),
        },
        "retune_scale": round(scale, 4),
        "retuned_z_row": {
            "mass_kg": round(paper.mass * scale, 2),
            "damping_N_s_m": round(paper.damping * scale, 2),
        },
        "retuned_on_profile": margin(paper.scaled(scale), profile),
        "edge_scale": round(edge, 4),
        "edge_z_row_mass_kg": round(paper.mass * edge, 2),
        "scenario_z_row": {
            "mass_kg": scenario_row.mass,
            "damping_N_s_m": scenario_row.damping,
            **margin(scenario_row, profile),
        },
    }


def decay_per_period(columns: dict, first: tuple[float, float], second: tuple[float, float]):
    """Per-period decay of the force oscillation: the RMS of ``F_n - F_ref`` over two windows."""

    def rms(a, b):
        sel = claims.window(columns, a, b)
        return float(np.sqrt(np.mean((columns["force_n"][sel] - columns["force_n_ref"][sel]) ** 2)))

    r1, r2 = rms(*first), rms(*second)
    periods = ((second[0] + second[1]) - (first[0] + first[1])) / 2.0 / T_S
    return (r2 / r1) ** (1.0 / periods) if r1 > 0 and r2 > 0 else math.nan


def tune_variants(duration: float = 14.0) -> tuple[list[Variant], dict]:
    """The closed-loop runs of ``cac_tune``: the CAC holding the home point on the profile."""
    profile = cac.loop_plant(load_scenario("solanes2018_profile"))
    paper = cac.PAPER_Z_ROW
    scales = dict(TUNE_SCALES)
    scales["paper"] = 1.0
    scales["edge"] = cac.fastest_stable_scale(paper, profile, 1.0)
    scales["retuned"] = None
    rows = {k: paper.scaled(s) for k, s in scales.items() if s is not None}
    rows["retuned"] = cac.cac_z_row(load_scenario("solanes2018_cac_profile").stack)
    variants = [
        Variant(
            f"tune_{k}", "solanes2018_cac_profile", (POINT, f"duration={duration}", *z_gains(r))
        )
        for k, r in rows.items()
    ]
    radii = {f"tune_{k}": cac.spectral_radius(r, profile) for k, r in rows.items()}
    return variants, radii


def tune_result(result, radius: float) -> dict:
    """Contact, the measured decay per period, the model's radius."""
    c = result.columns
    score = claims.keeps_contact_and_limits(c, result.stop_reason, SETTLED, F_MAX)
    t_end = float(c["t"][-1])
    measured = decay_per_period(c, (4.0, 7.0), (t_end - 4.0, t_end - 1.0))
    return {
        **score,
        "decay_per_period_measured": round(measured, 5),
        "radius_model": round(radius, 5),
    }


JACOBIAN_SCENARIOS = {
    "cac": "solanes2018_cac_jacobian_pressed",
    "asmc": "solanes2018_asmc_jacobian_pressed",
}
"""7.4's runs per law: pressed on the target from the start, the CAC's z row at the margin."""
PRESSED_FROM = 0.0  # [s] the 7.4 runs start in contact: every tick counts
GROWTH_FIRST = (4.0, 7.0)  # [s] first window of the CAC's measured growth (the circle at speed)
EQ17_METRICS = ("eq17_leak_max_z", "eq17_leak_median_z", "eq17_exceeded_fraction_z")
"""The eq. (17) monitor's metrics of the z row (``wbc.papers.solanes2018.eq17``)."""
ALPHA_BETA_GAINS = f"{TASK}.gains"  # [W_eq,z, W_eq,alpha, W_eq,beta] of the ASMC


@dataclass(frozen=True)
class JacobianCase:
    """One 7.4 run: a law, an error and its pattern.

    Attributes:
        law: ``cac`` or ``asmc``.
        error: j_e [-].
        pattern: the sign seed, ``"uniform"`` for ``(1 - j_e) J_n``, None without error.
    """

    law: str
    error: float
    pattern: int | str | None

    @property
    def group(self) -> str:
        """The error and its model: ``0%``, ``5%`` (sign patterns) or ``5% uniform``."""
        pct = f"{round(self.error * 100)}%"
        return f"{pct} uniform" if self.pattern == "uniform" else pct

    @property
    def label(self) -> str:
        """The run's label: ``cac_je5_s7``, ``cac_je5_uniform``, ``asmc_je0``."""
        base = f"{self.law}_je{round(self.error * 100)}"
        if self.pattern is None:
            return base
        return f"{base}_{self.pattern}" if self.pattern == "uniform" else f"{base}_s{self.pattern}"

    def overrides(self) -> tuple[str, ...]:
        """The scenario overrides of this error and pattern."""
        if self.pattern is None:
            return ("plant.model_error.jacobian_error=0.0",)
        out = (f"plant.model_error.jacobian_error={self.error}",)
        if self.pattern == "uniform":
            return (*out, "plant.model_error.jacobian_error_pattern=uniform")
        return (*out, f"plant.model_error.jacobian_sign_seed={self.pattern}")

    def error_matrix(self, nv: int) -> np.ndarray:
        """The elementwise relative error of the controller's ``J_n`` (6, nv), as the run's."""
        if self.pattern is None:
            return np.zeros((6, nv))
        spec = ModelErrorSpec(
            jacobian_error=self.error,
            jacobian_sign_seed=0 if self.pattern == "uniform" else int(self.pattern),
            jacobian_error_pattern="uniform" if self.pattern == "uniform" else "signs",
        )
        matrix = jacobian_error_matrix(spec, nv)
        return np.zeros((6, nv)) if matrix is None else matrix


def jacobian_cases(runs: int, errors=ERRORS, uniform: bool = True) -> list[JacobianCase]:
    """Both laws at each error: the sign patterns ``0 .. runs-1`` and the uniform error."""
    out = []
    for law in JACOBIAN_SCENARIOS:
        for je in errors:
            if je <= 0:
                out.append(JacobianCase(law, 0.0, None))
                continue
            out += [JacobianCase(law, je, seed) for seed in range(runs)]
            if uniform:
                out.append(JacobianCase(law, je, "uniform"))
    return out


def alpha_beta_override(weight: float | None) -> tuple[str, ...]:
    """The ASMC's ``W_eq,alpha = W_eq,beta = weight`` (its z weight kept); () for None."""
    if weight is None:
        return ()
    task = load_scenario(JACOBIAN_SCENARIOS["asmc"]).stack.levels[0].tasks[0]
    return (f"{ALPHA_BETA_GAINS}=[{float(task['gains'][0]):g}, {weight:g}, {weight:g}]",)


def jacobian_variants(
    cases: Sequence[JacobianCase],
    duration: float | None = None,
    asmc_relaxation: int = 1,
    asmc_alpha_beta_weight: float | None = None,
) -> list[Variant]:
    """One run per case on the law's pressed scenario.

    ``asmc_relaxation`` > 1 sets the ``relaxation`` of the ASMC's eq. (21) updater;
    ``asmc_alpha_beta_weight`` replaces the scenario's ``W_eq,alpha``, ``W_eq,beta``.
    """
    extra = () if duration is None else (f"duration={duration}",)
    relax = f"controller.updaters[0].relaxation={asmc_relaxation}"
    asmc = (
        *(() if asmc_relaxation == 1 else (relax,)),
        *alpha_beta_override(asmc_alpha_beta_weight),
    )
    return [
        Variant(
            case.label,
            JACOBIAN_SCENARIOS[case.law],
            (*case.overrides(), *extra, *(asmc if case.law == "asmc" else ())),
        )
        for case in cases
    ]


def switching_gains(overrides: Sequence[str] = ()) -> np.ndarray:
    """The ASMC's initial ``u_z+, u_alpha+, u_beta+`` = ``W_eq u+`` [m/s^2, rad/s^2]."""
    task = load_scenario(JACOBIAN_SCENARIOS["asmc"], list(overrides)).stack.levels[0].tasks[0]
    return np.asarray(task["gains"], dtype=float) * float(task["switching_gain"])


def jacobian_predictors(
    cases: Sequence[JacobianCase], asmc_alpha_beta_weight: float | None = None
) -> tuple[dict, dict[str, dict]]:
    """The models' side of 7.4: the CAC z row's margin and, per case, the coupling predictors.

    Per case, at the home pose: ``G = [J J_e^+]_zz`` (:func:`cac.jacobian_stiffness_factor`)
    and, for the CAC, the z row's spectral radius with the target ``G`` times stiffer and its
    verdict; for the ASMC, the leak of the alpha/beta rows' switching into z through the
    level-1 map ``G = A A_e^+`` (rows z, alpha, beta; :mod:`wbc.papers.solanes2018.eq17`),
    against the z row's own: ``needed_z / u_z+``, above 1 where eq. (17)'s
    gain condition fails at the initial gains.
    """
    scenario = load_scenario(JACOBIAN_SCENARIOS["cac"])
    robot = load_robot(scenario.spec.robot)
    J = robot.snapshot(robot.q_home, np.zeros(robot.nv), 0.0).jacobian_tool_local
    plant = cac.loop_plant(scenario)
    row = cac.cac_z_row(scenario.stack)
    ratio = cac.max_stable_stiffness(row, plant) / plant.target_stiffness
    u = switching_gains(alpha_beta_override(asmc_alpha_beta_weight))
    asmc = load_scenario(JACOBIAN_SCENARIOS["asmc"])
    equality_rows = [r for r in eq17.level_rows(asmc.stack) or [] if r.kind == "eq"]
    model = {
        "cac_z_row": {"mass_kg": row.mass, "damping_N_s_m": row.damping},
        "max_stable_stiffness_ratio": round(ratio, 4),
        "uniform_G_at_4_and_5pc": [round(1 / 0.96, 4), round(1 / 0.95, 4)],
        "radius_without_error": round(cac.spectral_radius(row, plant), 5),
        "asmc_initial_switching_gains": [round(float(x), 4) for x in u],
    }
    out: dict[str, dict] = {}
    for case in cases:
        error = case.error_matrix(robot.nv)
        G = cac.jacobian_stiffness_factor(J, error)
        if case.law == "cac":
            rho = cac.spectral_radius(row, replace(plant, jacobian_gain=1.0 / G - 1.0))
            out[case.label] = {
                "G": round(G, 4),
                "radius": round(rho, 5),
                "e_folding_s": round(T_S / abs(math.log(rho)), 1) if rho != 1.0 else math.inf,
                "predicted_ok": bool(ratio > G),
            }
        else:
            a_true, a_est = eq17.level_matrices(J, error, equality_rows)
            leak = eq17.needed_gains(eq17.coupling_matrix(a_true, a_est), u)[0] / u[0]
            out[case.label] = {
                "G": round(G, 4),
                "leak_ratio": round(float(leak), 3),
                "predicted_ok": bool(leak < 1.0),
            }
    return model, out


def jacobian_outcome(result) -> dict:
    """Kept contact and ``|F_x|, |F_y| <= F_max`` over the whole run without a stop.

    For the CAC also the measured growth per period of ``F_n - F_ref`` (:func:`decay_per_period`
    from 4-7 s to the run's last 3 s but one), beside the model's radius; the circle's own
    forcing keeps it near 1 where the model's mode decays.
    """
    c = result.columns
    score = claims.keeps_contact_and_limits(c, result.stop_reason, PRESSED_FROM, F_MAX)
    out = {
        "ok": score["ok"],
        "stop": result.stop_reason,
        "contact_loss_s": round(score["contact_loss_s"], 2),
        "lateral_max_N": round(score["lateral_max_N"], 2),
        "force_band_N": round(score["force_band_N"], 2),
        "force_peak_N": round(float(np.max(c["force_n"])), 2),
    }
    if "u_z_plus" in c:  # the ASMC: eq. (21)'s gain at the end (the band grows with it)
        out["u_z_plus_end"] = round(float(c["u_z_plus"][-1]), 4)
        for key in EQ17_METRICS:  # the eq. (17) monitor's, where its metric source ran
            if result.metrics.get(key) is not None:
                out[key] = round(float(result.metrics[key]), 4)
    elif float(c["t"][-1]) >= GROWTH_FIRST[1] + 5.0:  # the CAC: against the model's radius
        t_end = float(c["t"][-1])
        growth = decay_per_period(c, GROWTH_FIRST, (t_end - 4.0, t_end - 1.0))
        out["growth_per_period"] = round(growth, 5)
    return out


def jacobian_counts(cases: Sequence[JacobianCase], runs: dict[str, dict]) -> dict:
    """Per law and group: successes, their Wilson 95 % interval, the predictor's agreement."""
    out: dict = {}
    for case in cases:
        entry = out.setdefault(case.law, {}).setdefault(
            case.group, {"runs": 0, "ok": 0, "failed": [], "predictor_agrees": 0}
        )
        r = runs[case.label]
        entry["runs"] += 1
        entry["ok"] += int(r["ok"])
        entry["predictor_agrees"] += int(r["ok"] == r["predicted_ok"])
        if not r["ok"]:
            entry["failed"].append(case.label.rsplit("_", 1)[1])
    for groups in out.values():
        for entry in groups.values():
            lo, hi = wilson_interval(entry["ok"], entry["runs"])
            entry["wilson_95"] = [round(lo, 3), round(hi, 3)]
    return out


def lateral_variants(duration: float | None = None) -> list[Variant]:
    """ASMC, CAC (lateral forces fed back, 7.2) and CAC without them, on the 7.2 obstacles.

    On the bundled pair's plant (the default ``pd`` servo) and on the profile's servo with the
    CAC's re-tuned z row (``lat_profile_*``).
    """
    extra = () if duration is None else (f"duration={duration}",)
    servo = load_scenario("solanes2018_profile").raw["plant"]["servo"]
    profile = (f"plant.servo={json.dumps(servo)}",)
    retuned = z_gains(cac.cac_z_row(load_scenario("solanes2018_cac_profile").stack))
    no_lateral = f"{TASK}.use_lateral_forces=false"
    out = []
    for prefix, plant, gains in (("lat", (), ()), ("lat_profile", profile, retuned)):
        out += [
            Variant(f"{prefix}_asmc", "solanes2018_asmc_obstacles", (*extra, *plant)),
            Variant(f"{prefix}_cac", "solanes2018_cac_obstacles", (*extra, *plant, *gains)),
            Variant(
                f"{prefix}_cac_no_lateral",
                "solanes2018_cac_obstacles",
                (*extra, *plant, *gains, no_lateral),
            ),
        ]
    return out


def lateral_result(result) -> dict:
    """Tracking before the first obstacle comes up (12 s) and after, lateral forces."""
    c = result.columns
    t_end = float(c["t"][-1])
    out = {
        "stop": result.stop_reason,
        "tracking_rms_4_12_mm": round(1e3 * claims.tracking_rms(c, 4.0, 12.0), 3),
        "lateral_max_N": round(
            float(np.max(np.maximum(np.abs(c["true_fx"]), np.abs(c["true_fy"])))), 2
        ),
    }
    if t_end > 12.0:
        out["tracking_rms_12_end_mm"] = round(1e3 * claims.tracking_rms(c, 12.0), 3)
    return out


REORIENT = {
    "slow": (
        "solanes2018_asmc_target_motion",
        "solanes2018_cac_target_motion",
        ((12.0, 16.0, 24.0), (24.0, 28.0, 36.0)),
    ),
    "fast": (
        "solanes2018_asmc_point_reorient",
        "solanes2018_cac_point_reorient",
        ((4.0, 4.5, 7.0), (7.0, 7.5, 10.0), (10.0, 10.5, 13.0), (13.0, 13.5, 16.0)),
    ),
}
"""Per experiment: the ASMC and CAC scenarios and the target's turns (start, end, next) [s]."""
REALIGNED = math.radians(1.0)  # [rad] the face counts as parallel to the target below it


def reorient_variants(duration: float | None = None) -> list[Variant]:
    """Both laws on the slow (7.3) and fast (Fig. 12) turns of the target."""
    extra = () if duration is None else (f"duration={duration}",)
    out = []
    for kind, (asmc, cac_name, _) in REORIENT.items():
        out += [Variant(f"{kind}_asmc", asmc, extra), Variant(f"{kind}_cac", cac_name, extra)]
    return out


def reorient_result(result, kind: str) -> dict:
    """Misalignment during and after each turn, the time to realign, contact."""
    c = result.columns
    scenario = result.variant.scenario
    surface = Surface(SurfaceSpec.model_validate(load_scenario(scenario).raw["plant"]["surface"]))
    angle = claims.misalignment(c, surface)
    t = c["t"]
    out: dict[str, Any] = {
        "contact": claims.keeps_contact_and_limits(c, result.stop_reason, SETTLED, F_MAX)
    }
    turns = []
    for start, end, nxt in REORIENT[kind][2]:
        if t[-1] + 1.5 * T_S < nxt:  # the run ends before the target's next move
            break
        sel = claims.window(c, start, nxt)
        turns.append(
            {
                "turn_s": [start, end],
                "misalignment_max_deg": round(math.degrees(float(angle[sel].max())), 2),
                "misalignment_mean_deg": round(math.degrees(float(angle[sel].mean())), 2),
                "realign_below_1deg_s": claims.realign_time(t, angle, end, REALIGNED, nxt),
            }
        )
    out["turns"] = turns
    return out


def asmc_without_error(label: str, override: str, duration: float | None) -> Variant:
    """7.4's ASMC run on the profile (no obstacle) without Jacobian error, one override more."""
    extra = () if duration is None else (f"duration={duration}",)
    return Variant(
        label,
        "solanes2018_asmc_jacobian_error",
        ("plant.model_error.jacobian_error=0.0", override, *extra),
    )


def filter_variants(duration: float | None = None, cutoffs=CUTOFFS) -> list[Variant]:
    """The ASMC on the profile (no error, no obstacle) at each sensor cut-off."""
    return [
        asmc_without_error(f"filter_{fc:g}", f"plant.sensor.cutoff_hz={fc}", duration)
        for fc in cutoffs
    ]


def filter_result(result) -> dict:
    """Gain of the filter at 1 / (2 T_s), contact, limits, the force band after settling."""
    fc = float(result.variant.label.split("_")[1])
    score = claims.keeps_contact_and_limits(result.columns, result.stop_reason, SETTLED, F_MAX)
    return {
        "gain_at_25Hz": round(claims.filter_gain(fc, 1.0 / (2.0 * T_S)), 3),
        "ok": score["ok"],
        "stop": result.stop_reason,
        "contact_loss_s": score["contact_loss_s"],
        "force_band_N": round(score["force_band_N"], 2) if score["completed"] else None,
    }


def face_variants(duration: float | None = None, stiffnesses=LOCAL_STIFFNESSES) -> list[Variant]:
    """The ASMC on the profile (7.4's runs, no error) on a Winkler surface and on sheets."""
    return [
        asmc_without_error(
            f"face_{'winkler' if k is None else f'{k / 1e3:g}k'}",
            f"plant.surface.local_stiffness={'null' if k is None else k}",
            duration,
        )
        for k in stiffnesses
    ]


def face_result(result) -> dict:
    """The face's stiffness against tilts and the peaks of the constraint functions from 3 s."""
    scenario = result.variant.scenario
    surface = load_scenario(scenario, list(result.variant.overrides)).spec.plant.surface
    if surface is None:
        raise WbcError(f"face study: scenario {scenario!r} declares no surface")
    k_face = surface.local_stiffness or surface.stiffness
    tool = ToolGeometry(ToolShapeSpec.model_validate(load_robot("panda").spec.tool.shape))
    k_alpha, k_beta = claims.face_rotational_stiffness(tool, k_face)
    score = claims.keeps_contact_and_limits(result.columns, result.stop_reason, SETTLED, F_MAX)
    out = {
        "local_stiffness_N_per_m": surface.local_stiffness,
        "rotational_stiffness_Nm_per_rad": [round(k_alpha, 2), round(k_beta, 2)],
        "ok": score["ok"],
        "stop": result.stop_reason,
        "contact_loss_s": score["contact_loss_s"],
        "lateral_max_N": round(score["lateral_max_N"], 1),
    }
    if score["completed"]:
        peaks = constraint_peaks(result.columns, F_Z_REF, SETTLED)
        out.update({k: round(v, 1) for k, v in peaks.items()})
    return out


# -- the registered studies ------------------------------------------------------------------


def _duration() -> Any:
    return Field(
        None, gt=0, description="[s] length of every run; None: each scenario's own (the paper's)"
    )


def _by_label(results: Sequence[VariantResult]) -> dict[str, VariantResult]:
    return {r.variant.label: r for r in results}


class TuneParams(StudyParams):
    """Parameters of ``solanes2018_cac_tune``."""

    duration: float = Field(
        14.0, gt=8.0, description="[s] length of the closed-loop runs (decay windows 4-7 s, end)"
    )


@STUDIES.register("solanes2018_cac_tune")
class CacTune(VariantStudy):
    """7.1: the CAC's z-row margin, its re-tune on the profile, the closed-loop decay."""

    name = "solanes2018_cac_tune"
    description = "7.1: the CAC's z-row margin and re-tune on the profile, decay in closed loop"
    Params = TuneParams

    def variants(self, params: Any) -> list[Variant]:
        """The CAC holding the home point at the paper's, edge, re-tuned and slower gains."""
        return tune_variants(params.duration)[0]

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """The model's margins and, per run, contact and decay against the model's radius."""
        by = _by_label(results)
        radii = tune_variants(params.duration)[1]
        return {
            "cac_tune": {
                "model": tune_model(),
                "closed_loop": {k: tune_result(by[k], r) for k, r in radii.items()},
            }
        }


class JacobianParams(StudyParams):
    """Parameters of ``solanes2018_jacobian_error``."""

    runs: int = Field(20, ge=1, description="[-] sign patterns per error (seeds 0 .. runs-1)")
    errors: list[float] = Field(
        list(ERRORS), min_length=1, description="[-] Jacobian errors, fractions (0.05: 5 %)"
    )
    uniform: bool = Field(True, description="[-] also run each error as (1 - j_e) J_n, all entries")
    duration: float | None = _duration()
    asmc_relaxation: int = Field(
        1, ge=1, description="[-] relaxation of the ASMC's eq. (21) updater (1: none)"
    )
    asmc_alpha_beta_weight: float | None = Field(
        None, gt=0, description="[-] W_eq,alpha = W_eq,beta of the ASMC; None: the scenario's"
    )


@STUDIES.register("solanes2018_jacobian_error")
class JacobianError(VariantStudy):
    """7.4: CAC and ASMC under Jacobian errors, pressed from the start, with the predictors."""

    name = "solanes2018_jacobian_error"
    description = "7.4: CAC and ASMC at 0-15 % Jacobian error (sign patterns, uniform), predictors"
    Params = JacobianParams
    overlay = False  # over a hundred runs

    def _cases(self, params: Any) -> list[JacobianCase]:
        return jacobian_cases(params.runs, tuple(params.errors), params.uniform)

    def variants(self, params: Any) -> list[Variant]:
        """Both laws at each error over the patterns and the uniform error."""
        return jacobian_variants(
            self._cases(params),
            params.duration,
            params.asmc_relaxation,
            params.asmc_alpha_beta_weight,
        )

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per run the predictors and the outcome; per law and error the counts."""
        cases = self._cases(params)
        by = _by_label(results)
        model, predicted = jacobian_predictors(cases, params.asmc_alpha_beta_weight)
        runs = {c.label: {**predicted[c.label], **jacobian_outcome(by[c.label])} for c in cases}
        return {
            "jacobian_error": {
                "model": model,
                "counts": jacobian_counts(cases, runs),
                "runs": runs,
            }
        }


class DurationParams(StudyParams):
    """Parameters of a study whose runs are the scenarios as they are."""

    duration: float | None = _duration()


@STUDIES.register("solanes2018_lateral")
class Lateral(VariantStudy):
    """7.2: tracking of the ASMC and of the CAC with and without the lateral forces fed back."""

    name = "solanes2018_lateral"
    description = "7.2: tracking of ASMC and CAC (lateral forces fed back or not) on obstacles"
    Params = DurationParams

    def variants(self, params: Any) -> list[Variant]:
        """On the default plant and on the profile."""
        return lateral_variants(params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Tracking before and after the obstacles come up, lateral forces."""
        return {"lateral": {k: lateral_result(r) for k, r in _by_label(results).items()}}


@STUDIES.register("solanes2018_reorient")
class Reorient(VariantStudy):
    """7.3 and Fig. 12: the face's misalignment while the target turns, slow and fast."""

    name = "solanes2018_reorient"
    description = "7.3, Fig. 12: the face's misalignment while the target turns, slow and fast"
    Params = DurationParams

    def variants(self, params: Any) -> list[Variant]:
        """Both laws on the slow and the fast turns."""
        return reorient_variants(params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Misalignment per turn, time to realign, contact."""
        by = _by_label(results)
        return {"reorient": {k: reorient_result(r, k.split("_")[0]) for k, r in by.items()}}


class FilterParams(StudyParams):
    """Parameters of ``solanes2018_filter``."""

    cutoffs_hz: list[float] = Field(
        list(CUTOFFS), min_length=1, description="[Hz] the sensor's cut-off frequencies"
    )
    duration: float | None = _duration()


@STUDIES.register("solanes2018_filter")
class Filter(VariantStudy):
    """4.6.3: the ASMC on the profile with the sensor's cut-off swept around 25 Hz."""

    name = "solanes2018_filter"
    description = "4.6.3: the ASMC on the profile with the sensor's cut-off swept around 25 Hz"
    Params = FilterParams

    def variants(self, params: Any) -> list[Variant]:
        """One run per cut-off."""
        return filter_variants(params.duration, tuple(params.cutoffs_hz))

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per cut-off: its gain at 25 Hz, contact, limits, the force band."""
        return {"filter": {k: filter_result(r) for k, r in _by_label(results).items()}}


class FaceParams(StudyParams):
    """Parameters of ``solanes2018_face``."""

    local_stiffnesses: list[float | None] = Field(
        list(LOCAL_STIFFNESSES),
        min_length=1,
        description="[N/m] the sheet's local stiffnesses; null: a Winkler face",
    )
    duration: float | None = _duration()


@STUDIES.register("solanes2018_face")
class Face(VariantStudy):
    """7.5: the ASMC on a Winkler face and on sheets: rotational stiffness and peaks."""

    name = "solanes2018_face"
    description = "7.5: the ASMC on a Winkler face and on sheets: torque and force peaks"
    Params = FaceParams

    def variants(self, params: Any) -> list[Variant]:
        """One run per face."""
        return face_variants(params.duration, tuple(params.local_stiffnesses))

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per face: its rotational stiffness, contact, the constraint functions' peaks."""
        return {"face": {k: face_result(r) for k, r in _by_label(results).items()}}
