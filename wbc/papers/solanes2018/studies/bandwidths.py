r"""4.6.3, second half: the kinematic loops' bandwidths lie well below the switching frequency.

The paper: the bandwidths of the kinematic control of level 1 (given by :math:`K_{eq,i}`,
:math:`K_{in,i}`), level 2 (:math:`K_{T,p}`, :math:`K_{T,v}`) and level 3 (:math:`K_{3,p}`,
:math:`K_{3,v}`) "should be significantly lower than the SM frequency", :math:`(2 T_s)^{-1}`.
:func:`declared_bandwidths` computes them from the gains the bundled stacks declare:

- level 1, :math:`\phi = \sigma + K \dot\sigma` held at zero: :math:`\sigma` decays as
  :math:`e^{-t/K}`, a first-order loop of bandwidth :math:`(2\pi K)^{-1}`;
- levels 2 and 3, :math:`\ddot e + K_v \dot e + K_p e = 0`: the -3 dB frequency of
  :math:`K_p / (s^2 + K_v s + K_p)` (:func:`second_order_bandwidth_hz`), and its slow pole;
  level 2's switching term :math:`u_T^+ \mathrm{sign}(\dot e + K_{T,p} K_{T,v}^{-1} e)` slides
  on a surface of rate :math:`K_{T,p} / K_{T,v}`;
- the CAC's rows (eq. 39-44), the admittance :math:`M_d \ddot x + C_d \dot x + K_d x`: the
  same with :math:`K_p = K_d / M_d`, :math:`K_v = C_d / M_d`.

``wbc study run solanes2018_bandwidths`` adds the closed loop: the ASMC holding a point 20 mm
along x from the tool's start (a step of level 2's reference, no obstacle), on the ``pd`` plant
of the 6.x scenarios and on the profile of Section 7; the tracking error's decay rate, fitted
where it is between :data:`FIT_BAND` of the step, against the declared rates.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from wbc.model.robot import load_robot
from wbc.runs.scenario import load_scenario
from wbc.studies.compare import Variant, VariantResult
from wbc.studies.registry import STUDIES, StudyParams, VariantStudy

STACK_SCENARIOS = {"asmc": "solanes2018_obstacle_midpoint", "cac": "solanes2018_cac_obstacles"}
"""Scenarios whose stacks are the bundled ``solanes2018_asmc`` and ``solanes2018_cac``."""

STEP = 0.02  # [m] level 2's reference step along world x
FIT_BAND = (0.1, 0.5)  # [-] the error's share of the step over which its decay rate is fitted
STEP_PLANTS = {"pd": "solanes2018_obstacle_midpoint", "profile": "solanes2018_profile"}


def first_order_bandwidth_hz(time_constant: float) -> float:
    """-3 dB frequency [Hz] of ``1 / (1 + s T)`` for ``T`` = ``time_constant`` [s]."""
    return 1.0 / (2.0 * math.pi * time_constant)


def second_order_bandwidth_hz(kp: float, kv: float) -> float:
    r"""-3 dB frequency [Hz] of :math:`k_p / (s^2 + k_v s + k_p)`, ``kp`` [1/s^2], ``kv`` [1/s].

    :math:`|T(j\omega)|^2 = 1/2` gives :math:`\omega^4 - (2 k_p - k_v^2)\omega^2 - k_p^2 = 0`.
    """
    b = 2.0 * kp - kv * kv
    omega2 = 0.5 * (b + math.sqrt(b * b + 4.0 * kp * kp))
    return math.sqrt(omega2) / (2.0 * math.pi)


def slow_pole(kp: float, kv: float) -> float:
    """Decay rate [1/s] of the slower mode of ``e'' + kv e' + kp e = 0`` (the real part)."""
    disc = kv * kv - 4.0 * kp
    return 0.5 * (kv - math.sqrt(disc)) if disc >= 0 else 0.5 * kv


def step_times(kp: float, kv: float, shares=(0.5, 0.1)) -> list[float]:
    """Times [s] at which ``e'' + kv e' + kp e = 0`` first falls below each share of its start.

    From ``e(0) = 1``, ``e'(0) = 0``, sampled at 1 ms: the model of the step runs' level 2.
    """
    t = np.arange(0.0, 60.0, 1e-3)
    roots = np.roots([1.0, kv, kp])
    if abs(roots[0] - roots[1]) < 1e-9:
        raise ValueError("step_times: a double pole; give distinct poles")
    r1, r2 = roots
    e = np.real((r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1))
    return [float(t[np.argmax(e < s)]) for s in shares]


def _second_order(kp: float, kv: float, switching_frequency: float) -> dict:
    bw = second_order_bandwidth_hz(kp, kv)
    return {
        "kp_1_s2": kp,
        "kv_1_s": kv,
        "bandwidth_hz": round(bw, 4),
        "slow_pole_1_s": round(slow_pole(kp, kv), 4),
        "below_switching_by": round(switching_frequency / bw, 1),
    }


