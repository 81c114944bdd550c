"""Solanes et al. (2018) sliding-mode gain studies at full length (6.3, 6.4, 6.5, 7.5).

Registered studies, each a set of runs of the bundled scenarios on the Dask layer, scored per
claim against what the paper states (:mod:`wbc.papers.solanes2018.gains`)::

    wbc study run solanes2018_gain_convergence [--jobs N] [--set PARAM=VALUE ...]

- ``solanes2018_gain_convergence`` (6.3): the inequality gain from 0.165, 0.225 and 0.069
  m/s^2 with the paper's mu_in = 0.02, a one-sample force delay and eq. (22) relaxed to 2
  steps on a plate of 1000 N/m (``solanes2018_initial_gain_*_delay``, their comments say why),
  with the step read as eq. (22) is written (``step: gain``, 1500 s: the measured rates need
  about 130 laps; the runs end earlier, when the falling gains let the tool tip at the edge)
  and as the pseudo-code writes it (``step: weight``, 300 s: 17 times slower, its rate is what
  is measured); per run the law's count over its violations against the gain's change, and the
  laps the measured rates need to bring the three within 15 %;
- ``solanes2018_asg_fsg`` (6.4): ASG against FSG from 0.069 m/s^2, with the delay
  (``solanes2018_asg_delay``, ``_fsg_delay``) and without it (``solanes2018_initial_gain_0069``,
  ``solanes2018_fsg``): the 20 N limit, the per-task chattering, the path's spread at the
  obstacle, the tool's pitch there;
- ``solanes2018_dynamic`` (6.5): ``solanes2018_dynamic`` (its obstacles moved to appear at
  44.5 s, as in ``_dynamic_delay``: at 40 s the plate would appear on the tool) and
  ``_dynamic_delay``: limits, recovery of the tracking after each obstacle, which gains move
  most, u_z+ on the lifted (soft) target;
- ``solanes2018_noise`` (7.5): ``solanes2018_noise`` without noise, with 0.1 N / 2 N mm and
  with 0.5 N / 10 N mm: the constraint functions' peaks, the limit, the inequality gain.

The shortened versions are ``tests/test_solanes2018_gains.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from wbc.papers.solanes2018 import gains as claims
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, StudyParams, VariantStudy

F_MAX, F_REF = 20.0, -15.0  # [N] 6.1 v)
LAP_START, PERIOD = 4.0, 10.0  # [s] the circle's ramp ends at 4 s; one lap
PAPER_GAIN = 0.138  # [m/s^2] Fig. 3
TOLERANCE = 0.15  # [-] "converge to one value": within 15 % of their mean (the issue)
INITIAL = {"0165": 0.165, "0225": 0.225, "0069": 0.069}  # [m/s^2]
WEIGHT_STEP = "controller.updaters[1].step=weight"  # the pseudo-code's reading of eq. (22)
RELAXATION = 2  # [steps] eq. (22)'s relaxation in solanes2018_initial_gain_*_delay
STEP = {"gain": 0.02 * 0.02, "weight": 0.02 * 0.02 * 0.06}  # [m/s^2] T_s mu_in (u+) per step
FIT_LAPS = 10  # the last laps whose slope is a run's rate (laps_to_converge)
DYNAMIC_NO_OVERLAP = (  # as solanes2018_dynamic_delay: obstacles not appearing on the tool
    "plant.obstacles[0].appear_at=44.5",
    "plant.obstacles[1].appear_at=44.5",
    "duration=65",
)
NOISE = {
    "none": ("plant.sensor.noise_std_force=0.0", "plant.sensor.noise_std_torque=0.0"),
    "0.1N": (),
    "0.5N": ("plant.sensor.noise_std_force=0.5", "plant.sensor.noise_std_torque=0.01"),
}


def variants(study: str, duration: float | None = None, **lengths: float) -> list[Variant]:
    """The runs of one study.

    Args:
        study: ``gain_convergence``, ``asg_fsg``, ``dynamic`` or ``noise``.
        duration: [s] length of every run (None: the study's own).
        lengths: [s] ``gain`` and ``weight``: the lengths of ``gain_convergence``'s two
            readings (default 1500 and 300).
    """
    extra = () if duration is None else (f"duration={duration:g}",)
    if study == "gain_convergence":
        gain = f"duration={lengths.get('gain', 1500.0):g}"
        weight = (WEIGHT_STEP, f"duration={lengths.get('weight', 300.0):g}")
        out = [
            Variant(f"gain_{k}", f"solanes2018_initial_gain_{k}_delay", (gain, *extra))
            for k in INITIAL
        ]
        out += [
            Variant(f"weight_{k}", f"solanes2018_initial_gain_{k}_delay", (*weight, *extra))
            for k in INITIAL
        ]
        return out
    if study == "asg_fsg":
        return [
            Variant("asg_delay", "solanes2018_asg_delay", extra),
            Variant("fsg_delay", "solanes2018_fsg_delay", extra),
            Variant("asg_no_delay", "solanes2018_initial_gain_0069", extra),
            Variant("fsg_no_delay", "solanes2018_fsg", extra),
        ]
    if study == "dynamic":
        return [
            Variant("dynamic", "solanes2018_dynamic", (*DYNAMIC_NO_OVERLAP, *extra)),
            Variant("dynamic_delay", "solanes2018_dynamic_delay", extra),
        ]
    if study == "noise":
        return [Variant(f"noise_{k}", "solanes2018_noise", (*v, *extra)) for k, v in NOISE.items()]
    raise ValueError(f"unknown study {study!r}")


def gain_convergence(cols: dict) -> dict:
    """6.3: lap means of u_x+, the lap from which the three runs agree, the value vs 0.138.

    Each run's own laps (a run ended by a safety stop has fewer); the spread and the lap of
    convergence over the laps all three runs completed; per run the net steps eq. (22) counts
    over its violations (:func:`claims.eq22_net_steps`, relaxation :data:`RELAXATION`) against
    the gain's change in steps; the laps the measured rates need
    (:func:`claims.laps_to_converge`, rates over the last :data:`FIT_LAPS` laps).
    """
    out: dict = {}
    for reading in ("gain", "weight"):
        runs = {k: cols[f"{reading}_{k}"] for k in INITIAL if f"{reading}_{k}" in cols}
        if not runs:
            continue
        laps = {
            k: claims.lap_means(c["t"], c["u_x_plus"], LAP_START, PERIOD) for k, c in runs.items()
        }
        n = min(v.size for v in laps.values())
        per_lap = np.array([laps[k][:n] for k in runs])
        lap = claims.convergence_lap(per_lap, TOLERANCE) if n else None
        own_last = {k: float(v[-1]) for k, v in laps.items() if v.size}
        step = STEP[reading]
        needed, settled = (
            claims.laps_to_converge(per_lap, TOLERANCE, FIT_LAPS) if n >= 2 else (None, None)
        )
        law = {}
        for k, c in runs.items():
            lengths = claims.violation_lengths(c["phi_in_x"])
            law[k] = {
                "violations": int(lengths.size),
                "mean_violation_ticks": float(np.mean(lengths)) if lengths.size else None,
                "law_net_steps": claims.eq22_net_steps(lengths, RELAXATION),
                "gain_change_steps": round(float(c["u_x_plus"][-1] - c["u_x_plus"][0]) / step, 3),
            }
        out[reading] = {
            "relaxation": RELAXATION,
            "laps": {k: int(v.size) for k, v in laps.items()},
            "initial_m_s2": {k: float(runs[k]["u_x_plus"][0]) for k in runs},
            "last_lap_m_s2": {k: round(v, 4) for k, v in own_last.items()},
            "rate_per_lap_m_s2": {
                k: float((v[-1] - v[0]) / max(v.size - 1, 1)) for k, v in laps.items() if v.size
            },
            "common_laps": n,
            "spread_first_lap": claims.relative_spread(per_lap[:, 0]) if n else None,
            "spread_last_common_lap": claims.relative_spread(per_lap[:, -1]) if n else None,
            "spread_own_last_laps": claims.relative_spread(np.array(list(own_last.values()))),
            "converged_from_lap": lap,
            "converged_value_m_s2": float(np.mean(per_lap[:, -1])) if lap is not None else None,
            "laps_needed_at_measured_rates": needed,
            "settled_value_m_s2": settled,
            "paper_value_m_s2": PAPER_GAIN,
            "law_per_run": law,
            "lap_means_m_s2": {k: [round(float(x), 4) for x in v] for k, v in laps.items()},
        }
    return out


def asg_fsg(cols: dict, metrics: dict) -> dict:
    """6.4: the limit, the smoothness of the inequality, the path's spread, the pitch."""
    out = {}
    for label, c in cols.items():
        m = metrics[label]
        out[label] = {
            **claims.limit_excess(c, F_MAX),
            "laps_over_limit": laps_over(c),
            "u_x_plus_end_m_s2": float(c["u_x_plus"][-1]),
            "chattering_force_limit": m.get("chattering_task_force_limit"),
            "chattering_force_equality": m.get("chattering_task_force_equality"),
            "chattering_pose_tracking": m.get("chattering_task_pose_tracking"),
            "chattering_overall": m.get("chattering"),
            "path_spread_obstacle_mm": m.get("path_spread_obstacle_mm"),
            "path_range_obstacle_mm": m.get("path_range_obstacle_mm"),
            "pitch_at_obstacle_max_rad": claims.largest_pitch_at_obstacle(c),
        }
    return out


def laps_over(c: dict) -> int:
    """Laps in which the true lateral force went above F_max."""
    lateral = np.maximum(np.abs(c["true_fx"]), np.abs(c["true_fy"]))
    lap = np.floor((c["t"] - LAP_START) / PERIOD).astype(int)
    return int(np.unique(lap[lateral > F_MAX]).size)


def dynamic(cols: dict) -> dict:
    """6.5: limits, recovery after each obstacle phase, which gains move most."""
    out = {}
    for label, c in cols.items():
        phases = claims.obstacle_phases(c)
        before = (c["t"] >= 4.0) & (c["t"] < 8.0)  # a steady lap before the target moves
        nominal = float(np.max(claims.tracking_error(c)[before]))
        tolerance = max(2.0 * nominal, 0.002)  # [m]
        rec = claims.recovery_times(c, phases, tolerance, horizon=5.0)
        lifted = (c["t"] >= 22.0) & (c["t"] < 38.0)
        gains = claims.gain_ranges(c, ("u_z_plus", "u_x_plus", "u_y_plus"), t_from=3.0)
        out[label] = {
            **claims.limit_excess(c, F_MAX),
            "sigma_in_max_N": float(max(np.max(c["sigma_in_x"]), np.max(c["sigma_in_y"]))),
            "obstacle_phases_s": [[round(a, 2), round(b, 2)] for a, b in phases],
            "tracking_error_before_mm": 1e3 * nominal,
            "recovery_tolerance_mm": 1e3 * tolerance,
            "recovery_s": rec,
            "gains": gains,
            "largest_relative_range": max(gains, key=lambda g: gains[g]["relative_range"]),
            "u_z_plus_mean_on_table_14_22_s": window_mean(c, "u_z_plus", 14.0, 22.0),
            "u_z_plus_mean_lifted_24_37_s": window_mean(c, "u_z_plus", 24.0, 37.0),
            "u_z_plus_max_lifted_m_s2": float(np.max(c["u_z_plus"][lifted])),
            "normal_force_error_rms_N": float(
                np.sqrt(np.mean((c["force_n"] - c["force_n_ref"])[c["t"] >= 3.0] ** 2))
            ),
        }
    return out


def window_mean(c: dict, column: str, a: float, b: float) -> float:
    """Mean of a column over ``[a, b)`` [s]."""
    w = (c["t"] >= a) & (c["t"] < b)
    return float(np.mean(c[column][w]))


def noise(cols: dict, metrics: dict) -> dict:
    """7.5: peaks of the constraint functions and the limit, per noise level."""
    out = {}
    for label, c in cols.items():
        out[label] = {
            **claims.constraint_peaks(c, F_REF, t_from=3.0),
            **claims.limit_excess(c, F_MAX),
            "u_x_plus_end_m_s2": float(c["u_x_plus"][-1]),
            "u_z_plus_end_m_s2": float(c["u_z_plus"][-1]),
            "chattering_force_equality": metrics[label].get("chattering_task_force_equality"),
            "force_rms_N": metrics[label].get("force_rms"),
        }
    return out


# -- the registered studies ------------------------------------------------------------------


class GainParams(StudyParams):
    """Parameters of a gain study: the length of its runs."""

    duration: float | None = Field(
        None, gt=0, description="[s] length of every run; None: the study's own (the paper's)"
    )


class GainStudy(VariantStudy):
    """A study of :func:`variants`; its numbers are the stops and the analysis of the runs."""

    study: str = ""
    Params: ClassVar[type[StudyParams]] = GainParams

    def variants(self, params: Any) -> list[Variant]:
        """The runs of the study."""
        return variants(self.study, params.duration)

    def analyse(self, cols: dict, metrics: dict) -> dict:
        """The study's numbers from the runs' columns and metrics, by label."""
        raise NotImplementedError

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """``{study: {"stops": ..., <the analysis>}}``."""
        cols = {r.variant.label: r.columns for r in results}
        metrics = {r.variant.label: r.metrics for r in results}
        stops = {r.variant.label: r.stop_reason for r in results if r.stop_reason}
        return {self.study: {"stops": stops, **self.analyse(cols, metrics)}}


class ConvergenceParams(StudyParams):
    """Parameters of ``solanes2018_gain_convergence``."""

    gain_duration: float = Field(
        1500.0, gt=0, description="[s] length of the `step: gain` runs (about 150 laps)"
    )
    weight_duration: float = Field(300.0, gt=0, description="[s] length of the `step: weight` runs")


@STUDIES.register("solanes2018_gain_convergence")
class GainConvergence(GainStudy):
    """6.3: the three initial inequality gains, under both readings of eq. (22)'s step."""

    name = "solanes2018_gain_convergence"
    description = "6.3: the inequality gain from 0.165, 0.225, 0.069 m/s^2: does it converge?"
    study = "gain_convergence"
    Params = ConvergenceParams
    overlay = False  # 1500-s runs: the laps' means say it

    def variants(self, params: Any) -> list[Variant]:
        """Each initial gain under ``step: gain`` and ``step: weight``."""
        return variants(self.study, gain=params.gain_duration, weight=params.weight_duration)

    def analyse(self, cols: dict, metrics: dict) -> dict:
        """Lap means, spread, the lap of convergence."""
        return gain_convergence(cols)


@STUDIES.register("solanes2018_asg_fsg")
class AsgFsg(GainStudy):
    """6.4: ASG against FSG, with and without the one-sample force delay."""

    name = "solanes2018_asg_fsg"
    description = "6.4: ASG against FSG from 0.069 m/s^2, with and without the force delay"
    study = "asg_fsg"

    def analyse(self, cols: dict, metrics: dict) -> dict:
        """The limit, chattering per task, the path's spread, the pitch at the obstacle."""
        return asg_fsg(cols, metrics)


@STUDIES.register("solanes2018_dynamic")
class Dynamic(GainStudy):
    """6.5: the dynamic experiment, with and without the delay."""

    name = "solanes2018_dynamic"
    description = "6.5: the dynamic experiment: limits, recovery after obstacles, gains"
    study = "dynamic"

    def analyse(self, cols: dict, metrics: dict) -> dict:
        """Limits, recovery after each obstacle, which gains move most."""
        return dynamic(cols)


@STUDIES.register("solanes2018_noise")
class Noise(GainStudy):
    """7.5: the constraint functions' peaks at three levels of sensor noise."""

    name = "solanes2018_noise"
    description = "7.5: force and torque peaks, the limit and the gains at three noise levels"
    study = "noise"

    def analyse(self, cols: dict, metrics: dict) -> dict:
        """Peaks, the limit, the gains, per noise level."""
        return noise(cols, metrics)


EQ21_SCENARIO = "solanes2018_asmc_jacobian_error"
"""The ASMC on the plant profile, no obstacles; run here with its Jacobian error at 0."""

EQ21_SERVOS = {
    "velocity_50hz": (),
    "velocity_100hz": ("controller.rate_hz=100",),
    "computed_torque": ("plant.servo={type: computed_torque, bandwidth_hz: 50.0}",),
    "pd": ("plant.servo={type: pd}",),
    "velocity_50hz_weight": ("controller.updaters[0].step=weight",),
}
"""Label -> the overrides of each run: the servos that achieve eq. (5) and the soft ``pd``, with
eq. (21) as the text writes it (``step: gain``), and the first servo with the pseudo-code's
reading (``step: weight``, the one the Section 7 scenarios use: ``solanes2018_profile``)."""


class Eq21Params(StudyParams):
    """Parameters of ``solanes2018_eq21``."""

    duration: float = Field(25.0, gt=0, description="[s] length of every run")
    settle: float = Field(
        3.0, ge=0, description="[s] the runs' first seconds left out (the approach and the press)"
    )


@STUDIES.register("solanes2018_eq21")
class Eq21(VariantStudy):
    r"""3.6.1, eq. (21): the equality gain's drift against the sign runs of its sliding variable.

    Per servo, the mean run length of :math:`\mathrm{sign}(\phi_{eq,z})` after the press, the
    gain :math:`u_z^+` at its start and end, and the change the law predicts from the runs
    (:func:`wbc.papers.solanes2018.gains.eq21_gain_change`): eq. (21) is neutral at a mean run
    of 2 ticks, so the gain grows where the runs are longer.
    """

    name = "solanes2018_eq21"
    description = "3.6.1: eq. (21)'s gain u_z+ against the sign runs of phi_eq_z, per servo"
    Params = Eq21Params

    def variants(self, params: Any) -> list[Variant]:
        """One run per servo at 0 % Jacobian error."""
        base = (
            "plant.model_error.jacobian_error=0",
            "controller.updaters[0].step=gain",
            f"duration={params.duration:g}",
        )
        return [
            Variant(label, EQ21_SCENARIO, (*base, *extra)) for label, extra in EQ21_SERVOS.items()
        ]

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per servo: the mean run, the gain's change measured and by the law, their signs."""
        out: dict[str, Any] = {"neutral_run_ticks": claims.eq21_neutral_run_length()}
        for r in results:
            c = r.columns
            if "phi_eq_z" not in c:
                out[r.variant.label] = {"stop": r.stop_reason or r.status}
                continue
            rate = 100.0 if "rate_hz=100" in " ".join(r.variant.overrides) else 50.0
            step = EQ21_MU / rate  # T_s mu_eq [m/s^2] per pair (the `gain` reading)
            if r.variant.label.endswith("_weight"):
                step *= EQ21_U_PLUS  # the `weight` reading: T_s mu_eq u+ per pair
            kept = c["t"] >= params.settle
            phi, u = c["phi_eq_z"][kept], c["u_z_plus"][kept]
            runs = claims.sign_runs(phi)
            out[r.variant.label] = {
                "mean_run_ticks": round(float(runs.mean()), 3) if runs.size else None,
                "u_z_plus_start": round(float(u[0]), 4),
                "u_z_plus_end": round(float(u[-1]), 4),
                "change_measured": round(float(u[-1] - u[0]), 4),
                "change_by_the_law": round(claims.eq21_gain_change(phi, step), 4),
                "stop": r.stop_reason,
            }
        return out


EQ21_MU = 0.02
"""mu_eq of the scenario's eq. (21) updater [1/s] (``solanes2018_obstacle_midpoint``)."""

EQ21_U_PLUS = 0.06
"""u+ of the scenario's force equality [m/s^2] (6.1: the weights multiply it)."""
