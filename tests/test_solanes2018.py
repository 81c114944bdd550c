"""Solanes et al. 2018 reproduced in closed loop: the claims of its experiments, as assertions.

Every run is a real closed loop (panda, 1 kHz plant with penalty contact, 73 Hz sensor filter,
50 Hz controller); runs are shared between tests and made two at a time (both cores). Durations
are cut to the laps each claim needs: the circle starts at 3 s, its mid-point is reached about
8.5 s, 18.5 s, ... and its lowest point about 11 s, 21 s, ...
"""

from dataclasses import replace

import numpy as np
import pytest

from wbc.core.errors import ScenarioError
from wbc.papers.solanes2018 import cac
from wbc.papers.solanes2018.studies import fidelity
from wbc.runs.assembly import assemble
from wbc.runs.scenario import load_scenario
from wbc.studies.compare import Variant, run_variants
from wbc.studies.summary import wilson_interval

T_S = 0.02  # controller period [s]
F_MAX = 20.0  # lateral limit [N]
K_OBSTACLE = 2000.0  # lateral stiffness of the plates [N/m]
K_TARGET = 20000.0  # target stiffness of the bundled scenarios [N/m]
TOOL_SIDE = 0.043  # [m]

MID = "solanes2018_obstacle_midpoint"
NO_LIMIT = "controller.stack.levels[0].tasks[1].f_max=1e6"  # the inequality never activates
QP_LIMIT = "controller.stack.levels[0].tasks[1].mode=qp"
NO_OBSTACLE = "plant.obstacles=[]"
SOFT_PHASE = (
    "plant.surface.stiffness_schedule=[{t: 6.0, value: 20000.0}, {t: 6.5, value: 4000.0}, "
    "{t: 15.5, value: 4000.0}, {t: 16.0, value: 20000.0}]"
)
# lifted off the table and held by hand: the soft target also sways, 10 mm at 0.67 Hz
_SWAY_T = np.arange(6.5, 15.5 + 1e-9, 0.125)
SWAY = (
    "plant.surface.translation_schedule=["
    + ", ".join(
        f"{{t: {t:.3f}, value: [0.0, 0.0, {0.010 * np.sin(2 * np.pi * (t - 6.5) / 1.5):.6f}]}}"
        for t in _SWAY_T
    )
    + "]"
)
EQ_UPDATER_ONLY = "controller.updaters=[{type: switching_gain, task: force_equality}]"
NO_UPDATERS = "controller.updaters=[]"

VARIANTS = [
    Variant("smc_nullspace", MID, ("duration=25",)),
    Variant("no_limit", MID, ("duration=12", NO_LIMIT)),
    Variant("qp_hqp", MID, ("duration=25", QP_LIMIT, EQ_UPDATER_ONLY), solver="hqp"),
    Variant("three_quarters", "solanes2018_obstacle_three_quarters", ("duration=25",)),
    Variant("soft_asg", MID, ("duration=16", NO_OBSTACLE, SOFT_PHASE, SWAY)),
    Variant("soft_frozen", MID, ("duration=16", NO_OBSTACLE, SOFT_PHASE, SWAY, NO_UPDATERS)),
    Variant("tilt", "solanes2018_asmc_target_motion", ("duration=20",)),
]
# 7.4 at 15 %: both laws pressed on the target from the start, on the first ten sign patterns
JACOBIAN_CASES = fidelity.jacobian_cases(10, (0.15,), uniform=False)
VARIANTS += fidelity.jacobian_variants(JACOBIAN_CASES)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("solanes2018")
    results = run_variants(VARIANTS, out, jobs=2, progress=False, artifacts=False)
    return {r.variant.label: r for r in results}


def window(cols, t0, t1):
    return (cols["t"] >= t0) & (cols["t"] < t1)


def lateral(cols):
    return np.maximum(np.abs(cols["true_fx"]), np.abs(cols["true_fy"]))


def tracking_error(cols):
    return np.hypot(cols["tool_x"] - cols["ref_x"], cols["tool_y"] - cols["ref_y"])


def test_smc_inequality_keeps_the_lateral_force_within_the_chattering_band(runs):
    smc = runs["smc_nullspace"]
    assert smc.stop_reason is None
    cols = smc.columns
    # eq. (20): one tick of the switching action moves phi by T_s * K * u_x+ in force units
    band = T_S * K_OBSTACLE * float(np.max(cols["u_x_plus"]))
    assert lateral(cols).max() <= F_MAX + band
    assert np.any(cols["active_in_x"] > 0), "the plate must activate the inequality"
    # the same run without the inequality pushes through the limit
    free = runs["no_limit"].columns
    assert lateral(free).max() > F_MAX + band