def declared_bandwidths() -> dict:
    """Per stack, level and task: the bandwidth its declared gains give [Hz], and the margin."""
    out: dict[str, Any] = {}
    for law, name in STACK_SCENARIOS.items():
        scenario = load_scenario(name)
        f_sm = 1.0 / (2.0 * scenario.spec.controller.period_s)
        out["switching_frequency_hz"] = f_sm
        tasks: dict[str, Any] = {}
        for level in scenario.stack.levels:
            for task in level.tasks:
                key = f"{level.name}:{task['type']}"
                kind = task["type"]
                if kind in ("force_equality", "force_limit"):
                    bw = first_order_bandwidth_hz(task["k"])
                    tasks[key] = {
                        "k_s": task["k"],
                        "bandwidth_hz": round(bw, 4),
                        "below_switching_by": round(f_sm / bw, 1),
                    }
                elif kind in ("pose_tracking", "posture"):
                    tasks[key] = _second_order(task["kp"], task["kv"], f_sm)
                    if kind == "pose_tracking":
                        half, tenth = step_times(task["kp"], task["kv"])
                        tasks[key]["step_half_s"] = round(half, 3)
                        tasks[key]["step_tenth_s"] = round(tenth, 3)
                        if task.get("switching_gain"):
                            tasks[key]["sliding_rate_1_s"] = round(task["kp"] / task["kv"], 4)
                elif kind == "admittance":
                    rows = {}
                    for i, axis in enumerate(("x", "y", "z", "alpha", "beta", "gamma")):
                        m, c, k = task["mass"][i], task["damping"][i], task["stiffness"][i]
                        if k > 0:
                            rows[axis] = _second_order(k / m, c / m, f_sm)
                        else:
                            bw = first_order_bandwidth_hz(m / c)
                            rows[axis] = {
                                "c_over_m_1_s": round(c / m, 4),
                                "bandwidth_hz": round(bw, 4),
                                "below_switching_by": round(f_sm / bw, 1),
                            }
                    tasks[key] = rows
        out[law] = tasks
    return out


def step_variants(duration: float) -> list[Variant]:
    """The ASMC holding a point :data:`STEP` along x from its start, per plant, no obstacle."""
    robot = load_robot(load_scenario(STEP_PLANTS["pd"]).spec.robot)
    p = robot.snapshot(robot.q_home, np.zeros(robot.nv), 0.0).position_tool
    point = f"[{p[0] + STEP:.5f}, {p[1]:.5f}, {p[2]:.5f}]"
    return [
        Variant(
            f"step_{plant}",
            scenario,
            (
                f"references.path={{type: fixed, position: {point}}}",
                "plant.obstacles=[]",
                f"duration={duration:g}",
            ),
        )
        for plant, scenario in STEP_PLANTS.items()
    ]


def decay_rate(t: np.ndarray, error: np.ndarray, step: float, band=FIT_BAND) -> float | None:
    """Decay rate [1/s] of ``|error|``, fitted log-linearly where it is within ``band`` of ``step``.

    The first passage through the band: from the first tick below ``band[1] * step`` to the
    first tick below ``band[0] * step``. None if the error never gets below ``band[0] * step``.
    """
    e = np.abs(np.asarray(error, float))
    below_hi = np.flatnonzero(e < band[1] * step)
    below_lo = np.flatnonzero(e < band[0] * step)
    if not below_hi.size or not below_lo.size or below_lo[0] <= below_hi[0] + 2:
        return None
    sel = slice(below_hi[0], below_lo[0] + 1)
    slope = np.polyfit(t[sel], np.log(e[sel]), 1)[0]
    return float(-slope)


def step_result(columns: dict) -> dict:
    """The tracking error's decay: its fitted rate and times to a half and a tenth of the step.

    Also the bandwidth [Hz] of a first-order loop of the fitted rate.
    """
    t = columns["t"]
    e = columns["tool_x"] - columns["ref_x"]
    e0 = float(abs(e[0]))

    def first_below(share: float) -> float | None:
        idx = np.flatnonzero(np.abs(e) < share * e0)
        return round(float(t[idx[0]]), 3) if idx.size else None

    return {
        "initial_error_mm": round(1e3 * e0, 2),
        "decay_rate_1_s": None if (r := decay_rate(t, e, e0)) is None else round(r, 4),
        "equivalent_bandwidth_hz": None if r is None else round(first_order_bandwidth_hz(1 / r), 4),
        "half_s": first_below(0.5),
        "tenth_s": first_below(0.1),
        "final_error_mm": round(1e3 * float(abs(e[-1])), 3),
    }


class BandwidthParams(StudyParams):
    """Parameters of ``solanes2018_bandwidths``."""

    duration: float = Field(12.0, gt=2.0, description="[s] length of the step runs")


@STUDIES.register("solanes2018_bandwidths")
class Bandwidths(VariantStudy):
    """4.6.3: the kinematic loops' bandwidths from the declared gains, level 2's in closed loop."""

    name = "solanes2018_bandwidths"
    description = "4.6.3: kinematic bandwidths from the stacks' gains against 1/(2 T_s) = 25 Hz"
    Params = BandwidthParams

    def variants(self, params: Any) -> list[Variant]:
        """Level 2's step on the ``pd`` plant and on the profile."""
        return step_variants(params.duration)

    def numbers(self, params: Any, results: Sequence[VariantResult]) -> dict:
        """The declared bandwidths and the closed-loop decay of level 2's error."""
        return {
            "bandwidths": {
                "declared": declared_bandwidths(),
                "closed_loop_step": {
                    r.variant.label: {"stop": r.stop_reason, **step_result(r.columns)}
                    for r in results
                    if "t" in r.columns
                },
            }
        }
