r"""6.2, Fig. 2: with the obstacle at the mid-point (case A) the inequality gain converges higher.

The paper: "for case A the obstacle is located at the mid-point of the circular reference
trajectory, whereas for case B the obstacle is placed at 3/4 of the trajectory ... the
switching gain for case A converges to a larger value than that for case B. This is because
case A has to compensate a larger control action of the tracking controller due to a larger
tracking error."

``wbc study run solanes2018_obstacle_position`` runs case A (``solanes2018_initial_gain_*``:
the plate at the mid-point, pushing along x) and case B (``solanes2018_obstacle_three_quarters``:
the plate at the lowest point of the circle, pushing along y) from the three initial gains of
6.3 (0.165, 0.225, 0.069 m/s^2), 150 s each (75 s leave the high starts still falling), with
the bundled 6.x adaptation speed (mu_in = 0.2 1/s), on the 6.x plant as it is and with the
one-sample force delay of ``solanes2018_*_delay`` (:data:`DELAYS`; without the delay
eq. (22) only lowers the gain, with it the gain rises at the obstacle: 6.3's study).

Per run: the gain of the row the plate activates (:math:`u_x^+` in A, :math:`u_y^+` in B) over
its last two laps (the discrete law keeps cycling by a few steps of :math:`T_s \mu_{in}` around
its value), and, while that row is active, the tracking error along it and level 2's command
along it (the paper's reason). The claim holds over the patterns if every case-A run of one
delay ends above every case-B run of it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from wbc.papers.solanes2018 import gains as claims
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, StudyParams, VariantStudy

INITIAL_WEIGHTS = {"0165": 2.75, "0225": 3.75, "0069": 1.15}
"""W_in of the initial gains 0.165, 0.225, 0.069 m/s^2 (u+ = 0.06 m/s^2)."""

CASES = {
    "A": ("x", "solanes2018_initial_gain_{}"),
    "B": ("y", "solanes2018_obstacle_three_quarters"),
}
"""Case -> (the axis the plate pushes along, the scenario)."""

DELAYS = {"": (), "_delay": ("plant.sensor.delay_samples=1",)}
"""Label suffix -> overrides: the 6.x plant, and the same with a one-sample force delay."""

GAINS = "controller.stack.levels[0].tasks[1].gains"
LAST = 20.0  # [s] the last two laps
T_S, MU_IN = 0.02, 0.2  # [s], [1/s]: one violated tick moves the gain by T_s mu_in
LAP_START, PERIOD = 4.0, 10.0  # [s]


def obstacle_position_variants(duration: float) -> list[Variant]:
    """Cases A and B from each initial gain."""
    out = []
    for suffix, delay in DELAYS.items():
        for case, (_, scenario) in CASES.items():
            for key, w in INITIAL_WEIGHTS.items():
                out.append(
                    Variant(
                        f"{case}_{key}{suffix}",
                        scenario.format(key),
                        (f"{GAINS}=[{w}, {w}]", f"duration={duration:g}", *delay),
                    )
                )
    return out


def case_result(columns: dict, axis: str) -> dict:
    """The active row's gain (start, last laps), its lap means, the tracking while active."""
    t = columns["t"]
    gain = np.asarray(columns[f"u_{axis}_plus"], float)
    active = np.asarray(columns[f"active_in_{axis}"]) > 0.5
    error = np.abs(columns[f"tool_{axis}"] - columns[f"ref_{axis}"])
    command = np.abs(columns[f"taskcmd_pose_tracking.{axis}"])
    laps = claims.lap_means(t, gain, LAP_START, PERIOD)
    dt = float(np.median(np.diff(t)))  # [s] the controller's period
    return {
        "axis": axis,
        "gain_start_m_s2": round(float(gain[0]), 4),
        "gain_last_laps_m_s2": round(float(np.mean(gain[t >= t[-1] - LAST])), 4),
        "lap_means_m_s2": [round(float(x), 4) for x in laps],
        "active_s_per_lap": round(float(np.count_nonzero(active)) * dt / max(laps.size, 1), 3),
        "tracking_error_active_mean_mm": round(1e3 * float(np.mean(error[active])), 3)
        if active.any()
        else None,
        "tracking_command_active_mean_m_s2": round(float(np.mean(command[active])), 4)
        if active.any()
        else None,
    }


def compare_cases(all_runs: dict, suffix: str) -> dict:
    """Whether every case-A run of one delay ends above every case-B run of it, the margins."""
    runs = {k: r for k, r in all_runs.items() if r["delay"] == suffix}
    a = [r["gain_last_laps_m_s2"] for k, r in runs.items() if k.startswith("A_")]
    b = [r["gain_last_laps_m_s2"] for k, r in runs.items() if k.startswith("B_")]
    if not a or not b:
        return {}

    def mean(key: str, case: str) -> float | None:
        vals = [r[key] for k, r in runs.items() if k.startswith(case) and r[key] is not None]
        return round(float(np.mean(vals)), 4) if vals else None

    return {
        "A_last_laps_m_s2": [min(a), max(a)],
        "B_last_laps_m_s2": [min(b), max(b)],
        "A_above_B_pairs": f"{sum(x > y for x in a for y in b)}/{len(a) * len(b)}",
        "A_mean_over_B_mean": round(float(np.mean(a) / np.mean(b)), 3),
        "A_mean_minus_B_mean_m_s2": round(float(np.mean(a) - np.mean(b)), 4),
        "tracking_error_active_mean_mm_A_B": [
            mean("tracking_error_active_mean_mm", "A_"),
            mean("tracking_error_active_mean_mm", "B_"),
        ],
        "tracking_command_active_mean_m_s2_A_B": [
            mean("tracking_command_active_mean_m_s2", "A_"),
            mean("tracking_command_active_mean_m_s2", "B_"),
        ],
    }


class ObstacleParams(StudyParams):
    """Parameters of ``solanes2018_obstacle_position``."""

    duration: float = Field(150.0, gt=LAST + LAP_START, description="[s] length of every run")


@STUDIES.register("solanes2018_obstacle_position")
class ObstaclePosition(VariantStudy):
    """6.2, Fig. 2: the inequality gain with the obstacle at the mid-point and at 3/4."""

    name = "solanes2018_obstacle_position"
    description = "6.2, Fig. 2: does case A's (mid-point) inequality gain converge above B's?"
    Params = ObstacleParams
    overlay = False

    def variants(self, params: Any) -> list[Variant]:
        """Both cases from the three initial gains."""
        return obstacle_position_variants(params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """Per run the active row's gain and tracking; the cases compared."""
        runs = {}
        for r in results:
            if "t" not in r.columns:
                continue
            case, suffix = r.variant.label[0], r.variant.label[len("A_0165") :]
            runs[r.variant.label] = {
                "delay": suffix,
                "stop": r.stop_reason,
                **case_result(r.columns, CASES[case][0]),
            }
        names = {"": "no_delay", "_delay": "one_sample_delay"}
        compared = {names[s]: compare_cases(runs, s) for s in DELAYS}
        return {
            "obstacle_position": {
                "runs": runs,
                "compared": compared,
                "adaptation_step_m_s2": T_S * MU_IN,
            }
        }