def test_tool_leaves_the_reference_at_the_obstacle_and_returns(runs):
    cols = runs["smc_nullspace"].columns
    err = tracking_error(cols)
    assert err[window(cols, 7.5, 10.5)].max() > 4e-3  # held off the path by the plate
    assert err[window(cols, 14.5, 16.5)].max() < 2e-3  # back on it after the obstacle
    assert err[window(cols, 24.0, 25.0)].max() < 2e-3  # and after the second pass


def test_force_equality_holds_the_pressure_during_the_laps(runs):
    cols = runs["smc_nullspace"].columns
    m = runs["smc_nullspace"].metrics
    sel = window(cols, 3.0, 25.0)
    assert abs(np.mean(cols["force_n"][sel]) - 15.0) < 1.0  # F_z,ref = -15 N
    band = T_S * K_TARGET * float(np.max(cols["u_z_plus"]))  # eq. (20) in force units
    assert m["force_rms"] < band
    assert m["contact_loss_s"] == 0.0


def test_qp_inequality_with_hqp_never_exceeds_the_limit_and_chatters_less(runs):
    qp, smc = runs["qp_hqp"], runs["smc_nullspace"]
    assert qp.stop_reason is None
    excess_qp = lateral(qp.columns).max() - F_MAX
    excess_smc = lateral(smc.columns).max() - F_MAX
    print(
        f"lateral excess over F_max: qp/hqp {excess_qp:.2f} N, smc/nullspace {excess_smc:.2f} N; "
        f"chattering: qp/hqp {qp.metrics['chattering']:.0f}, "
        f"smc/nullspace {smc.metrics['chattering']:.0f} (rad/s^2)/s"
    )
    # no sensor noise here: what is left is the lag of the arm's joint controller and the filter
    assert excess_qp <= 0.5
    assert qp.metrics["chattering"] < smc.metrics["chattering"]
    assert tracking_error(qp.columns)[window(qp.columns, 24.0, 25.0)].max() < 2e-3


def test_obstacle_at_three_quarters_limits_the_tool_y_force(runs):
    r = runs["three_quarters"]
    assert r.stop_reason is None
    cols = r.columns
    band = T_S * K_OBSTACLE * float(np.max(cols["u_y_plus"]))
    assert np.any(cols["active_in_y"] > 0)
    assert np.max(np.abs(cols["true_fy"])) <= F_MAX + band
    assert np.max(np.abs(cols["true_fx"])) < 5.0  # the plate pushes along the tool's Y only


def test_soft_target_raises_the_adaptive_normal_gain_and_bounds_the_force_error(runs):
    asg, frozen = runs["soft_asg"].columns, runs["soft_frozen"].columns
    before = window(asg, 4.0, 6.0)
    soft = window(asg, 7.0, 15.5)
    assert asg["u_z_plus"][soft].max() > 1.5 * asg["u_z_plus"][before].mean()

    def rms(cols):
        sel = window(cols, 7.0, 15.5)
        return float(np.sqrt(np.mean((cols["force_n"][sel] - 15.0) ** 2)))

    print(f"force RMS in the soft, swaying phase: ASG {rms(asg):.2f} N, frozen {rms(frozen):.2f} N")
    assert rms(asg) < 4.0  # [N] bounded through the soft phase
    assert rms(asg) < 0.5 * rms(frozen)


def test_torque_equalities_bring_the_tool_perpendicular_to_a_tilted_target(runs):
    r = runs["tilt"]
    assert r.stop_reason is None
    cols = r.columns
    # the target turns by 10 deg about world x from 12 s to 16 s (solanes2018_asmc_target_motion)
    # the face's rotational stiffness [N m/rad]: its points press the profile's sheet through
    # the local layer k_l (a Winkler surface: K_TARGET)
    k_face = load_scenario("solanes2018_asmc_target_motion").spec.plant.surface.local_stiffness
    k_rot = k_face * TOOL_SIDE**2 / 12.0
    sel = window(cols, 18.0, 20.0)  # from 2 s after the tilt ends
    band_alpha = T_S * k_rot * float(np.max(cols["u_alpha_plus"]))  # eq. (20) [N m]
    band_beta = T_S * k_rot * float(np.max(cols["u_beta_plus"]))
    assert np.max(np.abs(cols["true_tx"][sel])) < band_alpha
    assert np.max(np.abs(cols["true_ty"][sel])) < band_beta
    assert np.max(np.abs(cols["true_tx"][window(cols, 13.0, 16.0)])) > 0.0


# -- 7.4: Jacobian error -----------------------------------------------------------------------
# The split "CAC stable at 4 %, unstable at 5 %" is a gain margin: the bound is the model's. The
# closed-loop claims at 15 % are statements over sign patterns, each with its confidence.

UNIFORM = ("plant.model_error.jacobian_error_pattern=uniform",)
GROWN = 1.0e4  # [-] the model's mode grows this much over the run: it must have lost contact
# (from the circle's start the oscillation is 0.01-0.3 N RMS; 15 N is the contact's reserve)


def test_uniform_jacobian_error_scales_the_controllers_jacobian():
    scenario = load_scenario(
        "solanes2018_cac_jacobian_pressed", ["plant.model_error.jacobian_error=0.05", *UNIFORM]
    )
    built = assemble(scenario)
    robot, q = built.robot, built.q0
    v = np.zeros(robot.nv)
    J = robot.snapshot(q, v).jacobian_tool_local
    J_e = robot.snapshot(q, v, jacobian_error=built.controller.jacobian_error).jacobian_tool_local
    np.testing.assert_allclose(J_e, 0.95 * J, rtol=1e-12, atol=1e-15)
    with pytest.raises(ScenarioError, match=r"unknown value 'uniformm'.*one of: signs, uniform"):
        load_scenario(
            "solanes2018_cac_jacobian_pressed",
            ["plant.model_error.jacobian_error_pattern=uniformm"],
        )


def test_cac_z_row_sits_between_the_uniform_errors_of_4_and_5_percent():
    scenario = load_scenario("solanes2018_cac_jacobian_pressed")
    plant = cac.loop_plant(scenario)
    row = cac.cac_z_row(scenario.stack)
    assert row.damping / row.mass == pytest.approx(5.0)  # the paper's C_d / M_d
    ratio = cac.max_stable_stiffness(row, plant) / plant.target_stiffness
    assert 1.0 / 0.96 < ratio < 1.0 / 0.95  # G of (1 - j_e) J_n at 4 % and 5 %
    # (1 - j_e) J_n is the one-axis model's jacobian_gain = 1 / G - 1 = -j_e
    assert cac.spectral_radius(row, replace(plant, jacobian_gain=-0.04)) < 1.0
    assert cac.spectral_radius(row, replace(plant, jacobian_gain=-0.05)) > 1.0
    # the rounded scenario row is the margin's tune to 0.1 %
    scale = cac.scale_for_stiffness_margin(cac.PAPER_Z_ROW, plant, 1.0 / (1.0 - 0.045))
    assert row.mass == pytest.approx(cac.PAPER_Z_ROW.mass * scale, rel=1e-3)


def test_cac_at_15_percent_tips_where_the_model_says(runs):
    """Every pattern whose mode the model grows by GROWN loses contact; every stable one keeps it.

    The patterns between (growing, but slower) are the run length's to decide and left out.
    """
    _, predicted = fidelity.jacobian_predictors(JACOBIAN_CASES)
    periods = (25.0 - 3.0) / T_S  # [-] from the circle's start
    decided = 0
    for case in JACOBIAN_CASES:
        if case.law != "cac":
            continue
        p = predicted[case.label]
        outcome = fidelity.jacobian_outcome(runs[case.label])
        if p["radius"] < 1.0:
            assert outcome["ok"], (case.label, p, outcome)
        elif p["radius"] ** periods > GROWN:
            assert outcome["contact_loss_s"] > 0.0, (case.label, p, outcome)
        else:
            continue
        decided += 1
    assert decided >= 8  # of the ten patterns (two grow too slowly to decide: s8, s9)


def test_asmc_keeps_contact_and_limits_at_15_percent_on_most_patterns(runs):
    """At least 9 of 10 patterns: the success rate is above one half with 95 % confidence."""
    ok = [fidelity.jacobian_outcome(runs[c.label])["ok"] for c in JACOBIAN_CASES if c.law == "asmc"]
    low, _ = wilson_interval(sum(ok), len(ok))
    print(f"ASMC at 15 %: {sum(ok)}/{len(ok)} keep contact and limits (Wilson 95 % from {low:.2f})")
    assert low > 0.5
